// Test fixture shared by the oracle, sparse-oracle and mesher tests: random disjoint balls, and a label
// image of them (the "50 small balls" cases of the issues).
#pragma once

#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "volmesh/image/volume.hpp"

namespace volmesh::test {

struct BallSpec {
  unsigned seed = 0;
  double lo = 0, hi = 0;                   // centres uniform in [lo, hi]^3 (voxels, unit spacing)
  double min_radius = 1, max_radius = 3;   // voxels
  double gap = 2;                          // smallest distance between two balls' surfaces
  int count = 50;
};

inline std::vector<std::pair<Vec3, double>> random_balls(const BallSpec& spec) {
  std::mt19937 rng(spec.seed);
  std::uniform_real_distribution<double> pos(spec.lo, spec.hi), rad(spec.min_radius, spec.max_radius);
  std::vector<std::pair<Vec3, double>> balls;
  while (static_cast<int>(balls.size()) < spec.count) {
    const Vec3 c{pos(rng), pos(rng), pos(rng)};
    const double r = rad(rng);
    bool apart = true;
    for (const auto& [c2, r2] : balls) apart &= norm(c - c2) > r + r2 + spec.gap;
    if (apart) balls.push_back({c, r});
  }
  return balls;
}

// A uint8 label map over `geometry`: voxel (i, j, k) gets label_at(i, j, k).
template <class LabelAt>
Volume label_image(const ImageGeometry& geometry, LabelAt label_at) {
  std::vector<std::uint8_t> v(static_cast<std::size_t>(geometry.voxel_count()));
  std::size_t n = 0;
  for (std::int64_t k = 0; k < geometry.size[2]; ++k)
    for (std::int64_t j = 0; j < geometry.size[1]; ++j)
      for (std::int64_t i = 0; i < geometry.size[0]; ++i, ++n) v[n] = static_cast<std::uint8_t>(label_at(i, j, k));
  return Volume(geometry, std::move(v));
}

// A uint8 label map over `geometry` (voxel centres at integer coordinates): ball b gets label b + 1, or 1
// for every ball when `one_label` is set (the last ball containing a voxel wins).
inline Volume ball_label_image(const ImageGeometry& geometry, const std::vector<std::pair<Vec3, double>>& balls, bool one_label) {
  return label_image(geometry, [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    int label = 0;
    for (std::size_t b = 0; b < balls.size(); ++b)
      if (norm(Vec3{static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)} - balls[b].first) <= balls[b].second)
        label = one_label ? 1 : static_cast<int>(b + 1);
    return label;
  });
}

}  // namespace volmesh::test
