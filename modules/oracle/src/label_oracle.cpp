#include "volmesh/oracle/label_oracle.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "volmesh/oracle/detail/cell_oracles.hpp"
#include "seeds.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/image/filters.hpp"
#include "volmesh/image/summary.hpp"

namespace volmesh {

std::vector<Label> label_classes(const std::vector<Label>& present, const LabelOracleOptions& options, const std::string& source) {
  std::vector<Label> chosen = options.labels.empty() ? present : options.labels;
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  if (chosen.empty()) throw Error(ErrorCode::BadData, source + ": label map is empty (every voxel is 0), nothing to mesh");
  for (Label l : chosen)
    if (l == 0 || std::find(present.begin(), present.end(), l) == present.end())
      throw Error(ErrorCode::InvalidArgument, source + ": label " + std::to_string(l) + (l == 0 ? " is the background" : " does not occur in the image"));
  if (chosen.size() >= 65535) throw Error(ErrorCode::InvalidArgument, source + ": more than 65534 labels");
  chosen.insert(chosen.begin(), 0);
  return chosen;
}

LabelOracle::LabelOracle(const Volume& volume, const LabelOracleOptions& options, const std::string& source)
    : grid_(volume.geometry()) {
  check_label_map(volume, source);
  std::vector<Label> present;
  for (const auto& [value, voxels] : label_voxel_counts(volume))
    if (value != 0) present.push_back(static_cast<Label>(value));
  label_of_class_ = label_classes(present, options, source);
  std::map<std::int64_t, std::uint16_t> class_of;
  for (std::size_t c = 1; c < label_of_class_.size(); ++c) class_of[label_of_class_[c]] = static_cast<std::uint16_t>(c);

  classes_.assign(grid_.node_count(), 0);
  std::vector<double> voxels_mm3(label_of_class_.size(), 0);
  const Vec3 h = grid_.spacing();
  box_ = grid_.fill(volume, [&](std::size_t n, double value) {
    const auto it = value == 0 ? class_of.end() : class_of.find(static_cast<std::int64_t>(value));
    if (it == class_of.end()) return false;
    classes_[n] = it->second;
    voxels_mm3[it->second] += h.x * h.y * h.z;
    return true;
  });
  if (options.smooth_sigma_mm < 0 || !std::isfinite(options.smooth_sigma_mm))
    throw Error(ErrorCode::InvalidArgument, source + ": smoothing sigma " + std::to_string(options.smooth_sigma_mm) + " mm must be >= 0");
  if (options.smooth_sigma_mm > 0) smooth(options.smooth_sigma_mm);
  if (options.preserve_volumes) preserve_volumes(voxels_mm3);
}

LabelOracle::CellSplit LabelOracle::split_cells() const {
  const auto [lo, hi] = grid_.node_range(box_);
  const Vec3 h = grid_.spacing();
  CellSplit split;
  split.uniform_mm3.assign(label_of_class_.size(), 0);
  for (std::int64_t k = lo[2]; k < hi[2]; ++k)
    for (std::int64_t j = lo[1]; j < hi[1]; ++j)
      for (std::int64_t i = lo[0]; i < hi[0]; ++i) {
        const std::uint16_t first = node(i, j, k);
        const bool uniform = node(i + 1, j, k) == first && node(i, j + 1, k) == first && node(i + 1, j + 1, k) == first && node(i, j, k + 1) == first &&
                             node(i + 1, j, k + 1) == first && node(i, j + 1, k + 1) == first && node(i + 1, j + 1, k + 1) == first;
        if (uniform) split.uniform_mm3[first] += h.x * h.y * h.z;
        else split.mixed.push_back(grid_.index(i, j, k));
      }
  return split;
}

namespace {

constexpr double kSlopeOffset = 0.02;

}  // namespace

void LabelOracle::add_cell_volume(std::size_t n, int points, const std::vector<double>& offsets, double sign, std::vector<double>& volume,
                                  std::vector<double>* gain) const {
  // A class's interpolated indicator at a point: its corner values weighted trilinearly, plus its offset
  // (without smoothing the corner values are 1 where the corner's class is it, so the sum is the weights
  // of its corners).
  const auto& nodes = grid_.nodes();
  const auto i = static_cast<std::int64_t>(n) % nodes[0], j = static_cast<std::int64_t>(n) / nodes[0] % nodes[1],
             k = static_cast<std::int64_t>(n) / (nodes[0] * nodes[1]);
  const std::uint16_t corners[8] = {node(i, j, k),     node(i + 1, j, k),     node(i, j + 1, k),     node(i + 1, j + 1, k),
                                    node(i, j, k + 1), node(i + 1, j, k + 1), node(i, j + 1, k + 1), node(i + 1, j + 1, k + 1)};
  // The distinct corner classes in increasing order (ties go to the smaller), and each corner's slot.
  std::uint16_t classes[8];
  std::copy(corners, corners + 8, classes);
  std::sort(classes, classes + 8);
  const int count = static_cast<int>(std::unique(classes, classes + 8) - classes);
  const std::vector<double> none;
  const auto corner_values = indicators(none);
  double at_corner[8][8];
  for (int m = 0; m < count; ++m) corner_values(classes[m], i, j, k, corners, at_corner[m]);
  const Vec3 h = grid_.spacing();
  const double sample_mm3 = sign * h.x * h.y * h.z / points;
  double offset[8];
  for (int m = 0; m < count; ++m) offset[m] = offsets.empty() ? 0 : offsets[classes[m]];
  for (int p = 0; p < points; ++p) {
    double w[8], value[8];
    const std::array<double, 3> u = detail::lattice_point(n, p, points);
    detail::trilinear_weights(u[0], u[1], u[2], w);
    for (int m = 0; m < count; ++m) {
      value[m] = offset[m];
      for (int d = 0; d < 8; ++d) value[m] += w[d] * at_corner[m][d];
    }
    int best = 0;
    for (int m = 1; m < count; ++m)
      if (value[m] > value[best]) best = m;
    volume[classes[best]] += sample_mm3;
    if (gain == nullptr) continue;
    // Another class takes the sample if its offset alone rises past the winner's value (never the
    // winner's own loss: raising its offset keeps it).
    for (int m = 0; m < count; ++m)
      if (m != best && value[m] + kSlopeOffset > value[best]) (*gain)[classes[m]] += sample_mm3 / kSlopeOffset;
  }
}

void LabelOracle::preserve_volumes(const std::vector<double>& target_mm3) {
  // Volumes by 64 points in each mixed cell, as the refiner's census measures them (4^3).
  constexpr int kPoints = 64;
  const CellSplit split = split_cells();
  const std::size_t classes = label_of_class_.size();
  std::vector<double> offsets(classes, 0), volume = split.uniform_mm3, gain(classes, 0);
  for (const std::size_t n : split.mixed) add_cell_volume(n, kPoints, offsets, 1, volume, &gain);
  // Damped Jacobi-Newton steps on the labels' volumes as functions of their offsets: each label moves by
  // half its volume error over its volume's derivative in its own offset. The other labels' offsets
  // change a label's volume too (an interface moves with the difference of its two offsets), as much as
  // its own for a label enclosed by labels; the half step converges there, the full one can oscillate
  // (a secant on all labels at once diverged on JHU). A label within a thousandth of its voxels' volume
  // is left as it is; a step resamples only the cells that hold a label whose offset moved.
  constexpr int kSteps = 8;
  constexpr double kClose = 1e-3, kDamping = 0.5;
  std::vector<char> moved(classes, 0);
  for (int step = 0; step < kSteps; ++step) {
    std::vector<double> next = offsets;
    bool any = false;
    for (std::size_t c = 1; c < classes; ++c) {
      const double error = target_mm3[c] - volume[c];
      moved[c] = 0;
      if (std::abs(error) <= kClose * target_mm3[c] || !(gain[c] > 0)) continue;
      next[c] = std::clamp(offsets[c] + kDamping * error / gain[c], -kMaxVolumeOffset, kMaxVolumeOffset);
      moved[c] = next[c] != offsets[c];
      any = any || moved[c];
    }
    if (!any) break;
    const auto& nodes = grid_.nodes();
    const std::size_t dx = 1, dy = static_cast<std::size_t>(nodes[0]), dz = static_cast<std::size_t>(nodes[0] * nodes[1]);
    std::vector<std::size_t> touched;
    for (const std::size_t n : split.mixed) {
      const std::size_t corner[8] = {n, n + dx, n + dy, n + dx + dy, n + dz, n + dx + dz, n + dy + dz, n + dx + dy + dz};
      if (std::any_of(corner, corner + 8, [&](std::size_t m) { return moved[classes_[m]] != 0; })) touched.push_back(n);
    }
    // Taking the touched cells' old volumes off and adding their new ones samples them twice: when they
    // are most cells, all are sampled once instead.
    if (2 * touched.size() > split.mixed.size()) {
      volume = split.uniform_mm3;
      std::fill(gain.begin(), gain.end(), 0);
      for (const std::size_t n : split.mixed) add_cell_volume(n, kPoints, next, 1, volume, &gain);
    } else {
      for (const std::size_t n : touched) {
        add_cell_volume(n, kPoints, offsets, -1, volume, &gain);
        add_cell_volume(n, kPoints, next, 1, volume, &gain);
      }
    }
    offsets = next;
  }
  offsets_ = offsets;
  // Smoothed indicators can be near-equal at a node, where an offset changes the arg-max: the node classes
  // follow, and the volumes are measured again over the cells as they are now.
  if (!smoothed_.empty()) {
    classify_nodes(offsets_);
    const CellSplit now = split_cells();
    volume = now.uniform_mm3;
    for (const std::size_t n : now.mixed) add_cell_volume(n, kPoints, offsets_, 1, volume);
  }
  for (std::size_t c = 1; c < classes; ++c) {
    volume_offsets_[label_of_class_[c]] = offsets[c];
    volume_errors_[label_of_class_[c]] = volume[c] / target_mm3[c] - 1;
  }
}

void LabelOracle::smooth(double sigma_mm) {
  const auto& nodes = grid_.nodes();
  const std::size_t classes = label_of_class_.size();
  // Each label's node box, grown by 3 sigma (plus one node) where its smoothed indicator is not negligible.
  std::vector<std::array<std::int64_t, 3>> lo(classes, nodes), hi(classes, {-1, -1, -1});
  std::size_t n = 0;
  for (std::int64_t k = 0; k < nodes[2]; ++k)
    for (std::int64_t j = 0; j < nodes[1]; ++j)
      for (std::int64_t i = 0; i < nodes[0]; ++i, ++n) {
        const std::uint16_t c = classes_[n];
        if (c == 0) continue;
        const std::int64_t at[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) {
          lo[c][a] = std::min(lo[c][a], at[a]);
          hi[c][a] = std::max(hi[c][a], at[a]);
        }
      }
  smoothed_.assign(classes, Crop{});
  std::array<std::int64_t, 3> union_lo = nodes, union_hi{-1, -1, -1};
  for (std::size_t c = 1; c < classes; ++c) {
    Crop& crop = smoothed_[c];
    ImageGeometry g;
    for (int a = 0; a < 3; ++a) {
      const auto margin = static_cast<std::int64_t>(std::ceil(3 * sigma_mm / grid_.spacing()[a])) + 1;
      crop.lo[a] = std::max<std::int64_t>(0, lo[c][a] - margin);
      crop.size[a] = std::min(nodes[a] - 1, hi[c][a] + margin) - crop.lo[a] + 1;
      g.size[a] = crop.size[a];
      g.spacing_mm[a] = grid_.spacing()[a];
      union_lo[a] = std::min(union_lo[a], crop.lo[a]);
      union_hi[a] = std::max(union_hi[a], crop.lo[a] + crop.size[a] - 1);
    }
    std::vector<float> indicator(static_cast<std::size_t>(g.voxel_count()));
    std::size_t m = 0;
    for (std::int64_t k = 0; k < g.size[2]; ++k)
      for (std::int64_t j = 0; j < g.size[1]; ++j)
        for (std::int64_t i = 0; i < g.size[0]; ++i, ++m)
          indicator[m] = classes_[grid_.index(crop.lo[0] + i, crop.lo[1] + j, crop.lo[2] + k)] == c;
    Volume smoothed = gaussian_smooth(Volume(g, std::move(indicator)), sigma_mm);
    crop.values = std::move(std::get<VoxelBuffer<float>>(smoothed.storage())).to_vector();
  }
  // The background's indicator is what the labels leave: 1 - sum of theirs (indicators sum to 1 before
  // smoothing, and smoothing is linear), 1 beyond every label's box.
  Crop& background = smoothed_[0];
  background.outside = 1;
  background.lo = union_lo;
  for (int a = 0; a < 3; ++a) background.size[a] = union_hi[a] - union_lo[a] + 1;
  background.values.assign(static_cast<std::size_t>(background.size[0] * background.size[1] * background.size[2]), 1.0f);
  for (std::size_t c = 1; c < classes; ++c)
    for_each_node_of(smoothed_[c], [&](std::size_t at, std::size_t in_background, std::size_t) {
      background.values[in_background] -= smoothed_[c].values[at];
    });
  classify_nodes({});
}

template <class F>
void LabelOracle::for_each_node_of(const Crop& crop, F&& f) const {
  const Crop& background = smoothed_[0];
  std::size_t at = 0;
  for (std::int64_t k = 0; k < crop.size[2]; ++k)
    for (std::int64_t j = 0; j < crop.size[1]; ++j)
      for (std::int64_t i = 0; i < crop.size[0]; ++i, ++at) {
        const std::int64_t bi = crop.lo[0] + i - background.lo[0], bj = crop.lo[1] + j - background.lo[1], bk = crop.lo[2] + k - background.lo[2];
        f(at, static_cast<std::size_t>(bi + background.size[0] * (bj + background.size[1] * bk)), grid_.index(crop.lo[0] + i, crop.lo[1] + j, crop.lo[2] + k));
      }
}

void LabelOracle::classify_nodes(const std::vector<double>& offsets) {
  // Node classes become the arg-max of the smoothed indicators plus offsets (ties to the smaller class:
  // strict > in increasing class order, background first). The background's crop covers every label's.
  const Crop& background = smoothed_[0];
  std::vector<double> best(background.values.begin(), background.values.end());
  std::fill(classes_.begin(), classes_.end(), 0);
  for (std::size_t c = 1; c < smoothed_.size(); ++c) {
    const double offset = offsets.empty() ? 0 : offsets[c];
    for_each_node_of(smoothed_[c], [&](std::size_t at, std::size_t in_background, std::size_t node) {
      const double value = static_cast<double>(smoothed_[c].values[at]) + offset;
      if (value > best[in_background]) {
        best[in_background] = value;
        classes_[node] = static_cast<std::uint16_t>(c);
      }
    });
  }
}

std::size_t LabelOracle::stored_indicator_values() const {
  std::size_t total = 0;
  for (const Crop& crop : smoothed_) total += crop.values.size();
  return total;
}

Vec3 LabelOracle::grid_to_world(Vec3 p) const { return grid_.to_world(p); }

Label LabelOracle::subdomain_at(Vec3 p) const {
  const auto nodes = [this](std::int64_t i, std::int64_t j, std::int64_t k) { return node(i, j, k); };
  if (smoothed_.empty() && offsets_.empty()) return label_of_class_[detail::label_class_at(grid_, nodes, p)];
  return label_of_class_[detail::label_class_at(grid_, nodes, p, indicators(offsets_))];
}

void LabelOracle::crossings(Vec3 a, Vec3 b, std::vector<Crossing>& out) const {
  const auto nodes = [this](std::int64_t i, std::int64_t j, std::int64_t k) { return node(i, j, k); };
  if (smoothed_.empty() && offsets_.empty())
    detail::label_crossings(grid_, nodes, label_of_class_, a, b, out);
  else
    detail::label_crossings(grid_, nodes, label_of_class_, a, b, out, indicators(offsets_));
}

std::pair<Volume, Vec3> LabelOracle::node_classes() const {
  // Only the nodes of the labels' box (grown by one node) can hold a boundary.
  const auto [lo, hi] = grid_.node_range(box_);
  ImageGeometry nodes;
  for (int a = 0; a < 3; ++a) nodes.size[a] = hi[a] - lo[a] + 1;
  std::vector<std::uint16_t> classes(static_cast<std::size_t>(nodes.voxel_count()));
  std::size_t n = 0;
  for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
    for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i, ++n) classes[n] = node(i, j, k);
  const Vec3 origin = grid_.first_node() + Vec3{lo[0] * grid_.spacing().x, lo[1] * grid_.spacing().y, lo[2] * grid_.spacing().z};
  return {Volume(nodes, std::move(classes)), origin};
}

std::vector<SurfaceSeed> LabelOracle::seeds() const {
  const auto [classes, origin] = node_classes();
  return detail::grid_seeds(*this, classes, origin, grid_.spacing());
}

ComponentCensus LabelOracle::component_census(const KeepComponent& keep, int volume_samples) const {
  const auto [classes, origin] = node_classes();
  if (!smoothed_.empty()) return detail::grid_component_census(*this, classes, origin, grid_.spacing(), keep, volume_samples);
  ComponentCensus census = detail::grid_component_census(*this, classes, origin, grid_.spacing(), keep, 0);
  if (volume_samples <= 0) return census;
  // The voxels' own indicators: the same samples as the generic count through subdomain_at, an order of
  // magnitude faster (the liver's census took 1.7 s that way).
  const CellSplit split = split_cells();
  std::vector<double> volume = split.uniform_mm3;
  for (const std::size_t n : split.mixed) add_cell_volume(n, volume_samples * volume_samples * volume_samples, offsets_, 1, volume);
  for (std::size_t c = 1; c < label_of_class_.size(); ++c)
    if (volume[c] > 0) census.volume_mm3[label_of_class_[c]] = volume[c];
  return census;
}

}  // namespace volmesh
