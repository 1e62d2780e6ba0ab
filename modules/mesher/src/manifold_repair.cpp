// The paper's guarantees need a sample fine enough for the local feature size; where the criteria are
// coarser than a thin part or a junction of three labels, a label's boundary can come out pinched (an
// edge with 4 triangles of one label's surface, or two sheets touching at a vertex). Like CGAL Mesh_3's
// manifold criterion (Refine_facets_manifold_base), these places are refined: around each pinched vertex
// (or edge end) the largest surface Delaunay ball gets its centre inserted, and refinement resumes.
#include <algorithm>
#include <map>
#include <set>
#include <tuple>

#include "label_surfaces.hpp"
#include "levels.hpp"

namespace volmesh::mesher {

std::vector<Vec3> manifold_repair_points(const Complex& complex, const RefineCriteria& criteria) {
  // Around each pinched edge or vertex, the largest surface Delaunay ball (not under the minimum size).
  std::vector<Vec3> centers;
  for (const auto& [label, surface] : label_surfaces(complex)) {
    const std::vector<SurfaceTriangle>& triangles = surface.triangles;
    std::set<std::uint64_t> bad;
    for (const auto& e : nonmanifold_edges(triangles)) bad.insert(e.begin(), e.end());
    for (const std::uint64_t v : pinched_vertices(triangles)) bad.insert(v);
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
