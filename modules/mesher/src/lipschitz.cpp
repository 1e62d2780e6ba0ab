#include "volmesh/mesher/criteria.hpp"

namespace volmesh {

std::vector<float> lipschitz_lift(const std::vector<float>& values, const std::array<std::int64_t, 3>& size, Vec3 spacing_mm) {
  std::vector<float> lifted = values;
  const auto index = [&](std::int64_t i, std::int64_t j, std::int64_t k) { return static_cast<std::size_t>(i + size[0] * (j + size[1] * k)); };
  // The 13 neighbours before a node in x-fastest order (and, mirrored, the 13 after it).
  std::vector<std::array<int, 3>> before;
  for (int dk = -1; dk <= 0; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di)
        if (dk < 0 || dj < 0 || (dj == 0 && di < 0)) before.push_back({di, dj, dk});
  bool changed = true;
  for (int sweep = 0; sweep < 10 && changed; ++sweep) {
    changed = false;
    for (const int direction : {1, -1})
      for (std::int64_t kk = 0; kk < size[2]; ++kk)
        for (std::int64_t jj = 0; jj < size[1]; ++jj)
          for (std::int64_t ii = 0; ii < size[0]; ++ii) {
            const std::int64_t i = direction > 0 ? ii : size[0] - 1 - ii, j = direction > 0 ? jj : size[1] - 1 - jj,
                               k = direction > 0 ? kk : size[2] - 1 - kk;
            float& here = lifted[index(i, j, k)];
            for (const auto& d : before) {
              const std::int64_t ni = i + direction * d[0], nj = j + direction * d[1], nk = k + direction * d[2];
              if (ni < 0 || nj < 0 || nk < 0 || ni >= size[0] || nj >= size[1] || nk >= size[2]) continue;
              const double step = norm(Vec3{d[0] * spacing_mm.x, d[1] * spacing_mm.y, d[2] * spacing_mm.z});
              const float through = static_cast<float>(lifted[index(ni, nj, nk)] + step);
              if (through < here) {
                here = through;
                changed = true;
              }
            }
          }
  }
  return lifted;
}

}  // namespace volmesh
