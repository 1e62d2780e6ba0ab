// The Delaunay refiner of Oudot, Rineau and Yvinec, "Meshing Volumes Bounded by Smooth Surfaces",
// section 3: boundary and interior are sampled at once, driven by the restricted Delaunay triangulations
// D|O(P) (tets whose circumcentre lies in a subdomain) and D|dO(P) (facets whose dual Voronoi edge crosses
// the boundary), knowing the domain only through an Oracle.
//
// Units: millimetres and degrees, in the oracle's grid frame; the output TetMesh is in world coordinates
// (Oracle::grid_to_world), tets positively oriented, faces derived from the tet labels.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "volmesh/core/reporter.hpp"
#include "volmesh/mesh/tet_mesh.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh {

// Sliver pumping (section 6.2), the post-process of Cheng, Dey, Edelsbrunner, Facello and Teng (2000):
// vertices of slivers, worst sliver first, get a weight w in [0, (weight_bound N(p))^2] (N(p): distance to
// the nearest other vertex) chosen among the weights where p's star in the weighted (regular) Delaunay
// triangulation changes, the one that maximises the worst quality in the star. The boundary is kept: a
// weight is taken only if the boundary and interface triangles, with their label pairs, stay exactly the
// same and every surviving tet keeps its label (new tets take the label of the tets they replace). No
// vertex moves, none is added or removed.
enum class PumpQuality { MinDihedral, RadiusRatio };

struct PumpCriteria {
  bool enabled = false;
  PumpQuality quality = PumpQuality::MinDihedral;
  double target = 15;         // tets below (degrees, or radius ratio r/R in (0, 1/3]) are slivers to pump
  double weight_bound = 0.45; // w < 1/2: no vertex can become hidden (weights stay below N(p)^2 / 4)
  double time_limit_s = 0;    // 0: none
  int max_events = 48;        // star changes tried per vertex
  void validate() const;
};

struct PumpResult {
  bool ran = false;
  std::string stopped_by;  // "target" (no sliver left), "no improvement", "time limit"
  double seconds = 0;
  std::int64_t slivers_before = 0, slivers_after = 0;  // labelled tets below the target
  std::int64_t pumped = 0;                             // weight changes made
  double min_quality_before = 0, min_quality_after = 0;
};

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
  // Boundary slivers: a tet of D|O(P) with its four vertices on the surface, typically lying flat along
  // it with two faces on the boundary. Pumping cannot remove it without changing the boundary (each
  // weight that would flip it first takes in cells across the surface), and these are most of the slivers
  // pumping leaves (skull, liver). Such tets with a smallest dihedral angle below this bound are refined
  // like R3's bad cells: their circumcentre, or by R3.2 the surface ball it encroaches. 0 = off (the
  // paper's rules only); the volmesh command uses 10.
  double boundary_sliver_angle_deg = 0;
  double min_size_mm = 0;         // safety: elements this small are not refined further (reported)
  std::int64_t max_vertices = 5'000'000;  // safety: refinement stops here (reported)
  PumpCriteria pump;  // after refinement, on the same triangulation

  // Throws Error(InvalidArgument) naming the parameter for negative or non-finite values, or for no
  // criterion at all (the refiner would have nothing to stop it).
  void validate() const;
};

struct RefineResult {
  TetMesh mesh;
  std::int64_t vertices = 0;           // in the triangulation, including the 8 far box corners
  std::int64_t insertions_r1 = 0, insertions_r2 = 0, insertions_r31 = 0, insertions_r32 = 0;
  std::int64_t insertions_manifold = 0;  // points added to unpinch non-manifold boundary edges
  std::int64_t insertions_boundary_sliver = 0;  // circumcentres or R3.2 ball centres of boundary slivers
  std::int64_t skipped_min_size = 0;   // restricted facets and cells left violating a criterion by min_size_mm
  bool hit_max_vertices = false;
  double seconds = 0;  // refinement, without pumping
  PumpResult pump;
};

RefineResult refine(const Oracle& oracle, const RefineCriteria& criteria, Reporter& reporter = null_reporter());

// Pumping alone, on the Delaunay triangulation of `points` (grid frame) whose cells are labelled by
// oracle.subdomain_at at their circumcentres: no refinement, no point added. For hand-built
// configurations (tests) and for improving point sets made elsewhere.
RefineResult pump_points(const Oracle& oracle, const std::vector<Vec3>& points, const PumpCriteria& pump, Reporter& reporter = null_reporter());

// The best 1-Lipschitz approximation from below of a sizing field sampled on a grid (section 6.1, after
// Miller, Talmor and Teng): sigma'(x) = min over x' of |x - x'| + sigma(x'), here over grid nodes and paths
// through face, edge and corner neighbours (forward and backward sweeps until nothing changes, at most 10).
// `values` are x fastest over a grid of `size` nodes with `spacing_mm`; returns the lifted values.
std::vector<float> lipschitz_lift(const std::vector<float>& values, const std::array<std::int64_t, 3>& size, Vec3 spacing_mm);

}  // namespace volmesh
