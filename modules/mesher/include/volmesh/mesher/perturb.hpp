// Vertex perturbation, the post-process after pumping: the vertices of the tets still below a target
// dihedral angle move, one at a time, to where the worst tet around them is better. It acts on the mesh, not
// on the triangulation: connectivity stays, no tet, face or label changes, so every surface keeps the
// topology that refinement and the manifold fix gave it. Before the moves, edges much shorter than the rest
// of their sliver (two vertices a hair apart, which no move separates) are contracted where that keeps the
// topology of the mesh and of every label (collapse.hpp, in the sources). Pumping (paper, section 6.2) cannot remove a sliver
// whose weights would change the boundary triangles, and on segmentations most slivers left touch a surface
// (two or three of their vertices on it); moving vertices is the lever CGAL's perturb_mesh_3 uses (Tournois,
// Srinivasan and Alliez, "Perturbing slivers in 3D Delaunay meshes", 2009).
//
// Last, a sliver still below the target that lies flat on a surface (two of its faces in it) is given to
// the label across the surface, which flips one edge of the surface (boundary_flip.hpp, in the sources):
// only where the surface stays a closed 2-manifold with the same topology.
//
// Which vertices move, and where:
// - a vertex inside one tissue moves freely;
// - a vertex on exactly one surface (two labels around it, one of them possibly 0) moves in the surface's
//   tangent plane and is put back onto the true surface through the oracle (the crossing of that label
//   pair nearest to it along the normal), so the boundary stays on the image's surface, and its faces
//   stay within the facet distance of it;
// - a vertex where three or more labels meet, or on the image box, stays: junction curves are not moved.
// A move is taken only if every tet around the vertex stays positive and the worst dihedral angle among them
// rises, so the mesh's minimum dihedral angle never decreases. Deterministic: fixed visiting order, no
// random numbers.
#pragma once

#include <cstdint>
#include <string_view>

#include "volmesh/core/reporter.hpp"
#include "volmesh/mesh/tet_mesh.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh {

struct PerturbCriteria {
  double target_deg = 15;  // tets whose minimum dihedral angle is below this are improved
  int max_passes = 20;     // sweeps over the tets below the target
  double max_step = 0.4;   // longest single move, times the shortest edge at the vertex, in (0, 1)
  // A surface vertex's move is refused if the centroid of one of its faces ends farther from the true surface
  // than this and than before (the refiner's facet distance, R2; 0: not checked).
  double facet_distance_mm = 0;
  double time_limit_s = 0;  // 0: none
  // First, the shortest edge of each tet below the target is contracted if it is shorter than this times the
  // tet's longest edge and the contraction keeps every label's topology (0: no contraction), in [0, 1).
  double contract_ratio = 0.25;
  // For the tets below half the target (clusters of tiny tets the refiner left at the minimum size,
  // which moves do not untangle): contracted if the edge is shorter than this times the longest, in
  // [0, 1). 0.6 took inia19 --iso 80 from 5.7 to 14.6 degrees (85 more edges contracted, surface distance
  // unchanged) and leaves skull-S, whose worst tet after pumping is 8.8 degrees, as it was.
  double worst_contract_ratio = 0.6;
  // Throws Error(InvalidArgument) naming the field ("target_deg", "max_passes", ...).
  void validate() const;
};

enum class PerturbStop {
  Target,         // no tet is below the target
  NoImprovement,  // some are, and a whole pass moved no vertex
  PassLimit,      // PerturbCriteria::max_passes
  TimeLimit,      // PerturbCriteria::time_limit_s
};
// "target", "no improvement", "pass limit", "time limit": for reports.
std::string_view to_string(PerturbStop stop);

struct PerturbResult {
  PerturbStop stopped_by = PerturbStop::Target;
  double seconds = 0;
  int passes = 0;
  std::int64_t slivers_before = 0, slivers_after = 0;  // tets below the target
  std::int64_t edges_contracted = 0;                   // each removes a vertex and the tets around the edge
  std::int64_t moves = 0;                              // accepted moves
  std::int64_t boundary_slivers_flipped = 0;  // flat on a surface: given to the label across it (an edge flip there)
  std::int64_t vertices_moved = 0, surface_vertices_moved = 0;
  std::int64_t fixed_vertices = 0;                                 // at junctions of three or more labels or on the image box: never moved
  double min_dihedral_before_deg = 0, min_dihedral_after_deg = 0;  // 180 for a mesh without tets
  double max_displacement_mm = 0;                                  // of a vertex, from where the mesher put it to where it ends
};

// Moves vertices of `mesh` (world coordinates, as MeshComplex::to_mesh returns it) in place; `oracle` is the
// one the mesh was refined from. Throws Error(InvalidArgument) for bad criteria, Error(Cancelled) when the
// reporter asks to stop (the mesh is then valid, with the moves made so far). `threads` (0: every core)
// share the scans of all tets for slivers; the moves are made in order, so the result is the same for any
// count.
PerturbResult perturb(TetMesh& mesh, const Oracle& oracle, const PerturbCriteria& criteria = {}, Reporter& reporter = null_reporter(),
                      int threads = 1);

}  // namespace volmesh
