#include "volmesh/mesh/tet_mesh.hpp"

#include <algorithm>
#include <tuple>

#include "mesh_detail.hpp"

namespace volmesh {

double orientation(Vec3 a, Vec3 b, Vec3 c, Vec3 d) { return dot(b - a, cross(c - a, d - a)); }

double signed_volume(const TetMesh& mesh, const Tet& t) {
  return orientation(mesh.points[t.v[0]], mesh.points[t.v[1]], mesh.points[t.v[2]], mesh.points[t.v[3]]) / 6;
}

namespace detail {

std::vector<TetFace> tet_faces(const TetMesh& mesh) {
  std::vector<TetFace> faces;
  faces.reserve(mesh.tets.size() * 4);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int f = 0; f < 4; ++f) {
      TetFace face;
      face.tet = static_cast<std::uint32_t>(t);
      face.local = static_cast<std::uint8_t>(f);
      for (int k = 0; k < 3; ++k) face.key[k] = mesh.tets[t].v[kOutwardFace[f][k]];
      std::sort(face.key.begin(), face.key.end());
      faces.push_back(face);
    }
  std::sort(faces.begin(), faces.end(), [](const TetFace& a, const TetFace& b) { return std::tie(a.key, a.tet, a.local) < std::tie(b.key, b.tet, b.local); });
  return faces;
}

Face outward_face(const TetMesh& mesh, const TetFace& f, MeshLabel outside) { return volmesh::outward_face(mesh.tets[f.tet], f.local, outside); }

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
  const std::vector<detail::TetFace> all = detail::tet_faces(mesh);
  std::vector<Face> faces;
  for (std::size_t i = 0; i < all.size();) {
    std::size_t j = i + 1;
    while (j < all.size() && all[j].key == all[i].key) ++j;
    if (j - i == 1) {
      faces.push_back(detail::outward_face(mesh, all[i], 0));
    } else if (j - i == 2) {
      const MeshLabel a = mesh.tets[all[i].tet].label, b = mesh.tets[all[i + 1].tet].label;
      // An interface is written from the side of the smaller label.
      if (a != b) faces.push_back(detail::outward_face(mesh, a < b ? all[i] : all[i + 1], std::max(a, b)));
    }
    i = j;
  }
  sort_faces(faces);
  return faces;
}

std::size_t fix_orientation(TetMesh& mesh) {
  std::size_t flipped = 0;
  for (Tet& t : mesh.tets)
    if (signed_volume(mesh, t) < 0) {
      std::swap(t.v[2], t.v[3]);
      ++flipped;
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
  }
  return flipped;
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
