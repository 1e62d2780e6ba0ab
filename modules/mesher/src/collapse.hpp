// Contraction of short edges of slivers, the first step of perturbation (perturb.hpp). Where the refiner
// left two vertices a hair apart (at the minimum size, or where the component guard and the manifold repair
// inserted points near surface vertices), no move of either makes their tets good: the edge must go. An
// edge is contracted only if it keeps the topology of the mesh and of every label's region, boundary
// included: the link condition of Dey, Edelsbrunner, Guha and Nekhayev ("Topology preserving edge
// contraction", 1999), with a ghost vertex joined to the boundary, checked in the whole complex and in each
// label's tets; and only if the vertex that goes has no label the vertex that stays lacks (so a surface
// vertex never moves into a tissue, a junction vertex never goes), every new tet is positive, and the worst
// dihedral angle around the removed vertex rises.
#pragma once

#include <cstdint>
#include <vector>

#include <utility>
#include <vector>

#include "volmesh/mesh/tet_mesh.hpp"

namespace volmesh::mesher {

struct CollapseResult {
  std::int64_t edges_contracted = 0;
};

// Contracts, among the edges of tets whose smallest dihedral angle is below `target_deg`, those shorter
// than `short_ratio` times the longest edge of their tet, or than `worst_ratio` times it for the tets below
// half the target; then renumbers the vertices (in their order) and derives the faces. Deterministic.
// `slivers`: those tets as (min_dihedral_deg, tet), sorted (perturb's scan, which found them on the threads).
CollapseResult contract_short_edges(TetMesh& mesh, const std::vector<std::pair<double, std::uint32_t>>& slivers, double target_deg, double short_ratio,
                                    double worst_ratio);

// Keeps the tets whose `alive` flag is set, drops the vertices no tet uses (the others keep their order)
// and derives the faces.
void compact_mesh(TetMesh& mesh, const std::vector<char>& alive);

}  // namespace volmesh::mesher
