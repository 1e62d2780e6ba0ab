// Every component survives (Lemma 3 of the paper wants a vertex of the restricted surface on every
// component of the boundary): the oracle's seeds put a sample point on each, but a component much smaller
// than the sampling around it can end with no restricted facet and no cell of its label at all (on the
// brodmann atlas at the defaults, 84 of its 197 components, 1 to 7 voxels each). Those are found after
// refinement and given surface points of their own.
#include <algorithm>
#include <cmath>

#include "levels.hpp"

namespace volmesh::mesher {

bool component_present(const Complex& complex, const LabelComponent& component, Cell& hint) {
  for (const Vec3& p : component.points) {
    hint = complex.locate(p, hint);
    if (complex.label_of(hint) == component.label) return true;
  }
  return false;
}

ComponentSurface component_surface(const Oracle& oracle, const LabelComponent& component) {
  std::vector<Vec3> directions;
  for (int z = -1; z <= 1; ++z)
    for (int y = -1; y <= 1; ++y)
      for (int x = -1; x <= 1; ++x)
        if ((x != 0) + (y != 0) + (z != 0) != 2 && (x || y || z)) {  // axes and body diagonals
          const Vec3 d{double(x), double(y), double(z)};
          directions.push_back((1 / norm(d)) * d);
        }
  const double reach = 1.5 * component.spacing_mm;
  const std::size_t n = component.points.size(), from = std::min<std::size_t>(n, 8);
  ComponentSurface surface;
  std::vector<Crossing> cut;
  for (std::size_t k = 0; k < from; ++k) {
    const Vec3 start = component.points[k * n / from];
    for (const Vec3& d : directions) {
      cut.clear();
      oracle.crossings(start, start + reach * d, cut);
      if (cut.empty()) continue;
      surface.points.push_back(cut.front().point);
      surface.extent_mm = std::max(surface.extent_mm, norm(cut.front().point - start));
    }
  }
  return surface;
}

}  // namespace volmesh::mesher
