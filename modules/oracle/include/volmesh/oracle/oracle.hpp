// The oracle: all the mesher knows of the domain (paper, section 3: "The domain is known through an oracle
// that can tell whether a given point lies inside O or outside ... and return all the points of
// intersection" of a segment with the boundary).
//
// Frame and units: points are in the oracle's *grid frame*, millimetres along the image axes with the
// centre of voxel (0, 0, 0) at the origin: p = index * spacing. The mesher works in this frame, where image
// axes are coordinate axes, and the final mesh is mapped to the patient's world coordinates (LPS) through
// `grid_to_world()`. Analytic oracles have the identity map.
//
// Labels: 0 is outside every subdomain; other values are the image's own label values (1 for the inside of
// a grey-level object).
//
// Thread safety: every const member may be called concurrently from several threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "volmesh/core/geometry.hpp"

namespace volmesh {

using Label = std::int32_t;

struct Box3 {
  Vec3 lo, hi;
};

struct Crossing {
  double t = 0;       // segment parameter: point = a + t (b - a), 0 <= t <= 1
  Vec3 point;         // grid frame, mm
  Label before = 0;   // label just before t (towards a)
  Label after = 0;    // label just after t (towards b)
};

// A point on the boundary between two subdomains, used to start the refinement on every connected
// component of the boundary (paper, section 3: the initial sample P_i lies on every component).
struct SurfaceSeed {
  Vec3 point;      // grid frame, mm; on the boundary to the root finder's precision
  Label inside = 0;  // the label on one side (the larger of the two)
  Label outside = 0;  // the label on the other side
};

// A connected component of one label in the oracle's sampling grid (face-connected grid points of the
// label), given by its grid points: the mesher checks that every small one is in the mesh, and that no
// component is split in two by it.
struct LabelComponent {
  Label label = 0;
  std::vector<Vec3> points;  // grid frame, mm: points where the oracle answers `label`, in scan order
  double spacing_mm = 0;     // the largest spacing of the grid they are on
  Vec3 step_mm;              // the grid's spacing along each axis: face neighbours are one step apart
};

// The components of the non-zero labels in an oracle's sampling grid: how many each label has, and the
// grid points of the components asked for.
struct ComponentCensus {
  std::map<Label, std::int64_t> count;   // components per label
  std::map<Label, std::int64_t> points;  // grid points per label
  Vec3 step_mm;                          // the grid's spacing: points x its cell volume is a label's grid volume
  std::vector<LabelComponent> kept;      // those selected, in the order of their first grid point
  // The volume of each label's region of the oracle, mm3, when asked for (volume_samples > 0): grid cells
  // whose 8 nodes have one label count whole, the others by volume_samples^3 points of the oracle.
  std::map<Label, double> volume_mm3;
};
// Selects the components a census keeps the points of, by label and number of grid points.
using KeepComponent = std::function<bool(Label label, std::size_t points)>;

class Oracle {
 public:
  virtual ~Oracle() = default;

  // The label of the subdomain containing `p` (0: outside).
  virtual Label subdomain_at(Vec3 p) const = 0;

  // Appends to `out`, in increasing t, every point of the segment [a, b] where the label changes, each
  // exactly once. A tangential touch that does not change the label is not a crossing. Points exactly at a
  // or b are reported only if the label changes there within the segment (t = 0 or 1 included).
  virtual void crossings(Vec3 a, Vec3 b, std::vector<Crossing>& out) const = 0;

  // A box containing every point of non-zero label.
  virtual Box3 bounding_box() const = 0;

  // At least one point on every connected component of every boundary/interface surface, in a
  // deterministic order.
  virtual std::vector<SurfaceSeed> seeds() const = 0;

  // The face-connected components of the non-zero labels in the oracle's sampling grid, in a deterministic
  // order, with the points of those `keep` selects. In the image oracles, face-adjacent grid points of one
  // label are joined by a segment of that label (the interpolant is linear along a grid edge), so no
  // component here is in two pieces of the oracle's domain. An oracle without a sampling grid returns an
  // empty census (nothing to check). The search holds a copy of the grid's classes while it runs.
  virtual ComponentCensus component_census(const KeepComponent& keep, int volume_samples = 0) const {
    (void)keep;
    (void)volume_samples;
    return {};
  }

  // The non-zero labels this oracle can return, increasing.
  virtual std::vector<Label> labels() const = 0;

  // Grid frame -> world (patient, LPS, mm). Identity for analytic oracles.
  virtual Vec3 grid_to_world(Vec3 p) const { return p; }
};

}  // namespace volmesh
