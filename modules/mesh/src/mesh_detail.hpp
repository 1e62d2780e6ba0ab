// Face bookkeeping shared by the mesh module's sources (private).
#pragma once

#include <array>
#include <cstdint>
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

// All 4 faces of every tet, sorted by key: faces shared by two tets are adjacent.
std::vector<TetFace> tet_faces(const TetMesh& mesh);

// The tet's face `f`, oriented out of the tet, inside = the tet's label.
Face outward_face(const TetMesh& mesh, const TetFace& f, MeshLabel outside);

// derive_faces from the tets' faces already listed (tet_faces(mesh)).
std::vector<Face> derive_faces(const TetMesh& mesh, const std::vector<TetFace>& all);

}  // namespace volmesh::detail
