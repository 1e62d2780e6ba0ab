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

}  // namespace

std::int64_t flip_boundary_slivers(TetMesh& mesh, double target_deg) {
  // Each face with the tets on its sides (a face on the outer boundary has one).
  std::vector<std::pair<Key, std::uint32_t>> sides;
  sides.reserve(4 * mesh.tets.size());
  for (std::uint32_t t = 0; t < mesh.tets.size(); ++t)
    for (int f = 0; f < 4; ++f) sides.emplace_back(face_key(mesh.tets[t], f), t);
  std::sort(sides.begin(), sides.end());
  const auto label_across = [&](std::uint32_t t, int f) {
    const Key k = face_key(mesh.tets[t], f);
    auto it = std::lower_bound(sides.begin(), sides.end(), std::pair{k, std::uint32_t{0}});
    for (; it != sides.end() && it->first == k; ++it)
      if (it->second != t) return mesh.tets[it->second].label;
    return MeshLabel{0};
  };
  // Edges of the surfaces, with the label pairs of their faces (sorted: lookups by binary search).
  std::vector<std::pair<std::array<VertexId, 2>, std::pair<MeshLabel, MeshLabel>>> surface_edges;
  for (const Face& f : mesh.faces)
    for (int k = 0; k < 3; ++k) {
      const VertexId a = f.v[k], b = f.v[(k + 1) % 3];
      surface_edges.push_back({{std::min(a, b), std::max(a, b)}, {f.inside, f.outside}});
    }
  std::sort(surface_edges.begin(), surface_edges.end());
  const auto in_surface = [&](VertexId a, VertexId b, MeshLabel l, MeshLabel m) {
    const std::array<VertexId, 2> e{std::min(a, b), std::max(a, b)};
    auto it = std::lower_bound(surface_edges.begin(), surface_edges.end(), std::pair{e, std::pair<MeshLabel, MeshLabel>{-1, -1}});
    for (; it != surface_edges.end() && it->first == e; ++it)
      if (it->second == std::pair{l, m} || it->second == std::pair{m, l}) return true;
    return false;
  };

  // Edges at v of the surface between l and m.
  std::vector<std::pair<VertexId, std::pair<MeshLabel, MeshLabel>>> ends;
  for (const auto& [e, pair] : surface_edges) {
    ends.push_back({e[0], pair});
    ends.push_back({e[1], pair});
  }
  std::sort(ends.begin(), ends.end());
  const auto surface_degree = [&](VertexId v, MeshLabel l, MeshLabel m) {
    const auto first = std::lower_bound(ends.begin(), ends.end(), std::pair{v, std::pair<MeshLabel, MeshLabel>{-1, -1}});
    int degree = 0;
    for (auto it = first; it != ends.end() && it->first == v; ++it) degree += it->second == std::pair{l, m} || it->second == std::pair{m, l};
    return degree / 2;  // each edge appears in the two faces beside it
  };

  std::vector<std::pair<double, std::uint32_t>> slivers;
  for (std::uint32_t t = 0; t < mesh.tets.size(); ++t) {
    const Tet& tet = mesh.tets[t];
    const Vec3 p[4] = {mesh.points[tet.v[0]], mesh.points[tet.v[1]], mesh.points[tet.v[2]], mesh.points[tet.v[3]]};
    const double angle = min_dihedral_deg(p);
    if (angle < target_deg) slivers.emplace_back(angle, t);
  }
  std::sort(slivers.begin(), slivers.end());

  std::vector<char> alive(mesh.tets.size(), 1), touched(mesh.points.size(), 0);
  std::int64_t flipped = 0;
  for (const auto& [angle, t] : slivers) {
    Tet& tet = mesh.tets[t];
    // Tets sharing a vertex with one already flipped are left for the next call: the surface edges above
    // are those before this call.
    if (std::any_of(tet.v.begin(), tet.v.end(), [&](VertexId v) { return touched[v]; })) continue;
    int boundary[4], n = 0;
    MeshLabel across[4];
    for (int f = 0; f < 4; ++f) {
      across[f] = label_across(t, f);
      if (across[f] != tet.label) boundary[n++] = f;
    }
    // Exactly two faces on the surface, to one label: the faces opposite local vertices f0 and f1 share the
    // edge of the other two vertices; the sliver's other faces share the edge (f0, f1).
    if (n != 2 || across[boundary[0]] != across[boundary[1]]) continue;
    const MeshLabel other = across[boundary[0]];
    const VertexId a = tet.v[boundary[0]], b = tet.v[boundary[1]];
    if (in_surface(a, b, tet.label, other)) continue;  // the flipped edge would be in four faces
    // The old edge's ends keep three faces at least (at a vertex of three, the flip would fold the surface
    // onto itself).
    const int c = [&] {
      for (int k = 0; k < 4; ++k)
        if (k != boundary[0] && k != boundary[1]) return k;
      return 0;
    }();
    const int d = 6 - boundary[0] - boundary[1] - c;
    if (surface_degree(tet.v[c], tet.label, other) < 4 || surface_degree(tet.v[d], tet.label, other) < 4) continue;
    tet.label = other;
    if (other == 0) alive[t] = 0;
    for (VertexId v : tet.v) touched[v] = 1;
    ++flipped;
  }
  if (flipped > 0) compact_mesh(mesh, alive);
  return flipped;
}

}  // namespace volmesh::mesher
