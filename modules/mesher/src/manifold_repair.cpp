// The paper's guarantees need a sample fine enough for the local feature size; where the criteria are
// coarser than a thin part or a junction of three labels, a label's boundary can come out pinched (an
// edge with 4 triangles of one label's surface, or two sheets touching at a vertex). Like CGAL Mesh_3's
// manifold criterion (Refine_facets_manifold_base), these places are refined: around each pinched vertex
// (or edge end) the largest surface Delaunay ball gets its centre inserted, and refinement resumes.
#include <algorithm>
#include <map>
#include <set>
#include <tuple>

#include "levels.hpp"
#include "volmesh/mesh/surface_topology.hpp"

namespace volmesh::mesher {

std::vector<Vec3> manifold_repair_points(const Complex& complex, const RefineCriteria& criteria) {
  struct Side {
    Cell cell;
    int facet;
  };
  // Each label's boundary: the facets between cells of different labels, each once (from the side of the
  // smaller label), with the vertices' insertion indices as keys. (No labelled cell touches an infinite
  // one: the far corners keep the hull away from the domain.)
  std::map<Label, std::vector<SurfaceTriangle>> surfaces;
  std::map<Label, std::vector<Side>> sides;
  const Rt& rt = complex.triangulation();
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c)
    for (int i = 0; i < 4; ++i) {
      const Label a = c->info().label, b = complex.label_of(c->neighbor(i));
      if (a >= b) continue;
      const SurfaceTriangle t{c->vertex((i + 1) & 3)->info().index, c->vertex((i + 2) & 3)->info().index, c->vertex((i + 3) & 3)->info().index};
      for (const Label l : {a, b})
        if (l != 0) {
          surfaces[l].push_back(t);
          sides[l].push_back({c, i});
        }
    }
  // Around each pinched edge or vertex, the largest surface Delaunay ball (not under the minimum size).
  std::vector<Vec3> centers;
  for (const auto& [label, triangles] : surfaces) {
    std::set<std::uint64_t> bad;
    for (const auto& e : nonmanifold_edges(triangles)) bad.insert(e.begin(), e.end());
    for (const std::uint64_t v : pinched_vertices(triangles)) bad.insert(v);
    if (bad.empty()) continue;
    std::map<std::uint64_t, const FacetBall*> biggest;
    for (std::size_t f = 0; f < triangles.size(); ++f) {
      const FacetBall* ball = sides.at(label)[f].cell->info().facets.get(sides.at(label)[f].facet);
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
