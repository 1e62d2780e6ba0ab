#include "volmesh/mesh/tet_mesh.hpp"

#include <algorithm>
#include <functional>
#include <limits>
#include <tuple>

#include "mesh_detail.hpp"
#include "volmesh/core/error.hpp"

namespace volmesh {

std::array<std::uint64_t, 10> TetMesh::tet_nodes(std::size_t t) const {
  std::array<std::uint64_t, 10> nodes{};
  for (int k = 0; k < 4; ++k) nodes[k] = tets[t].v[k];
  if (quadratic())
    for (int e = 0; e < 6; ++e) nodes[4 + e] = points.size() + edge_nodes.tet_edges[t][e];
  return nodes;
}

std::array<std::uint64_t, 6> TetMesh::face_nodes(std::size_t f) const {
  std::array<std::uint64_t, 6> nodes{};
  for (int k = 0; k < 3; ++k) nodes[k] = faces[f].v[k];
  if (quadratic())
    for (int e = 0; e < 3; ++e) nodes[3 + e] = points.size() + edge_nodes.face_edges[f][e];
  return nodes;
}

double orientation(Vec3 a, Vec3 b, Vec3 c, Vec3 d) { return dot(b - a, cross(c - a, d - a)); }

double signed_volume(const TetMesh& mesh, const Tet& t) {
  return orientation(mesh.points[t.v[0]], mesh.points[t.v[1]], mesh.points[t.v[2]], mesh.points[t.v[3]]) / 6;
}

namespace detail {

FaceGroups::FaceGroups(const TetMesh& mesh) : mesh_(mesh) {
  const auto smallest = [&](std::size_t t, int f) {
    const auto& v = mesh.tets[t].v;
    const auto& k = kOutwardFace[f];
    return std::min({v[k[0]], v[k[1]], v[k[2]]});
  };
  VertexId largest = 0;
  for (const Tet& t : mesh.tets)
    for (const VertexId v : t.v) largest = std::max(largest, v);
  const std::size_t vertices = mesh.tets.empty() ? 0 : static_cast<std::size_t>(largest) + 1;
  start_.assign(vertices + 1, 0);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int f = 0; f < 4; ++f) ++start_[smallest(t, f) + 1];
  for (std::size_t v = 1; v < start_.size(); ++v) start_[v] += start_[v - 1];
  faces_.resize(mesh.tets.size() * 4);
  std::vector<std::size_t> next(start_.begin(), start_.end() - 1);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int f = 0; f < 4; ++f) faces_[next[smallest(t, f)]++] = static_cast<std::uint32_t>(t * 4 + static_cast<std::size_t>(f));
}

void FaceGroups::visit(std::size_t first, std::size_t last, const std::function<void(const TetFace* begin, const TetFace* end)>& group) const {
  std::vector<TetFace> bucket;
  for (std::size_t v = first; v < last; ++v) {
    bucket.clear();
    for (std::size_t k = start_[v]; k < start_[v + 1]; ++k) {
      TetFace face;
      face.tet = faces_[k] / 4;
      face.local = static_cast<std::uint8_t>(faces_[k] % 4);
      for (int c = 0; c < 3; ++c) face.key[c] = mesh_.tets[face.tet].v[kOutwardFace[face.local][c]];
      std::sort(face.key.begin(), face.key.end());
      bucket.push_back(face);
    }
    std::sort(bucket.begin(), bucket.end(),
              [](const TetFace& a, const TetFace& b) { return std::tie(a.key[1], a.key[2], a.tet, a.local) < std::tie(b.key[1], b.key[2], b.tet, b.local); });
    for (std::size_t i = 0; i < bucket.size();) {
      std::size_t j = i + 1;
      while (j < bucket.size() && bucket[j].key == bucket[i].key) ++j;
      group(bucket.data() + i, bucket.data() + j);
      i = j;
    }
  }
}

void for_each_face_group(const TetMesh& mesh, const std::function<void(const TetFace* begin, const TetFace* end)>& group) {
  const FaceGroups groups(mesh);
  groups.visit(0, groups.vertices(), group);
}

Face outward_face(const TetMesh& mesh, const TetFace& f, MeshLabel outside) { return volmesh::outward_face(mesh.tets[f.tet], f.local, outside); }

void derive_face(const TetMesh& mesh, const TetFace* begin, const TetFace* end, std::vector<Face>& faces) {
  if (end - begin == 1) {
    faces.push_back(outward_face(mesh, *begin, 0));
  } else if (end - begin == 2) {
    const MeshLabel a = mesh.tets[begin[0].tet].label, b = mesh.tets[begin[1].tet].label;
    // An interface is written from the side of the smaller label.
    if (a != b) faces.push_back(outward_face(mesh, a < b ? begin[0] : begin[1], std::max(a, b)));
  }
}

}  // namespace detail

