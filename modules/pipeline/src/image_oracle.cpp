#include "image_oracle.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "volmesh/oracle/grey_oracle.hpp"
#include "volmesh/oracle/label_oracle.hpp"
#include "volmesh/oracle_vdb/vdb_oracle.hpp"

namespace volmesh::detail {

namespace {

// The fraction of voxels inside the object (grey level) or carrying a selected label.
double object_fraction(const Volume& volume, const ImageOracleOptions& options) {
  std::int64_t inside = 0;
  volume.visit([&](const auto& voxels) {
    for (const auto v : voxels) {
      const double x = static_cast<double>(v);
      if (options.iso) {
        inside += options.inside_above ? x > *options.iso : x < *options.iso;
      } else if (x != 0) {
        inside += options.labels.empty() || std::find(options.labels.begin(), options.labels.end(), static_cast<Label>(x)) != options.labels.end();
      }
    }
  });
  return static_cast<double>(inside) / static_cast<double>(std::max<std::int64_t>(volume.voxel_count(), 1));
}

}  // namespace

bool is_vdb_file(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return extension == ".vdb";
}

std::unique_ptr<Oracle> make_image_oracle(Volume volume, const ImageOracleOptions& options, const std::string& source, bool* chose_sparse) {
  bool sparse = options.sparse == SparseMode::On;
  if (options.sparse == SparseMode::Auto)
    sparse = volume.voxel_count() >= (std::int64_t{1} << 26) && options.smooth_sigma_mm == 0 && object_fraction(volume, options) < 0.1;
  if (chose_sparse) *chose_sparse = sparse;
  if (options.iso) {
    GreyOracleOptions grey;
    grey.iso = *options.iso;
    grey.inside_above = options.inside_above;
    if (sparse) return make_sparse_grey_oracle(volume, grey, source);
    return std::make_unique<GreyLevelOracle>(std::move(volume), grey, source);
  }
  LabelOracleOptions labels;
  labels.labels = options.labels;
  labels.smooth_sigma_mm = options.smooth_sigma_mm;
  labels.preserve_volumes = options.preserve_volumes;
  if (sparse) return make_sparse_label_oracle(volume, labels, source);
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
