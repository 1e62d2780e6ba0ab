#include "image_oracle.hpp"

#include <algorithm>
#include <cmath>

#include "volmesh/oracle/grey_oracle.hpp"
#include "volmesh/oracle/label_oracle.hpp"

namespace volmesh::detail {

std::unique_ptr<Oracle> make_image_oracle(const Volume& volume, const ImageOracleOptions& options, const std::string& source) {
  if (options.iso) {
    GreyOracleOptions grey;
    grey.iso = *options.iso;
    grey.inside_above = options.inside_above;
    return std::make_unique<GreyLevelOracle>(volume, grey, source);
  }
  LabelOracleOptions labels;
  labels.labels = options.labels;
  labels.smooth_sigma_mm = options.smooth_sigma_mm;
  return std::make_unique<LabelOracle>(volume, labels, source);
}

double surface_distance(const Oracle& oracle, const ImageGeometry& geometry, Vec3 p, double radius_mm) {
  // The oracle's grid frame: index * spacing.
  const Vec3 index = geometry.world_to_index(p);
  const Vec3 q{index.x * geometry.spacing_mm.x, index.y * geometry.spacing_mm.y, index.z * geometry.spacing_mm.z};
  static thread_local std::vector<Crossing> cut;
  double best = radius_mm;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        // One of each pair of opposite directions: the first non-zero component positive.
        const int first = dx != 0 ? dx : dy != 0 ? dy : dz;
        if (first <= 0) continue;
        const Vec3 d = (radius_mm / std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz))) * Vec3{double(dx), double(dy), double(dz)};
        cut.clear();
        oracle.crossings(q - d, q + d, cut);
        for (const Crossing& c : cut) best = std::min(best, std::abs(2 * c.t - 1) * radius_mm);
      }
  return best;
}

}  // namespace volmesh::detail
