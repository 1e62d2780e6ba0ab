#include "label_surfaces.hpp"

#include "volmesh/core/parallel.hpp"

namespace volmesh::mesher {

std::map<Label, LabelSurface> label_surfaces(const Complex& complex, ThreadTeam& team) {
  // By chunks of the finite cells (listed first: the container has no random access) on the threads, each
  // chunk's surfaces joined in chunk order: the order of one pass over the cells. The pass reads every cell
  // and its four neighbours' labels, a whole-complex scan each manifold repair round and manifold fix
  // round (perf: 1.4% of a skull-S run each).
  const std::vector<Cell> cells = complex.finite_cells();
  constexpr std::size_t kGrain = 32768;
  std::vector<std::map<Label, LabelSurface>> parts(chunk_count(cells.size(), kGrain));
  // On a ThreadTeam (the refiner's own, between its batches) rather than parallel_chunks (oneTBB):
  // ThreadSanitizer cannot see the ordering oneTBB's uninstrumented library makes (it reported the
  // refinement's earlier writes as races with this scan's reads).
  team.chunks(cells.size(), kGrain, [&](std::size_t chunk, std::size_t begin, std::size_t end) {
    std::map<Label, LabelSurface>& surfaces = parts[chunk];
    for (std::size_t k = begin; k < end; ++k) {
      const Cell c = cells[k];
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
    }
  });
  std::map<Label, LabelSurface> surfaces;
  for (const auto& part : parts)
    for (const auto& [label, piece] : part) {
      LabelSurface& s = surfaces[label];
      s.triangles.insert(s.triangles.end(), piece.triangles.begin(), piece.triangles.end());
      s.sides.insert(s.sides.end(), piece.sides.begin(), piece.sides.end());
    }
  return surfaces;
}

}  // namespace volmesh::mesher