Face outward_face(const Tet& tet, int opposite, MeshLabel outside) {
  Face face;
  for (int k = 0; k < 3; ++k) face.v[k] = tet.v[detail::kOutwardFace[opposite][k]];
  face.inside = tet.label;
  face.outside = outside;
  return face;
}

void sort_faces(std::vector<Face>& faces) {
  std::sort(faces.begin(), faces.end(), [](const Face& a, const Face& b) { return std::tie(a.inside, a.outside, a.v) < std::tie(b.inside, b.outside, b.v); });
}

std::vector<Face> derive_faces(const TetMesh& mesh) {
  std::vector<Face> faces;
  detail::for_each_face_group(mesh, [&](const detail::TetFace* begin, const detail::TetFace* end) { detail::derive_face(mesh, begin, end, faces); });
  sort_faces(faces);
  return faces;
}

std::size_t fix_orientation(TetMesh& mesh) {
  std::size_t flipped = 0;
  for (std::size_t i = 0; i < mesh.tets.size(); ++i) {
    Tet& t = mesh.tets[i];
    if (signed_volume(mesh, t) >= 0) continue;
    std::swap(t.v[2], t.v[3]);
    ++flipped;
    // Swapping vertices 2 and 3 maps the edges of kTetEdges (01, 12, 20, 03, 13, 23) to (01, 13, 30, 02, 12, 32).
    if (mesh.quadratic()) {
      const auto e = mesh.edge_nodes.tet_edges[i];
      mesh.edge_nodes.tet_edges[i] = {e[0], e[4], e[3], e[2], e[1], e[5]};
    }
  }
  // Faces: recompute their orientation from the tet on their inside.
  if (!mesh.faces.empty()) {
    const std::vector<Face> derived = derive_faces(mesh);
    std::vector<std::pair<std::array<VertexId, 3>, const Face*>> by_key;
    for (const Face& f : derived) {
      auto key = f.v;
      std::sort(key.begin(), key.end());
      by_key.push_back({key, &f});
    }
    std::sort(by_key.begin(), by_key.end());
    for (Face& f : mesh.faces) {
      auto key = f.v;
      std::sort(key.begin(), key.end());
      const auto it = std::lower_bound(by_key.begin(), by_key.end(), std::make_pair(key, static_cast<const Face*>(nullptr)));
      if (it != by_key.end() && it->first == key && it->second->inside == f.inside) f.v = it->second->v;
    }
    if (mesh.quadratic()) derive_face_edge_nodes(mesh);
  }
  return flipped;
}

namespace {

// The edges of the tets grouped by their smaller vertex (compressed rows): the larger vertices of v's
// edges are other[first[v] .. first[v + 1]), increasing, so an edge's index is its rank in (smaller,
// larger) order. Built by counting, with a sort of each vertex's few edges only: the 6 x tets edge
// entries of a large mesh are never sorted together.
struct EdgeIndex {
  std::vector<std::uint32_t> first, other;

  std::int64_t find(VertexId a, VertexId b) const {
    const VertexId lo = std::min(a, b), hi = std::max(a, b);
    if (lo + 1 >= first.size()) return -1;
    const auto begin = other.begin() + first[lo], end = other.begin() + first[lo + 1];
    const auto it = std::lower_bound(begin, end, hi);
    return it != end && *it == hi ? it - other.begin() : -1;
  }
};

// With `tet_edges`, each tet's edges' indices in the order of kTetEdges.
EdgeIndex index_edges(const TetMesh& mesh, std::vector<std::array<std::uint32_t, 6>>* tet_edges) {
  std::size_t vertices = mesh.points.size();
  for (const Tet& t : mesh.tets)
    for (const VertexId v : t.v) vertices = std::max<std::size_t>(vertices, std::size_t{v} + 1);
  std::vector<std::uint32_t> start(vertices + 1, 0);
  for (const Tet& t : mesh.tets)
    for (const auto& e : kTetEdges) ++start[std::min(t.v[e[0]], t.v[e[1]]) + 1];
  for (std::size_t v = 0; v < vertices; ++v) start[v + 1] += start[v];
  // (larger vertex, 6 x tet + local edge) of every tet edge, by smaller vertex: 8 bytes an entry, which
  // halves the memory this pass walks through against a 64-bit slot.
  if (mesh.tets.size() > std::numeric_limits<std::uint32_t>::max() / 6)
    throw Error(ErrorCode::InvalidArgument, std::to_string(mesh.tets.size()) + " tets: more than the edge index holds (715 million)");
  std::vector<std::pair<std::uint32_t, std::uint32_t>> entries(start[vertices]);
  std::vector<std::uint32_t> cursor(start.begin(), start.end() - 1);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int k = 0; k < 6; ++k) {
      const VertexId a = mesh.tets[t].v[kTetEdges[k][0]], b = mesh.tets[t].v[kTetEdges[k][1]];
      entries[cursor[std::min(a, b)]++] = {std::max(a, b), static_cast<std::uint32_t>(6 * t + static_cast<std::size_t>(k))};
    }
  EdgeIndex index;
  index.first.assign(vertices + 1, 0);
  index.other.reserve(entries.size() / 4);  // a tet mesh has about 1.2 edges per tet, 6 entries per tet
  if (tet_edges) tet_edges->resize(mesh.tets.size());
  for (std::size_t v = 0; v < vertices; ++v) {
    std::sort(entries.begin() + start[v], entries.begin() + start[v + 1]);
    for (std::uint32_t i = start[v]; i < start[v + 1]; ++i) {
      if (i == start[v] || entries[i].first != entries[i - 1].first) index.other.push_back(entries[i].first);
      if (tet_edges) (*tet_edges)[entries[i].second / 6][entries[i].second % 6] = static_cast<std::uint32_t>(index.other.size() - 1);
    }
    index.first[v + 1] = static_cast<std::uint32_t>(index.other.size());
  }
  return index;
}

