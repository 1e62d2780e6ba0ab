// Boundary slivers handed to the label across the surface (boundary_flip.hpp).
#include "boundary_flip.hpp"

#include <algorithm>
#include <array>
#include <utility>
#include <vector>

#include "collapse.hpp"
#include "dihedral.hpp"

namespace volmesh::mesher {
namespace {

using Key = std::array<VertexId, 3>;

Key face_key(const Tet& t, int opposite) {
  Key k;
  for (int i = 0, n = 0; i < 4; ++i)
    if (i != opposite) k[n++] = t.v[i];
  std::sort(k.begin(), k.end());
  return k;
}

constexpr int kSweeps = 8;

// One sweep: flips the slivers whose neighbourhoods no earlier flip of this sweep touched (the surface
// data below is this sweep's). Only tets near the slivers are looked at.
std::int64_t flip_sweep(TetMesh& mesh, double target_deg, std::vector<char>& alive) {
  std::vector<std::pair<double, std::uint32_t>> slivers;
  for (std::uint32_t t = 0; t < mesh.tets.size(); ++t) {
    if (!alive[t]) continue;
    const Tet& tet = mesh.tets[t];
    const Vec3 p[4] = {mesh.points[tet.v[0]], mesh.points[tet.v[1]], mesh.points[tet.v[2]], mesh.points[tet.v[3]]};
    const double angle = min_dihedral_deg(p);
    if (angle < target_deg) slivers.emplace_back(angle, t);
  }
  if (slivers.empty()) return 0;
  std::sort(slivers.begin(), slivers.end());
  std::vector<char> near(mesh.points.size(), 0);
  for (const auto& [angle, t] : slivers)
    for (VertexId v : mesh.tets[t].v) near[v] = 1;
  // The faces of the tets at those vertices, with the tets on their sides (one on the outer boundary).
  std::vector<std::pair<Key, std::uint32_t>> sides;
  for (std::uint32_t t = 0; t < mesh.tets.size(); ++t) {
    if (!alive[t] || std::none_of(mesh.tets[t].v.begin(), mesh.tets[t].v.end(), [&](VertexId v) { return near[v] != 0; })) continue;
    for (int f = 0; f < 4; ++f) sides.emplace_back(face_key(mesh.tets[t], f), t);
  }
  std::sort(sides.begin(), sides.end());
  const auto label_across = [&](std::uint32_t t, int f) {
    const Key k = face_key(mesh.tets[t], f);
    auto it = std::lower_bound(sides.begin(), sides.end(), std::pair{k, std::uint32_t{0}});
    for (; it != sides.end() && it->first == k; ++it)
      if (it->second != t) return mesh.tets[it->second].label;
    return MeshLabel{0};
  };
  // The surface edges among those faces (faces with different labels on their sides), with label pairs.
  using LabelPair = std::pair<MeshLabel, MeshLabel>;
  std::vector<std::pair<std::array<VertexId, 2>, LabelPair>> surface_edges;
  for (std::size_t i = 0; i < sides.size();) {
    std::size_t j = i + 1;
    while (j < sides.size() && sides[j].first == sides[i].first) ++j;
    const MeshLabel l = mesh.tets[sides[i].second].label, m = j == i + 2 ? mesh.tets[sides[i + 1].second].label : 0;
    // A face seen from one tet only may be an inner face whose other tet is not near: only the outer
    // boundary when that tet has all three face vertices near, which the faces of slivers do.
    if (l != m) {
      const Key& k = sides[i].first;
      const LabelPair pair{std::min(l, m), std::max(l, m)};
      for (int e = 0; e < 3; ++e) surface_edges.push_back({{k[e], k[(e + 1) % 3]}, pair});
    }
    i = j;
  }
  for (auto& [e, pair] : surface_edges)
    if (e[0] > e[1]) std::swap(e[0], e[1]);
  std::sort(surface_edges.begin(), surface_edges.end());
  surface_edges.erase(std::unique(surface_edges.begin(), surface_edges.end()), surface_edges.end());
  const auto in_surface = [&](VertexId a, VertexId b, LabelPair pair) {
    return std::binary_search(surface_edges.begin(), surface_edges.end(), std::pair{std::array<VertexId, 2>{std::min(a, b), std::max(a, b)}, pair});
  };
  const auto surface_degree = [&](VertexId v, LabelPair pair) {
    int degree = 0;
    for (const auto& [e, p] : surface_edges) degree += p == pair && (e[0] == v || e[1] == v);
    return degree;
  };

  std::vector<char> touched(mesh.points.size(), 0);
  std::int64_t flipped = 0;
  for (const auto& [angle, t] : slivers) {
    Tet& tet = mesh.tets[t];
    if (std::any_of(tet.v.begin(), tet.v.end(), [&](VertexId v) { return touched[v] != 0; })) continue;
    int boundary[4], n = 0;
    MeshLabel across[4];
    for (int f = 0; f < 4; ++f) {
      across[f] = label_across(t, f);
      if (across[f] != tet.label) boundary[n++] = f;
    }
    // Exactly two faces on the surface, to one label: the faces opposite local vertices f0 and f1 share the
    // edge (c, d) of the other two; the sliver's other two faces share the edge (f0, f1).
    if (n != 2 || across[boundary[0]] != across[boundary[1]]) continue;
    const MeshLabel other = across[boundary[0]];
    const LabelPair pair{std::min(tet.label, other), std::max(tet.label, other)};
    const VertexId a = tet.v[boundary[0]], b = tet.v[boundary[1]];
    if (in_surface(a, b, pair)) continue;  // the flipped edge would be in four faces
    // The old edge's ends keep three faces at least (at a vertex of three, the flip would fold the surface
    // onto itself).
    int c = 0;
    while (c == boundary[0] || c == boundary[1]) ++c;
    const int d = 6 - boundary[0] - boundary[1] - c;
    if (surface_degree(tet.v[c], pair) < 4 || surface_degree(tet.v[d], pair) < 4) continue;
    tet.label = other;
    if (other == 0) alive[t] = 0;
    for (VertexId v : tet.v) touched[v] = 1;
    ++flipped;
  }
  return flipped;
}
}  // namespace

std::int64_t flip_boundary_slivers(TetMesh& mesh, double target_deg) {
  std::vector<char> alive(mesh.tets.size(), 1);
  std::int64_t flipped = 0;
  for (int sweep = 0; sweep < kSweeps; ++sweep) {
    const std::int64_t now = flip_sweep(mesh, target_deg, alive);
    flipped += now;
    if (now == 0) break;
  }
  if (flipped > 0) compact_mesh(mesh, alive);
  return flipped;
}

}  // namespace volmesh::mesher
