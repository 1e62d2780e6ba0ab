#include "initial_sample.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>

namespace volmesh::mesher {

std::vector<Vec3> initial_sample(const Oracle& oracle, const RefineCriteria& criteria) {
  const Box3 box = oracle.bounding_box();
  const Vec3 extent = box.hi - box.lo;
  const double longest = std::max({extent.x, extent.y, extent.z});
  // A few facet sizes (or, with no facet size, many facet distances), but between 8 and 64 steps across.
  double step = criteria.facet_size_mm > 0 ? 4 * criteria.facet_size_mm : 4 * criteria.facet_distance_mm * 8;
  step = std::clamp(step, longest / 64, longest / 8);
  std::vector<Vec3> candidates;
  for (const SurfaceSeed& seed : oracle.seeds()) candidates.push_back(seed.point);
  int n[3];
  for (int a = 0; a < 3; ++a) n[a] = static_cast<int>(std::ceil(extent[a] / step)) + 1;
  std::vector<Crossing> cut;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const Vec3 p = box.lo + Vec3{i * step, j * step, k * step};
        for (int axis = 0; axis < 3; ++axis) {
          Vec3 q = p;
          q[axis] += step;
          cut.clear();
          oracle.crossings(p, q, cut);
          for (const Crossing& x : cut) candidates.push_back(x.point);
        }
      }
  // Greedy thinning on a hash grid of cell size `spacing`.
  const double spacing = step / 3;
  std::map<std::array<std::int64_t, 3>, std::vector<Vec3>> grid;
  std::vector<Vec3> kept;
  for (const Vec3& c : candidates) {
    std::array<std::int64_t, 3> key;
    for (int a = 0; a < 3; ++a) key[a] = static_cast<std::int64_t>(std::floor((c[a] - box.lo[a]) / spacing));
    bool close = false;
    for (int dz = -1; dz <= 1 && !close; ++dz)
      for (int dy = -1; dy <= 1 && !close; ++dy)
        for (int dx = -1; dx <= 1 && !close; ++dx) {
          const auto it = grid.find({key[0] + dx, key[1] + dy, key[2] + dz});
          if (it == grid.end()) continue;
          for (const Vec3& other : it->second) close |= norm(other - c) < spacing;
        }
    if (close) continue;
    grid[key].push_back(c);
    kept.push_back(c);
  }
  return kept;
}

}  // namespace volmesh::mesher
