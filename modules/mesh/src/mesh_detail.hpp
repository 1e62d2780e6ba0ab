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

// The same groups, listed by the smallest vertex of their key, so that ranges of vertices can be visited
// apart (on several threads: visit() is const). The faces are listed by a counting sort into a vertex ->
// faces table of 4 bytes a face; each vertex's few faces are sorted when visited. The order of one sort of
// all faces by (key, tet, local), without holding that list: the one sort was half of check_mesh's time on
// 687k tets, and its list of 20-byte entries its largest allocation (measured with perf).
class FaceGroups {
 public:
  explicit FaceGroups(const TetMesh& mesh);
  // Smallest vertices run over [0, vertices()).
  std::size_t vertices() const { return start_.empty() ? 0 : start_.size() - 1; }
  // Calls group(begin, end) for each group whose smallest vertex is in [first, last), in key order.
  void visit(std::size_t first, std::size_t last, const std::function<void(const TetFace* begin, const TetFace* end)>& group) const;

 private:
  const TetMesh& mesh_;
  std::vector<std::size_t> start_;    // vertex v's faces are faces_[start_[v], start_[v + 1])
  std::vector<std::uint32_t> faces_;  // tet * 4 + local
};

// The tet's face `f`, oriented out of the tet, inside = the tet's label.
Face outward_face(const TetMesh& mesh, const TetFace& f, MeshLabel outside);

// The face derive_faces lists for one group of for_each_face_group (none inside a label), appended to `faces`.
void derive_face(const TetMesh& mesh, const TetFace* begin, const TetFace* end, std::vector<Face>& faces);

}  // namespace volmesh::detail
