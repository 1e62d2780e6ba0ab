#include "volmesh/mesh/surface_topology.hpp"

#include <algorithm>
#include <map>
#include <numeric>

namespace volmesh {

std::vector<std::array<std::uint64_t, 2>> nonmanifold_edges(const std::vector<SurfaceTriangle>& triangles) {
  std::map<std::array<std::uint64_t, 2>, int> uses;
  for (const SurfaceTriangle& t : triangles)
    for (int e = 0; e < 3; ++e) ++uses[{std::min(t[e], t[(e + 1) % 3]), std::max(t[e], t[(e + 1) % 3])}];
  std::vector<std::array<std::uint64_t, 2>> bad;
  for (const auto& [edge, count] : uses)
    if (count != 2) bad.push_back(edge);
  return bad;
}

std::vector<std::uint64_t> pinched_vertices(const std::vector<SurfaceTriangle>& triangles) {
  // For each vertex, the link edges (the opposite side of each incident triangle), then the number of
  // connected pieces of the link by union-find over its vertices.
  std::map<std::uint64_t, std::vector<std::array<std::uint64_t, 2>>> links;
  for (const SurfaceTriangle& t : triangles)
    for (int k = 0; k < 3; ++k) links[t[k]].push_back({t[(k + 1) % 3], t[(k + 2) % 3]});
  std::vector<std::uint64_t> pinched;
  for (const auto& [vertex, link] : links) {
    std::vector<std::uint64_t> nodes;
    for (const auto& e : link) nodes.insert(nodes.end(), e.begin(), e.end());
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    std::vector<std::size_t> parent(nodes.size());
    std::iota(parent.begin(), parent.end(), 0);
    const auto find = [&](std::size_t x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    const auto at = [&](std::uint64_t key) { return static_cast<std::size_t>(std::lower_bound(nodes.begin(), nodes.end(), key) - nodes.begin()); };
    std::size_t pieces = nodes.size();
    for (const auto& e : link) {
      const std::size_t a = find(at(e[0])), b = find(at(e[1]));
      if (a != b) {
        parent[a] = b;
        --pieces;
      }
    }
    if (pieces > 1) pinched.push_back(vertex);
  }
  return pinched;
}

}  // namespace volmesh
