#include "seeds.hpp"

#include <algorithm>
#include <set>
#include <utility>

#include "volmesh/image/filters.hpp"

namespace volmesh::detail {

std::vector<SurfaceSeed> grid_seeds(const Oracle& oracle, const Volume& node_labels, Vec3 origin, Vec3 spacing) {
  const Components components = connected_components(node_labels);
  const auto& ids = std::get<std::vector<std::uint32_t>>(components.ids.storage());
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
          const Vec3 p{origin.x + static_cast<double>(i) * spacing.x, origin.y + static_cast<double>(j) * spacing.y,
                       origin.z + static_cast<double>(k) * spacing.z};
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

ComponentCensus grid_component_census(const Oracle& oracle, const Volume& node_labels, Vec3 origin, Vec3 spacing, const KeepComponent& keep) {
  const Components components = connected_components(node_labels);
  const auto& ids = std::get<std::vector<std::uint32_t>>(components.ids.storage());
  const auto& size = node_labels.geometry().size;
  const auto node = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return Vec3{origin.x + static_cast<double>(i) * spacing.x, origin.y + static_cast<double>(j) * spacing.y, origin.z + static_cast<double>(k) * spacing.z};
  };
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
  std::vector<std::size_t> slot(count.size(), 0);  // 0: not kept; else index + 1 in census.kept
  const double largest = std::max({spacing.x, spacing.y, spacing.z});
  for (std::size_t id = 0; id < count.size(); ++id) {
    if (count[id] == 0) continue;
    const std::int64_t n = static_cast<std::int64_t>(first[id]);
    const Label label = oracle.subdomain_at(node(n % size[0], n / size[0] % size[1], n / (size[0] * size[1])));
    ++census.count[label];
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