std::vector<std::array<VertexId, 2>> edge_list(const EdgeIndex& index) {
  std::vector<std::array<VertexId, 2>> edges(index.other.size());
  for (std::size_t v = 0; v + 1 < index.first.size(); ++v)
    for (std::uint32_t i = index.first[v]; i < index.first[v + 1]; ++i) edges[i] = {static_cast<VertexId>(v), index.other[i]};
  return edges;
}

}  // namespace

std::vector<std::array<VertexId, 2>> mesh_edges(const TetMesh& mesh, std::vector<std::array<std::uint32_t, 6>>* tet_edges) {
  return edge_list(index_edges(mesh, tet_edges));
}

namespace {

// Sets edge_nodes.face_edges: the node of face edge (a, b) is node[its index] (the index itself when
// `node` is empty).
void set_face_edge_nodes(TetMesh& mesh, const EdgeIndex& index, const std::vector<std::uint32_t>& node) {
  mesh.edge_nodes.face_edges.resize(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const VertexId a = mesh.faces[f].v[kFaceEdges[k][0]], b = mesh.faces[f].v[kFaceEdges[k][1]];
      const std::int64_t e = index.find(a, b);
      if (e < 0) throw Error(ErrorCode::BadData, "face " + std::to_string(f) + ": its edge (" + std::to_string(a) + ", " + std::to_string(b) + ") is the edge of no tet");
      mesh.edge_nodes.face_edges[f][k] = node.empty() ? static_cast<std::uint32_t>(e) : node[static_cast<std::size_t>(e)];
    }
}

}  // namespace

std::vector<std::array<VertexId, 2>> add_midpoint_nodes(TetMesh& mesh) {
  const EdgeIndex index = index_edges(mesh, &mesh.edge_nodes.tet_edges);
  std::vector<std::array<VertexId, 2>> edges = edge_list(index);
  mesh.edge_nodes.points.resize(edges.size());
  for (std::size_t e = 0; e < edges.size(); ++e) mesh.edge_nodes.points[e] = 0.5 * (mesh.points[edges[e][0]] + mesh.points[edges[e][1]]);
  set_face_edge_nodes(mesh, index, {});
  return edges;
}

void derive_face_edge_nodes(TetMesh& mesh) {
  std::vector<std::array<std::uint32_t, 6>> edge_of_tet;
  const EdgeIndex index = index_edges(mesh, &edge_of_tet);
  std::vector<std::uint32_t> node(index.other.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int k = 0; k < 6; ++k) node[edge_of_tet[t][k]] = mesh.edge_nodes.tet_edges[t][k];
  set_face_edge_nodes(mesh, index, node);
}

std::vector<MeshLabel> tet_labels(const TetMesh& mesh) {
  std::vector<MeshLabel> labels;
  for (const Tet& t : mesh.tets) labels.push_back(t.label);
  std::sort(labels.begin(), labels.end());
  labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
  return labels;
}

std::vector<std::array<MeshLabel, 2>> face_label_pairs(const TetMesh& mesh) {
  std::vector<std::array<MeshLabel, 2>> pairs;
  for (const Face& f : mesh.faces) pairs.push_back({f.inside, f.outside});
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

}  // namespace volmesh
