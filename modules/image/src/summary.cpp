#include "volmesh/image/summary.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "volmesh/core/error.hpp"
#include "volmesh/image/filters.hpp"

namespace volmesh {

namespace {

std::pair<double, double> value_range(const Volume& volume) {
  return volume.visit([](const auto& v) {
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    return std::pair<double, double>(static_cast<double>(*lo), static_cast<double>(*hi));
  });
}

// Voxel counts per value, or an empty map as soon as more than `limit` distinct values are seen.
std::map<std::int64_t, std::int64_t> value_counts(const Volume& volume, std::size_t limit) {
  std::map<std::int64_t, std::int64_t> counts;
  volume.visit([&](const auto& v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    if constexpr (sizeof(T) == 1) {
      // One byte: count in a table, 25 M liver voxels in a few milliseconds.
      std::int64_t table[256] = {};
      for (T x : v) ++table[static_cast<std::uint8_t>(x)];
      for (int b = 0; b < 256; ++b)
        if (table[b]) counts[static_cast<std::int64_t>(static_cast<T>(static_cast<std::uint8_t>(b)))] = table[b];
    } else {
      for (T x : v) {
        ++counts[static_cast<std::int64_t>(x)];
        if (counts.size() > limit) {
          counts.clear();
          return;
        }
      }
    }
  });
  if (counts.size() > limit) counts.clear();
  return counts;
}

std::string number(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

}  // namespace

std::map<std::int64_t, std::int64_t> label_voxel_counts(const Volume& volume) {
  if (!is_integer(volume.type()))
    throw Error(ErrorCode::InvalidArgument, "a " + std::string(to_string(volume.type())) + " image has no labels");
  return value_counts(volume, std::numeric_limits<std::size_t>::max());
}

VolumeSummary summarize(const Volume& volume, VoxelMeaning meaning) {
  VolumeSummary s;
  s.geometry = volume.geometry();
  s.type = volume.type();
  std::tie(s.min, s.max) = value_range(volume);
  if (meaning == VoxelMeaning::Labels && !is_integer(volume.type()))
    throw Error(ErrorCode::InvalidArgument, "a " + std::string(to_string(volume.type())) + " image cannot be read as a label map");
  if (meaning == VoxelMeaning::Grey || !is_integer(volume.type())) return s;

  const std::size_t limit = meaning == VoxelMeaning::Labels ? std::numeric_limits<std::size_t>::max() : kMaxAutoLabels;
  const auto counts = value_counts(volume, limit);
  if (counts.empty()) return s;  // Auto: too many distinct values for a label map
  s.is_label_map = true;
  const Components components = connected_components(volume);
  for (const auto& [value, voxels] : counts) {
    const auto c = components.count_per_value.find(value);
    s.labels.push_back({value, voxels, c == components.count_per_value.end() ? 0 : c->second});
  }
  return s;
}

void check_finite(const Volume& volume, const std::string& source) {
  if (is_integer(volume.type())) return;
  volume.visit([&](const auto& voxels) {
    std::int64_t bad = 0, first = -1;
    for (std::size_t i = 0; i < voxels.size(); ++i)
      if (!std::isfinite(static_cast<double>(voxels[i]))) {
        if (first < 0) first = static_cast<std::int64_t>(i);
        ++bad;
      }
    if (bad == 0) return;
    const auto& size = volume.geometry().size;
    const std::int64_t i = first % size[0], j = first / size[0] % size[1], k = first / (size[0] * size[1]);
    throw Error(ErrorCode::BadData, source + ": " + std::to_string(bad) + " voxels are NaN or infinite (first at index " +
                                        std::to_string(i) + "," + std::to_string(j) + "," + std::to_string(k) + ")");
  });
}

void check_isovalue(const Volume& volume, double iso, const std::string& source) {
  const auto [lo, hi] = value_range(volume);
  check_isovalue(lo, hi, iso, source);
}

void check_isovalue(double lo, double hi, double iso, const std::string& source) {
  if (!(iso > lo && iso < hi))
    throw Error(ErrorCode::InvalidArgument, source + ": isovalue " + number(iso) + " is outside the image's value range [" +
                                                number(lo) + ", " + number(hi) + "], so there is no surface to mesh");
}

void check_label_type(ScalarType type, const std::string& source) {
  if (!is_integer(type))
    throw Error(ErrorCode::InvalidArgument, source + ": a " + std::string(to_string(type)) + " image is not a label map; give an isovalue to mesh it as grey levels");
}

void check_label_map(const Volume& volume, const std::string& source) {
  check_label_type(volume.type(), source);
  const auto [lo, hi] = value_range(volume);
  if (lo == 0 && hi == 0) throw Error(ErrorCode::BadData, source + ": label map is empty (every voxel is 0), nothing to mesh");
  // Labels are 32-bit signed in the mesh and its formats: a uint32 label of 2^31 or more became a negative
  // number and ended as an internal error.
  const double last = static_cast<double>(std::numeric_limits<std::int32_t>::max()), first = static_cast<double>(std::numeric_limits<std::int32_t>::min());
  if (hi > last || lo < first)
    throw Error(ErrorCode::BadData, source + ": label " + number(hi > last ? hi : lo) + " is outside the label values volmesh meshes (" + number(first) +
                                        " to " + number(last) + ")");
}

}  // namespace volmesh
