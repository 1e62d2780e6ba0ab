// The paper's guarantees need a sample fine enough for the local feature size; where the criteria are
// coarser than a thin part or a junction of three labels, a label's boundary can come out pinched (an
// edge with 4 triangles of one label's surface, or two sheets touching at a vertex). Like CGAL Mesh_3's
// manifold criterion (Refine_facets_manifold_base), these places are refined: around each pinched vertex
// (or edge end) the largest surface Delaunay ball gets its centre inserted, and refinement resumes.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include "label_surfaces.hpp"
#include "levels.hpp"

namespace volmesh::mesher {

namespace {

// The refinement cannot resolve a pinch that the true surface itself has at the scale of the minimum size:
// in a label map, where two voxels of a label touch along an edge with another label across, the labels'
// interpolants tie along that edge and the two sheets of the interface really cross. Inserting points
// there only refines towards the tie (on the brodmann atlas: 30 rounds and 10,175 points without getting
// closer; the manifold fix decides such places instead). These probes ask the oracle whether the label
// itself is pinched within `radius` of the defect.

// On a circle around the edge's midpoint, perpendicular to it, the label holds two arcs or more.
bool truly_pinched_at_edge(const Oracle& oracle, Label label, Vec3 a, Vec3 b, double radius) {
  const Vec3 m = 0.5 * (a + b), d = (1 / norm(b - a)) * (b - a);
  Vec3 u, w;
  perpendicular_axes(d, u, w);
  constexpr int kSteps = 16;
  const auto in = [&](int k) {
    const double angle = 2 * kPi * k / kSteps;
    return oracle.subdomain_at(m + radius * (std::cos(angle) * u + std::sin(angle) * w)) == label;
  };
  int changes = 0;
  bool previous = in(0);
  for (int k = 1; k <= kSteps; ++k) {
    const bool current = in(k % kSteps);
    changes += current != previous;
    previous = current;
  }
  return changes >= 4;
}

// On a small sphere around the vertex (26 directions, those of a cube's faces, edges and corners), the
// label or the rest falls into two pieces or more.
bool truly_pinched_at_vertex(const Oracle& oracle, Label label, Vec3 v, double radius) {
  std::vector<std::array<int, 3>> directions;
  for (int z = -1; z <= 1; ++z)
    for (int y = -1; y <= 1; ++y)
      for (int x = -1; x <= 1; ++x)
        if (x || y || z) directions.push_back({x, y, z});
  const std::size_t n = directions.size();
  std::vector<bool> in(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3 offset{double(directions[k][0]), double(directions[k][1]), double(directions[k][2])};
    in[k] = oracle.subdomain_at(v + (radius / norm(offset)) * offset) == label;
  }
  // Neighbours on the cube's surface: one step apart in each coordinate, on a common face.
  std::vector<std::size_t> parent(n);
  for (std::size_t k = 0; k < n; ++k) parent[k] = k;
  const auto root = [&](std::size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (std::size_t p = 0; p < n; ++p)
    for (std::size_t q = p + 1; q < n; ++q) {
      bool near = true, common_face = false;
      for (int a = 0; a < 3; ++a) {
        near &= std::abs(directions[p][a] - directions[q][a]) <= 1;
        common_face |= directions[p][a] == directions[q][a] && directions[p][a] != 0;
      }
      if (near && common_face && in[p] == in[q]) parent[root(p)] = root(q);
    }
  int pieces[2] = {0, 0};
  for (std::size_t k = 0; k < n; ++k) pieces[in[k] ? 1 : 0] += root(k) == k;
  return pieces[0] >= 2 || pieces[1] >= 2;
}

}  // namespace

std::vector<Vec3> manifold_repair_points(const Complex& complex, const RefineCriteria& criteria, ThreadTeam& team) {
  // Probed at a few minimum sizes: with the default of a tenth of a voxel, a quarter of a voxel.
  const double probe_mm = 2.5 * criteria.min_size_mm;
  // Around each pinched edge or vertex the true surface is not pinched at, the largest surface Delaunay
  // ball (not under the minimum size).
  std::vector<Vec3> centers;
  for (const auto& [label, surface] : label_surfaces(complex, team)) {
    const std::vector<SurfaceTriangle>& triangles = surface.triangles;
    const auto edges = nonmanifold_edges(triangles);
    const auto vertices = pinched_vertices(triangles);
    if (edges.empty() && vertices.empty()) continue;
    std::map<std::uint64_t, Vec3> position;
    for (std::size_t f = 0; f < triangles.size(); ++f)
      for (int k = 0; k < 3; ++k) position[triangles[f][k]] = mesher::position(surface.sides[f].cell->vertex((surface.sides[f].facet + 1 + k) & 3));
    std::set<std::uint64_t> bad;
    for (const auto& e : edges)
      if (probe_mm == 0 || !truly_pinched_at_edge(complex.oracle(), label, position.at(e[0]), position.at(e[1]), probe_mm)) bad.insert(e.begin(), e.end());
    for (const std::uint64_t v : vertices)
      if (probe_mm == 0 || !truly_pinched_at_vertex(complex.oracle(), label, position.at(v), probe_mm)) bad.insert(v);
    if (bad.empty()) continue;
    std::map<std::uint64_t, const FacetBall*> biggest;
    for (std::size_t f = 0; f < triangles.size(); ++f) {
      const FacetBall* ball = surface.sides[f].cell->info().facets.get(surface.sides[f].facet);
      if (!ball || (criteria.min_size_mm > 0 && ball->radius < criteria.min_size_mm)) continue;
      for (const std::uint64_t v : triangles[f])
        if (bad.count(v) && (!biggest[v] || ball->radius > biggest[v]->radius)) biggest[v] = ball;
    }
    for (const auto& [v, ball] : biggest)
      if (ball) centers.push_back(ball->center);
  }
  // In a fixed order, each point once: the result does not depend on map or pointer order.
  std::sort(centers.begin(), centers.end(), [](Vec3 p, Vec3 q) { return std::make_tuple(p.x, p.y, p.z) < std::make_tuple(q.x, q.y, q.z); });
  centers.erase(std::unique(centers.begin(), centers.end()), centers.end());
  return centers;
}

}  // namespace volmesh::mesher
