// The last step of perturbation (perturb.hpp): a sliver lying flat on a surface, its four vertices on it
// and two of its faces in it, is given to the label on the other side (removed, if that is the outside).
// On the surface this is an edge flip: the two faces sharing an edge are replaced by the sliver's two other
// faces, which share the opposite edge; it is done only if that edge is not already in the surface, so the
// surface stays a closed 2-manifold with the same topology, and the volume moved is the sliver's (near
// zero). No vertex moves and no tet is created; pumping and vertex moves cannot remove these slivers
// without changing the boundary, which this does on purpose.
#pragma once

#include <cstdint>

#include "volmesh/mesh/tet_mesh.hpp"

namespace volmesh::mesher {

// Relabels (or removes) the tets below `target_deg` that lie flat on a surface as above, then renumbers the
// vertices and derives the faces. Returns how many. Deterministic.
std::int64_t flip_boundary_slivers(TetMesh& mesh, double target_deg);

}  // namespace volmesh::mesher
