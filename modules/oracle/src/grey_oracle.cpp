#include "volmesh/oracle/grey_oracle.hpp"

#include <algorithm>
#include <cmath>

#include "volmesh/oracle/detail/cell_oracles.hpp"
#include "seeds.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/image/summary.hpp"

namespace volmesh {

double resolve_outside_value(double min, double max, const GreyOracleOptions& options, const std::string& source) {
  check_isovalue(min, max, options.iso, source);
  if (options.label == 0) throw Error(ErrorCode::InvalidArgument, source + ": the object's label must not be 0 (0 is outside)");
  const double outside = options.outside_value.value_or(options.inside_above ? min : max);
  if ((options.inside_above ? 1.0 : -1.0) * (outside - options.iso) > 0)
    throw Error(ErrorCode::InvalidArgument, source + ": outside value " + std::to_string(outside) + " is inside the object (" +
                                                (options.inside_above ? "above" : "below") + " isovalue " + std::to_string(options.iso) + ")");
  return outside;
}

GreyLevelOracle::GreyLevelOracle(const Volume& volume, const GreyOracleOptions& options, const std::string& source)
    : grid_(volume.geometry()), iso_(options.iso), sign_(options.inside_above ? 1.0 : -1.0), label_(options.label) {
  // NaN voxels would make the interpolant undefined in eight cells each.
  check_finite(volume, source);
  const VolumeSummary summary = summarize(volume, VoxelMeaning::Grey);
  outside_value_ = resolve_outside_value(summary.min, summary.max, options, source);
  values_.assign(grid_.node_count(), static_cast<float>(outside_value_));
  box_ = grid_.fill(volume, [&](std::size_t n, double value) {
    values_[n] = static_cast<float>(value);
    return sign_ * (value - iso_) > 0;
  });
}

Vec3 GreyLevelOracle::grid_to_world(Vec3 p) const { return grid_.to_world(p); }

double GreyLevelOracle::g_at(Vec3 p) const {
  return detail::grey_g_at(grid_, [this](std::int64_t i, std::int64_t j, std::int64_t k) { return node(i, j, k); },
                           sign_ * (outside_value_ - iso_), p);
}

double GreyLevelOracle::value_at(Vec3 p) const { return iso_ + sign_ * g_at(p); }

Label GreyLevelOracle::subdomain_at(Vec3 p) const { return g_at(p) > 0 ? label_ : 0; }

void GreyLevelOracle::crossings(Vec3 a, Vec3 b, std::vector<Crossing>& out) const {
  detail::grey_crossings(grid_, [this](std::int64_t i, std::int64_t j, std::int64_t k) { return node(i, j, k); },
                         sign_ * (outside_value_ - iso_), label_, a, b, out);
}

std::pair<Volume, Vec3> GreyLevelOracle::node_classes() const {
  // Node classes around the object (the padding layer is outside): 1 inside, 0 outside. Only the nodes
  // of the object's box matter, which for a mostly empty image is a small part of the grid.
  const auto [lo, hi] = grid_.node_range(box_);
  ImageGeometry nodes;
  for (int a = 0; a < 3; ++a) nodes.size[a] = hi[a] - lo[a] + 1;
  Volume classes(nodes, ScalarType::UInt8);
  auto& c = std::get<VoxelBuffer<std::uint8_t>>(classes.storage());
  std::size_t n = 0;
  for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
    for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i, ++n) c[n] = node(i, j, k) > 0;
  const Vec3 origin = grid_.first_node() + Vec3{lo[0] * grid_.spacing().x, lo[1] * grid_.spacing().y, lo[2] * grid_.spacing().z};
  return {std::move(classes), origin};
}

std::vector<SurfaceSeed> GreyLevelOracle::seeds() const {
  const auto [classes, origin] = node_classes();
  return detail::grid_seeds(*this, classes, origin, grid_.spacing());
}

ComponentCensus GreyLevelOracle::component_census(const KeepComponent& keep, int volume_samples) const {
  const auto [classes, origin] = node_classes();
  return detail::grid_component_census(*this, classes, origin, grid_.spacing(), keep, volume_samples);
}

}  // namespace volmesh
