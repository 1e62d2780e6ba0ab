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

std::vector<LabelComponent> grid_small_components(const Oracle& oracle, const Volume& node_labels, Vec3 origin, Vec3 spacing, std::size_t max_points) {
  const Components components = connected_components(node_labels);
  const auto& ids = std::get<std::vector<std::uint32_t>>(components.ids.storage());
  const auto& size = node_labels.geometry().size;
  // Nodes per component, then the small ones' nodes in scan order.
  std::vector<std::size_t> count;
  for (std::size_t n = 0; n < ids.size(); ++n) {
    if (node_labels.value(static_cast<std::int64_t>(n)) == 0) continue;
    if (ids[n] >= count.size()) count.resize(ids[n] + 1, 0);
    ++count[ids[n]];
  }
  std::vector<std::size_t> slot(count.size(), 0);  // 0: not small; else index + 1 in `small`
  std::vector<LabelComponent> small;
  const double largest = std::max({spacing.x, spacing.y, spacing.z});
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const std::int64_t n = node_labels.linear_index(i, j, k);
        if (node_labels.value(n) == 0) continue;
        const std::uint32_t id = ids[static_cast<std::size_t>(n)];
        if (count[id] > max_points) continue;
        const Vec3 p{origin.x + static_cast<double>(i) * spacing.x, origin.y + static_cast<double>(j) * spacing.y,
                     origin.z + static_cast<double>(k) * spacing.z};
        if (slot[id] == 0) {
          small.push_back({oracle.subdomain_at(p), {}, largest});
          slot[id] = small.size();
        }
        small[slot[id] - 1].points.push_back(p);
      }
  return small;
}

}  // namespace volmesh::detail
