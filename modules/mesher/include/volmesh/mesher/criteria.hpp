// What the refiner must achieve (paper, section 3: rules R1, R2, R3; section 6.1: sizing fields), and the
// tools that make sizing fields. Units: millimetres and degrees, in the oracle's grid frame.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "volmesh/core/geometry.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh {

struct RefineCriteria {
  double facet_angle_deg = 30;    // Rule R2: smallest angle of a restricted facet (0 = unchecked)
  double facet_size_mm = 0;       // Rule R2: largest surface Delaunay ball radius (0 = unchecked)
  double facet_distance_mm = 0;   // Rule R2: largest distance from a ball's centre to the facet's circumcentre (0 = unchecked)
  double cell_size_mm = 0;        // Rule R3: largest circumradius of a restricted tet (0 = unchecked)
  double radius_edge = 2;         // Rule R3: largest circumradius / shortest edge (B; 0 = unchecked)
  // Sizing fields (section 6.1), in addition to the constants above (the smallest bound applies): a
  // function of the grid-frame point, and per-label values (a facet takes the smaller of its two labels').
  // A field need not be 1-Lipschitz: R3 tests the raw field as the paper allows; see lipschitz_lift().
  std::function<double(Vec3)> cell_size_field, facet_size_field;
  std::map<Label, double> cell_size_per_label, facet_size_per_label;
  // Per-label facet distances (a facet takes the smaller of its two labels' and facet_distance_mm).
  std::map<Label, double> facet_distance_per_label;
  // Per-label volume: once refined, a label whose volume in the mesh is off the oracle's volume of it
  // (ComponentCensus::volume_mm3) by more than this fraction, and by more than one grid cell's volume per component, gets
  // a smaller facet distance, and the refinement resumes; at most `volume_rounds` times. The chords of a thin structure's surface cut its
  // volume (JHU's thinnest tracts, 1-2 voxels across, lost 10% at a facet distance of one voxel). 0: no
  // check; the volmesh command uses 0.01 on label maps.
  double volume_tolerance = 0;
  int volume_rounds = 3;
  // Boundary slivers: a tet of D|O(P) with its four vertices on the surface, typically lying flat along
  // it with two faces on the boundary. Pumping cannot remove it without changing the boundary (each
  // weight that would flip it first takes in cells across the surface), and these are most of the slivers
  // pumping leaves (skull, liver). Such tets with a smallest dihedral angle below this bound are refined
  // like R3's bad cells: their circumcentre, or by R3.2 the surface ball it encroaches. 0 = off (the
  // paper's rules only); the volmesh command uses 10.
  double boundary_sliver_angle_deg = 0;
  // Junction curves, where three labels or more meet: a junction edge (an edge of restricted facets of
  // three label pairs or more) whose midpoint or end lies farther than this from the true curve gets the
  // curve's point near it inserted (not within half this distance of a vertex), for a few rounds. 0 = off
  // (the volmesh command's default): on a label map the curves wiggle at the voxels' scale, and following
  // them costs. JHU atlas at the command's defaults, 0.5 mm: junction edges that far 2,705 -> 775 of
  // 8,152, vertices 81,570 -> 98,144, refinement 6.0 -> 13.1 s; brodmann, 1 mm: refinement 28 -> 55 s,
  // 28% more vertices.
  double junction_distance_mm = 0;
  double min_size_mm = 0;         // safety: elements this small are not refined further (reported)
  std::int64_t max_vertices = 5'000'000;  // safety: refinement stops here (reported)
  // Safety: the manifold repair inserts points, then refinement resumes; after this many rounds it stops
  // (reported: RefineStats::hit_manifold_round_limit).
  int max_manifold_rounds = 100;
  // Components of a label with at most this many points of the oracle's grid (a label map's voxels) are
  // checked to be in the mesh once refinement is done, and refined into it where they are not
  // (Oracle::component_census). 64 was not enough: a ball of 77 voxels at 0.8 mm was lost at the defaults.
  // Larger components are not checked here (their points would cost memory); the report compares every
  // label's component count with the image's. 0: no check.
  std::size_t small_component_points = 4096;

  // Throws Error(InvalidArgument) naming the field (Error::parameter(), e.g. "facet_size_mm") for
  // negative or non-finite values, or for no surface criterion at all (the refiner would have nothing to
  // stop it).
  void validate() const;
};

// The best 1-Lipschitz approximation from below of a sizing field sampled on a grid (section 6.1, after
// Miller, Talmor and Teng): sigma'(x) = min over x' of |x - x'| + sigma(x'), here over grid nodes and paths
// through face, edge and corner neighbours (forward and backward sweeps until nothing changes, at most 10).
// `values` are x fastest over a grid of `size` nodes with `spacing_mm`; returns the lifted values.
std::vector<float> lipschitz_lift(const std::vector<float>& values, const std::array<std::int64_t, 3>& size, Vec3 spacing_mm);

}  // namespace volmesh
