#include "label_surfaces.hpp"

namespace volmesh::mesher {

std::map<Label, LabelSurface> label_surfaces(const Complex& complex) {
  std::map<Label, LabelSurface> surfaces;
  const Rt& rt = complex.triangulation();
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c)
    for (int i = 0; i < 4; ++i) {
      const Label a = c->info().label, b = complex.label_of(c->neighbor(i));
      if (a >= b) continue;
      const SurfaceTriangle t{c->vertex((i + 1) & 3)->info().index, c->vertex((i + 2) & 3)->info().index, c->vertex((i + 3) & 3)->info().index};
      for (const Label l : {a, b})
        if (l != 0) {
          surfaces[l].triangles.push_back(t);
          surfaces[l].sides.push_back({c, i});
        }
    }
  return surfaces;
}

}  // namespace volmesh::mesher
