#include "volmesh/mesh/surface_topology.hpp"

#include <algorithm>
#include <numeric>

namespace volmesh {

// Both scans sort flat lists instead of filling maps: on skull-S (81k triangles, scanned by the manifold
// repair, the manifold fix and the check) the maps' node allocations were most of their time (perf).

std::vector<std::array<std::uint64_t, 2>> nonmanifold_edges(const std::vector<SurfaceTriangle>& triangles) {
  std::vector<std::array<std::uint64_t, 2>> edges;
  edges.reserve(3 * triangles.size());
  for (const SurfaceTriangle& t : triangles)
    for (int e = 0; e < 3; ++e) edges.push_back({std::min(t[e], t[(e + 1) % 3]), std::max(t[e], t[(e + 1) % 3])});
  std::sort(edges.begin(), edges.end());
  std::vector<std::array<std::uint64_t, 2>> bad;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i + 1;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i != 2) bad.push_back(edges[i]);
    i = j;
  }
  return bad;
}

std::vector<std::uint64_t> pinched_vertices(const std::vector<SurfaceTriangle>& triangles) {
  // For each vertex, the link edges (the opposite side of each incident triangle), then the number of
  // connected pieces of the link by union-find over its vertices.
  std::vector<std::array<std::uint64_t, 3>> links;  // vertex, link edge
  links.reserve(3 * triangles.size());
  for (const SurfaceTriangle& t : triangles)
    for (int k = 0; k < 3; ++k) links.push_back({t[k], t[(k + 1) % 3], t[(k + 2) % 3]});
  std::sort(links.begin(), links.end());
  std::vector<std::uint64_t> pinched, nodes;
  std::vector<std::size_t> parent;
  for (std::size_t i = 0; i < links.size();) {
    std::size_t j = i + 1;
    while (j < links.size() && links[j][0] == links[i][0]) ++j;
    nodes.clear();
    for (std::size_t e = i; e < j; ++e) nodes.insert(nodes.end(), {links[e][1], links[e][2]});
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    parent.resize(nodes.size());
    std::iota(parent.begin(), parent.end(), 0);
    const auto find = [&](std::size_t x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    const auto at = [&](std::uint64_t key) { return static_cast<std::size_t>(std::lower_bound(nodes.begin(), nodes.end(), key) - nodes.begin()); };
    std::size_t pieces = nodes.size();
    for (std::size_t e = i; e < j; ++e) {
      const std::size_t a = find(at(links[e][1])), b = find(at(links[e][2]));
      if (a != b) {
        parent[a] = b;
        --pieces;
      }
    }
    if (pieces > 1) pinched.push_back(links[i][0]);
    i = j;
  }
  return pinched;
}

}  // namespace volmesh
