#include "seeds.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>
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
  // The components as runs: 4 bytes a node for an id volume was most of a large CT's peak memory.
  const ComponentRuns components = component_runs(node_labels);
  const auto& runs = components.runs;
  const auto& size = node_labels.geometry().size;
  const std::int64_t ny = size[1], nz = size[2];
  const auto row_runs = [&](std::int64_t j, std::int64_t k) {
    const std::size_t row = static_cast<std::size_t>(j + ny * k);
    return std::make_pair(components.row_begin[row], components.row_begin[row + 1]);
  };

  // The grid edges between nodes of different classes, in the scan order of their first node (x fastest)
  // and then by axis; of each pair of components only the first edge is cut. Along x these are the ends of
  // the runs; along y and z, the first node of each overlap of a run with one of the next row or layer
  // holding another class (the other nodes of the overlap join the same two components).
  struct Edge {
    std::int64_t i;
    int axis;
    std::uint32_t a, b;
  };
  std::vector<Edge> edges;
  std::set<std::pair<std::uint32_t, std::uint32_t>> seen;
  std::vector<SurfaceSeed> seeds;
  std::vector<Crossing> cut;
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j) {
      edges.clear();
      const auto [begin, end] = row_runs(j, k);
      const auto value = [&](std::int64_t jj, std::int64_t kk, std::size_t r) { return node_labels.value(node_labels.linear_index(runs[r].x0, jj, kk)); };
      for (std::size_t r = begin; r + 1 < end; ++r) edges.push_back({runs[r].x1 - 1, 0, runs[r].component, runs[r + 1].component});
      for (int axis = 1; axis < 3; ++axis) {
        const std::int64_t jj = axis == 1 ? j + 1 : j, kk = axis == 2 ? k + 1 : k;
        if (jj >= ny || kk >= nz) continue;
        const auto [other, other_end] = row_runs(jj, kk);
        for (std::size_t r = begin, o = other; r < end && o < other_end;) {
          if (value(j, k, r) != value(jj, kk, o))
            edges.push_back({std::max(runs[r].x0, runs[o].x0), axis, runs[r].component, runs[o].component});
          if (runs[r].x1 < runs[o].x1) {
            ++r;
          } else if (runs[o].x1 < runs[r].x1) {
            ++o;
          } else {
            ++r;
            ++o;
          }
        }
      }
      std::sort(edges.begin(), edges.end(), [](const Edge& e, const Edge& f) { return std::tie(e.i, e.axis) < std::tie(f.i, f.axis); });
      for (const Edge& e : edges) {
        if (!seen.insert({std::min(e.a, e.b), std::max(e.a, e.b)}).second) continue;
        const Vec3 p = node_point(origin, spacing, e.i, j, k);
        Vec3 q = p;
        q[e.axis] += spacing[e.axis];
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
  const ComponentRuns components = component_runs(node_labels);
  const auto& size = node_labels.geometry().size;
  const auto node = [&](std::int64_t i, std::int64_t j, std::int64_t k) { return node_point(origin, spacing, i, j, k); };
  const auto row_of = [&](std::size_t row) { return std::make_pair(static_cast<std::int64_t>(row) % size[1], static_cast<std::int64_t>(row) / size[1]); };
  // Nodes and first node (its run's row and x) per component of a non-zero class; numbered in scan order
  // of their first node, so the first run met of each is its first node's.
  std::vector<std::size_t> count(components.count + 1, 0);
  std::vector<std::array<std::int64_t, 3>> first(components.count + 1);
  for (std::size_t row = 0; row + 1 < components.row_begin.size(); ++row)
    for (std::size_t r = components.row_begin[row]; r < components.row_begin[row + 1]; ++r) {
      const auto& run = components.runs[r];
      const auto [j, k] = row_of(row);
      if (node_labels.value(node_labels.linear_index(run.x0, j, k)) == 0) continue;
      if (count[run.component] == 0) first[run.component] = {run.x0, j, k};
      count[run.component] += static_cast<std::size_t>(run.x1 - run.x0);
    }
  ComponentCensus census;
  census.step_mm = spacing;
  if (volume_samples > 0) census.volume_mm3 = grid_volumes(oracle, node_labels, origin, spacing, volume_samples);
  std::vector<std::size_t> slot(count.size(), 0);  // 0: not kept; else index + 1 in census.kept
  const double largest = std::max({spacing.x, spacing.y, spacing.z});
  for (std::size_t id = 1; id < count.size(); ++id) {
    if (count[id] == 0) continue;
    const Label label = oracle.subdomain_at(node(first[id][0], first[id][1], first[id][2]));
    ++census.count[label];
    census.points[label] += static_cast<std::int64_t>(count[id]);
    if (!keep(label, count[id])) continue;
    census.kept.push_back({label, {}, largest, spacing});
    census.kept.back().points.reserve(count[id]);
    slot[id] = census.kept.size();
  }
  if (census.kept.empty()) return census;
  for (std::size_t row = 0; row + 1 < components.row_begin.size(); ++row)
    for (std::size_t r = components.row_begin[row]; r < components.row_begin[row + 1]; ++r) {
      const auto& run = components.runs[r];
      const std::size_t s = slot[run.component];
      if (s == 0) continue;
      const auto [j, k] = row_of(row);
      for (std::int64_t i = run.x0; i < run.x1; ++i) census.kept[s - 1].points.push_back(node(i, j, k));
    }
  return census;
}

}  // namespace volmesh::detail
