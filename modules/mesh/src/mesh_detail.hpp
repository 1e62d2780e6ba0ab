// Face bookkeeping shared by the mesh module's sources (private).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "volmesh/mesh/tet_mesh.hpp"

namespace volmesh::detail {

// Local vertex indices of the face opposite vertex f of a positively oriented tet, ordered so that the
// face normal points out of the tet.
constexpr int kOutwardFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

struct TetFace {
  std::array<VertexId, 3> key{};  // sorted vertex ids
  std::uint32_t tet = 0;
  std::uint8_t local = 0;  // opposite local vertex
};

// All 4 faces of every tet, in groups of one key (the faces shared by tets: 1 on the boundary of the mesh, 2
// inside, more if it is not conforming), the groups in key order and each by (tet, local).
void for_each_face_group(const TetMesh& mesh, const std::function<void(const TetFace* begin, const TetFace* end)>& group);

// The tet's face `f`, oriented out of the tet, inside = the tet's label.
Face outward_face(const TetMesh& mesh, const TetFace& f, MeshLabel outside);

// The face derive_faces lists for one group of for_each_face_group (none inside a label), appended to `faces`.
void derive_face(const TetMesh& mesh, const TetFace* begin, const TetFace* end, std::vector<Face>& faces);

}  // namespace volmesh::detail
