// The Delaunay refiner of Oudot, Rineau and Yvinec, "Meshing Volumes Bounded by Smooth Surfaces",
// section 3: boundary and interior are sampled at once, driven by the restricted Delaunay triangulations
// D|O(P) (tets whose circumcentre lies in a subdomain) and D|dO(P) (facets whose dual Voronoi edge crosses
// the boundary), knowing the domain only through an Oracle.
//
// A run is a sequence of calls on one MeshComplex: refine() makes it, post-processes improve it in place
// (pump(), pump.hpp), to_mesh() reads the result off it.
//
// Units: millimetres and degrees, in the oracle's grid frame; the output TetMesh is in world coordinates
// (Oracle::grid_to_world), tets positively oriented, faces derived from the tet labels.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "volmesh/core/reporter.hpp"
#include "volmesh/mesh/tet_mesh.hpp"
#include "volmesh/mesher/criteria.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh {

namespace mesher {
class Complex;
}

// The mesh as the mesher holds it between stages: the weighted Delaunay (regular) triangulation of the
// sample, each cell with its subdomain label. It refers to the oracle it was made with, which must outlive
// it. Move-only.
class MeshComplex {
 public:
  explicit MeshComplex(std::unique_ptr<mesher::Complex> impl);
  MeshComplex(MeshComplex&&) noexcept;
  MeshComplex& operator=(MeshComplex&&) noexcept;
  ~MeshComplex();

  // The labelled cells as tets and the facets between different labels as boundary/interface triangles,
  // in world coordinates.
  TetMesh to_mesh() const;
  // Vertices of the triangulation, including the 8 far box corners that are in no tet.
  std::int64_t vertices() const;
  // For tests (it visits every cell and checks the triangulation's regularity: slow on large meshes): the
  // triangulation is valid and regular, cell ids unique, each cached orthocentre that of its cell's
  // vertices, the cached surface balls of a facet the same from both sides. Else false, and `problem`
  // says what is wrong.
  bool is_valid(std::string* problem = nullptr) const;

  mesher::Complex& impl() { return *impl_; }
  const mesher::Complex& impl() const { return *impl_; }

 private:
  std::unique_ptr<mesher::Complex> impl_;
};

// Where the minimum size left elements breaking a criterion: the mean position (grid frame, mm) of those
// in one 5 mm cell of space, and how many.
struct MinSizeSpot {
  Vec3 point;
  std::int64_t elements = 0;
};

struct RefineStats {
  std::int64_t vertices = 0;  // in the triangulation, including the 8 far box corners
  std::int64_t insertions_r1 = 0, insertions_r2 = 0, insertions_r31 = 0, insertions_r32 = 0;
  std::int64_t insertions_manifold = 0;  // points added to unpinch non-manifold boundary edges and vertices
  std::int64_t insertions_boundary_sliver = 0;  // circumcentres or R3.2 ball centres of boundary slivers
  int manifold_rounds = 0;  // manifold repairs that inserted points (refinement resumed after each)
  bool hit_manifold_round_limit = false;  // RefineCriteria::max_manifold_rounds reached
  // Small components (RefineCriteria::small_component_points): checked, found missing after refinement and
  // refined into the mesh, still missing at the end, and left out because they are smaller than the
  // minimum size.
  std::int64_t components_checked = 0, components_restored = 0, components_missing = 0, components_below_min_size = 0;
  // Components of the oracle's grid found in two mesh pieces or more after refinement; still split at the
  // end, at a neck the sampling could resolve or only at necks thinner than the minimum size; the surface
  // points inserted at their necks.
  std::int64_t components_split = 0, components_split_left = 0, components_split_below_min_size = 0, insertions_split = 0;
  // The volume guard (RefineCriteria::volume_tolerance): labels whose facet distance it tightened, labels
  // still off their grid volume by more than the tolerance at the end, and the vertices its rounds added.
  std::int64_t volume_labels_refined = 0, volume_labels_off = 0, insertions_volume = 0;
  // The junction guard (RefineCriteria::junction_distance_mm): edges where three labels or more meet
  // (facets of three label pairs) at the end of refinement, those farther than the junction distance from
  // the true curve before the guard and at the end, those with no curve point found near them at the end,
  // and the curve points it inserted.
  std::int64_t junction_edges = 0, junction_edges_far_before = 0, junction_edges_far = 0, junction_edges_unlocated = 0, insertions_junction = 0;
  std::int64_t skipped_min_size = 0;   // restricted facets and cells left violating a criterion by min_size_mm
  std::vector<MinSizeSpot> min_size_spots;  // where, the 20 fullest 5 mm cells, fullest first
  bool hit_max_vertices = false;
  double seconds = 0;
};

struct Refinement {
  MeshComplex complex;
  RefineStats stats;
};

// Throws Error(InvalidArgument) for bad criteria (RefineCriteria::validate), Error(Cancelled) when the
// reporter asks to stop.
// `threads`: 0 for every core; the result is the same for any count.
Refinement refine(const Oracle& oracle, const RefineCriteria& criteria, Reporter& reporter = null_reporter(), int threads = 1);

// The Delaunay triangulation of `points` (grid frame, zero weights) with its cells labelled by
// oracle.subdomain_at at their circumcentres: no refinement, no point added. For hand-built
// configurations (tests) and for improving point sets made elsewhere with pump().
MeshComplex triangulate(const Oracle& oracle, const std::vector<Vec3>& points);

}  // namespace volmesh
