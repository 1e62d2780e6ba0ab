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

GreyLevelOracle::GreyLevelOracle(Volume volume, const GreyOracleOptions& options, const std::string& source)
    : grid_(volume.geometry()), volume_(std::move(volume)), iso_(options.iso), sign_(options.inside_above ? 1.0 : -1.0),
      label_(options.label) {
  // NaN voxels would make the interpolant undefined in eight cells each.
  check_finite(volume_, source);
  const VolumeSummary summary = summarize(volume_, VoxelMeaning::Grey);
  outside_value_ = resolve_outside_value(summary.min, summary.max, options, source);
  classify_cells();
}

void GreyLevelOracle::classify_cells() {
  const auto& n = grid_.nodes();
  row_words_ = static_cast<std::size_t>(n[0] + 63) / 64;
  const std::size_t rows = static_cast<std::size_t>(n[1] * n[2]);
  inside_.assign(row_words_ * rows, 0);
  mixed_.assign(row_words_ * rows, 0);
  // The object's voxels and their box (grown by one voxel it holds the whole object: the interpolant is a
  // convex combination of its cell's corners). The padding layer is outside.
  std::int64_t lo[3] = {n[0], n[1], n[2]}, hi[3] = {-1, -1, -1};
  with_nodes([&](const auto& node) {
    for (std::int64_t k = 1; k + 1 < n[2]; ++k)
      for (std::int64_t j = 1; j + 1 < n[1]; ++j) {
        std::uint64_t* row = &inside_[row_words_ * static_cast<std::size_t>(j + n[1] * k)];
        for (std::int64_t i = 1; i + 1 < n[0]; ++i) {
          if (!(node(i, j, k) > 0)) continue;
          row[i / 64] |= std::uint64_t{1} << (i % 64);
          const std::int64_t at[3] = {i - 1, j - 1, k - 1};
          for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], at[a]);
            hi[a] = std::max(hi[a], at[a]);
          }
        }
      }
  });
  for (int a = 0; a < 3; ++a) {
    box_.lo[a] = static_cast<double>(lo[a] - 1) * grid_.spacing()[a];
    box_.hi[a] = static_cast<double>(hi[a] + 1) * grid_.spacing()[a];
  }
  // A cell's corners are the nodes i, i+1 of four rows: all inside where the rows' AND has both bits, all
  // outside where their OR has neither. The last node of a row, column or layer starts no cell.
  for (std::int64_t k = 0; k + 1 < n[2]; ++k)
    for (std::int64_t j = 0; j + 1 < n[1]; ++j) {
      const auto row = [&](std::int64_t jj, std::int64_t kk) { return &inside_[row_words_ * static_cast<std::size_t>(jj + n[1] * kk)]; };
      const std::uint64_t *r0 = row(j, k), *r1 = row(j + 1, k), *r2 = row(j, k + 1), *r3 = row(j + 1, k + 1);
      std::uint64_t* m = &mixed_[row_words_ * static_cast<std::size_t>(j + n[1] * k)];
      for (std::size_t w = 0; w < row_words_; ++w) {
        const auto next = [&](const std::uint64_t* r) { return w + 1 < row_words_ ? r[w + 1] : 0; };
        const std::uint64_t all = r0[w] & r1[w] & r2[w] & r3[w], any = r0[w] | r1[w] | r2[w] | r3[w];
        const std::uint64_t all_next = next(r0) & next(r1) & next(r2) & next(r3), any_next = next(r0) | next(r1) | next(r2) | next(r3);
        // Bit i of the shifted words: node i + 1.
        const std::uint64_t all_right = all >> 1 | all_next << 63, any_right = any >> 1 | any_next << 63;
        m[w] = ~((all & all_right) | ~(any | any_right));
      }
    }
}

Vec3 GreyLevelOracle::grid_to_world(Vec3 p) const { return grid_.to_world(p); }

double GreyLevelOracle::g_at(Vec3 p) const {
  return with_nodes([&](const auto& node) { return detail::grey_g_at(grid_, node, sign_ * (outside_value_ - iso_), p); });
}

double GreyLevelOracle::value_at(Vec3 p) const { return iso_ + sign_ * g_at(p); }

Label GreyLevelOracle::subdomain_at(Vec3 p) const { return g_at(p) > 0 ? label_ : 0; }

void GreyLevelOracle::crossings(Vec3 a, Vec3 b, std::vector<Crossing>& out) const {
  with_nodes([&](const auto& node) {
    detail::grey_crossings(grid_, node, sign_ * (outside_value_ - iso_), label_, a, b, out,
                           [this](std::int64_t i, std::int64_t j, std::int64_t k) { return uniform(i, j, k); });
  });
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
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i, ++n) c[n] = inside_node(i, j, k);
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
