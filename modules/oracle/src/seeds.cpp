#include "seeds.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

#include "volmesh/image/filters.hpp"

namespace volmesh::detail {
namespace {

// The grid point of node (i, j, k).
Vec3 node_point(Vec3 origin, Vec3 spacing, std::int64_t i, std::int64_t j, std::int64_t k) {
  return {origin.x + static_cast<double>(i) * spacing.x, origin.y + static_cast<double>(j) * spacing.y, origin.z + static_cast<double>(k) * spacing.z};
}

}  // namespace

std::array<double, 3> lattice_point(std::size_t cell, int index, int points) {
  // splitmix64 of the cell: three shifts in [0, 1).
  std::uint64_t z = static_cast<std::uint64_t>(cell) + 0x9e3779b97f4a7c15ull;
  std::array<double, 3> p;
  constexpr std::uint64_t kGenerator = 19;
  std::uint64_t step = static_cast<std::uint64_t>(index);
  for (double& x : p) {
    z += 0x9e3779b97f4a7c15ull;
    std::uint64_t h = z;
    h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ull;
    h = (h ^ (h >> 27)) * 0x94d049bb133111ebull;
    h ^= h >> 31;
    const double shift = static_cast<double>(h >> 11) * 0x1.0p-53;
    x = (static_cast<double>(step % static_cast<std::uint64_t>(points)) + 0.5) / points + shift;
    x -= std::floor(x);
    step *= kGenerator;
  }
  return p;
}

std::vector<SurfaceSeed> grid_seeds(const Oracle& oracle, const Volume& node_labels, Vec3 origin, Vec3 spacing) {
  const Components components = connected_components(node_labels);
  const auto& ids = std::get<VoxelBuffer<std::uint32_t>>(components.ids.storage());
  const auto& size = node_labels.geometry().size;
  const std::int64_t stride[3] = {1, size[0], size[0] * size[1]};

  std::set<std::pair<std::uint32_t, std::uint32_t>> seen;
  std::vector<SurfaceSeed> seeds;
  std::vector<Crossing> cut;
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const std::int64_t n = node_labels.linear_index(i, j, k);
        const std::int64_t index[3] = {i, j, k};
        for (int axis = 0; axis < 3; ++axis) {
          if (index[axis] + 1 >= size[axis]) continue;
          const std::int64_t m = n + stride[axis];
          const std::uint32_t a = ids[static_cast<std::size_t>(n)], b = ids[static_cast<std::size_t>(m)];
          if (a == b || node_labels.value(n) == node_labels.value(m)) continue;
          if (!seen.insert({std::min(a, b), std::max(a, b)}).second) continue;
          const Vec3 p = node_point(origin, spacing, i, j, k);
          Vec3 q = p;
          q[axis] += spacing[axis];
          cut.clear();
          oracle.crossings(p, q, cut);
          if (cut.empty()) continue;  // the node classes differ but the interpolant does not cross here
          const Crossing& c = cut.front();
          seeds.push_back({c.point, std::max(c.before, c.after), std::min(c.before, c.after)});
        }
      }
  return seeds;
}

namespace {

// ComponentCensus::volume_mm3 over the cells between the nodes (a label region reaches at most half a cell
// beyond its nodes, and the nodes cover the labels' box grown by one).
std::map<Label, double> grid_volumes(const Oracle& oracle, const Volume& node_labels, Vec3 origin, Vec3 spacing, int samples) {
  const auto& size = node_labels.geometry().size;
  const double cell_mm3 = spacing.x * spacing.y * spacing.z, sample_mm3 = cell_mm3 / (samples * samples * samples);
  std::map<std::int64_t, Label> label_of_class;  // the oracle's label at a node of each class
  std::map<Label, double> volume;
  const std::int64_t corner[8] = {0, 1, size[0], size[0] + 1, size[0] * size[1], size[0] * size[1] + 1, size[0] * size[1] + size[0],
                                  size[0] * size[1] + size[0] + 1};
  for (std::int64_t k = 0; k + 1 < size[2]; ++k)
    for (std::int64_t j = 0; j + 1 < size[1]; ++j)
      for (std::int64_t i = 0; i + 1 < size[0]; ++i) {
        const std::int64_t n = node_labels.linear_index(i, j, k);
        const Vec3 p = node_point(origin, spacing, i, j, k);
        const std::int64_t first = static_cast<std::int64_t>(node_labels.value(n));
        bool uniform = true;
        for (int c = 1; c < 8 && uniform; ++c) uniform = static_cast<std::int64_t>(node_labels.value(n + corner[c])) == first;
        if (uniform) {
          if (first == 0) continue;
          auto it = label_of_class.find(first);
          if (it == label_of_class.end()) it = label_of_class.emplace(first, oracle.subdomain_at(p)).first;
          volume[it->second] += cell_mm3;
          continue;
        }
        for (int c = 0; c < samples; ++c)
          for (int b = 0; b < samples; ++b)
            for (int a = 0; a < samples; ++a) {
              const Label label = oracle.subdomain_at(p + Vec3{(a + 0.5) / samples * spacing.x, (b + 0.5) / samples * spacing.y, (c + 0.5) / samples * spacing.z});
              if (label != 0) volume[label] += sample_mm3;
            }
      }
  return volume;
}

}  // namespace

ComponentCensus grid_component_census(const Oracle& oracle, const Volume& node_labels, Vec3 origin, Vec3 spacing, const KeepComponent& keep,
                                      int volume_samples) {
  const Components components = connected_components(node_labels);
  const auto& ids = std::get<VoxelBuffer<std::uint32_t>>(components.ids.storage());
  const auto& size = node_labels.geometry().size;
  const auto node = [&](std::int64_t i, std::int64_t j, std::int64_t k) { return node_point(origin, spacing, i, j, k); };
  // Nodes and first node per component (ids are numbered in scan order of their first node).
  std::vector<std::size_t> count, first;
  for (std::size_t n = 0; n < ids.size(); ++n) {
    if (node_labels.value(static_cast<std::int64_t>(n)) == 0) continue;
    if (ids[n] >= count.size()) {
      count.resize(ids[n] + 1, 0);
      first.resize(ids[n] + 1, n);
    }
    ++count[ids[n]];
  }
  ComponentCensus census;
  census.step_mm = spacing;
  if (volume_samples > 0) census.volume_mm3 = grid_volumes(oracle, node_labels, origin, spacing, volume_samples);
  std::vector<std::size_t> slot(count.size(), 0);  // 0: not kept; else index + 1 in census.kept
  const double largest = std::max({spacing.x, spacing.y, spacing.z});
  for (std::size_t id = 0; id < count.size(); ++id) {
    if (count[id] == 0) continue;
    const std::int64_t n = static_cast<std::int64_t>(first[id]);
    const Label label = oracle.subdomain_at(node(n % size[0], n / size[0] % size[1], n / (size[0] * size[1])));
    ++census.count[label];
    census.points[label] += static_cast<std::int64_t>(count[id]);
    if (!keep(label, count[id])) continue;
    census.kept.push_back({label, {}, largest, spacing});
    census.kept.back().points.reserve(count[id]);
    slot[id] = census.kept.size();
  }
  if (census.kept.empty()) return census;
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const std::int64_t n = node_labels.linear_index(i, j, k);
        if (node_labels.value(n) == 0) continue;
        const std::size_t s = slot[ids[static_cast<std::size_t>(n)]];
        if (s != 0) census.kept[s - 1].points.push_back(node(i, j, k));
      }
  return census;
}

}  // namespace volmesh::detail
