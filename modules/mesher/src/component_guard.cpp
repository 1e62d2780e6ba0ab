// Every component survives (Lemma 3 of the paper wants a vertex of the restricted surface on every
// component of the boundary): the oracle's seeds put a sample point on each, but a component much smaller
// than the sampling around it can end with no restricted facet and no cell of its label at all (on the
// brodmann atlas at the defaults, 84 of its 197 components, 1 to 7 voxels each). Those are found after
// refinement and given surface points of their own.
//
// The other way to lose a component's topology is to split it: where a neck is thinner than the sampling
// around it, the Delaunay cells across the neck can all have their circumcentres outside it, and the mesh
// has two pieces where the image has one (brodmann at --preset coarse: label 27 in 10 pieces, 9 in the
// image; JHU label 37 in 2, 1 in the image). The neck's grid points are then in cells of other labels;
// their surface points are inserted like a missing component's. A neck thinner than the minimum size
// cannot be meshed at that size (in a grey image at an isovalue, voxels a hair above it make films 0.01 mm
// thin: inia19 at 80); it is left, and counted.
#include <algorithm>
#include <array>
#include <cmath>
#include <set>

#include "levels.hpp"

namespace volmesh::mesher {

bool component_present(const Complex& complex, const LabelComponent& component, Cell& hint) {
  for (const Vec3& p : component.points) {
    hint = complex.locate(p, hint);
    if (complex.label_of(hint) == component.label) return true;
  }
  return false;
}

ComponentSurface component_surface(const Oracle& oracle, const LabelComponent& component, Rays rays) {
  std::vector<Vec3> directions;
  for (int z = -1; z <= 1; ++z)
    for (int y = -1; y <= 1; ++y)
      for (int x = -1; x <= 1; ++x)
        if ((rays == Rays::All || (x != 0) + (y != 0) + (z != 0) != 2) && (x || y || z)) {
          const Vec3 d{double(x), double(y), double(z)};
          directions.push_back((1 / norm(d)) * d);
        }
  const double reach = 1.5 * component.spacing_mm;
  const std::size_t n = component.points.size(), from = std::min<std::size_t>(n, 8);
  ComponentSurface surface;
  std::vector<Crossing> cut;
  for (std::size_t k = 0; k < from; ++k) {
    const Vec3 start = component.points[k * n / from];
    for (const Vec3& d : directions) {
      cut.clear();
      oracle.crossings(start, start + reach * d, cut);
      if (cut.empty()) continue;
      surface.points.push_back(cut.front().point);
      surface.extent_mm = std::max(surface.extent_mm, norm(cut.front().point - start));
      surface.nearest_mm = std::min(surface.nearest_mm, norm(cut.front().point - start));
    }
  }
  return surface;
}

MeshComponents mesh_components(Complex& complex, const std::set<Label>& numbered) {
  MeshComponents mesh;
  const Rt& rt = complex.triangulation();
  const std::uint32_t seen = complex.next_epoch();
  std::vector<Cell> stack;
  std::uint32_t next = 0;
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c) {
    const Label label = c->info().label;
    if (label == 0 || c->info().mark == seen) continue;
    ++mesh.count[label];
    const bool number = numbered.count(label) > 0;
    c->info().mark = seen;
    stack.assign(1, c);
    while (!stack.empty()) {
      const Cell d = stack.back();
      stack.pop_back();
      if (number) mesh.of_cell.emplace(&*d, next);
      for (int i = 0; i < 4; ++i) {
        const Cell n = d->neighbor(i);
        if (n->info().mark != seen && complex.label_of(n) == label) {
          n->info().mark = seen;
          stack.push_back(n);
        }
      }
    }
    ++next;
  }
  return mesh;
}

std::vector<LabelComponent> split_necks(const Complex& complex, const MeshComponents& mesh, const LabelComponent& component, Cell& hint) {
  constexpr std::int64_t kMissed = -1;
  const std::size_t n = component.points.size();
  std::vector<std::int64_t> piece(n);  // the mesh component each point lies in, or kMissed
  std::set<std::int64_t> pieces;
  for (std::size_t k = 0; k < n; ++k) {
    hint = complex.locate(component.points[k], hint);
    piece[k] = complex.label_of(hint) == component.label ? static_cast<std::int64_t>(mesh.of_cell.at(&*hint)) : kMissed;
    if (piece[k] != kMissed) pieces.insert(piece[k]);
  }
  if (pieces.size() < 2) return {};

  // The points by grid index (relative to the first), to find face neighbours.
  const Vec3 origin = component.points.front(), step = component.step_mm;
  const auto index = [&](Vec3 p) {
    return std::array<std::int64_t, 3>{std::llround((p.x - origin.x) / step.x), std::llround((p.y - origin.y) / step.y), std::llround((p.z - origin.z) / step.z)};
  };
  std::map<std::array<std::int64_t, 3>, std::size_t> at;
  for (std::size_t k = 0; k < n; ++k) at.emplace(index(component.points[k]), k);
  const auto neighbours = [&](std::size_t k, std::vector<std::size_t>& out) {
    out.clear();
    const std::array<std::int64_t, 3> g = index(component.points[k]);
    for (int axis = 0; axis < 3; ++axis)
      for (const std::int64_t d : {-1, 1}) {
        std::array<std::int64_t, 3> h = g;
        h[axis] += d;
        const auto it = at.find(h);
        if (it != at.end()) out.push_back(it->second);
      }
  };

  std::vector<LabelComponent> necks;
  const auto neck = [&](std::vector<Vec3> points) { necks.push_back({component.label, std::move(points), component.spacing_mm, component.step_mm}); };
  std::vector<bool> grouped(n, false);
  std::vector<std::size_t> next, group, stack;  // (group: the missed points found from k)
  for (std::size_t k = 0; k < n; ++k) {
    if (piece[k] != kMissed) {
      // Two neighbours in different pieces: the mesh joins them at most through an edge or a vertex.
      neighbours(k, next);
      for (const std::size_t m : next)
        if (m > k && piece[m] != kMissed && piece[m] != piece[k]) neck({0.5 * (component.points[k] + component.points[m])});
      continue;
    }
    if (grouped[k]) continue;
    // A group of missed points, and the pieces it touches.
    group.clear();
    std::set<std::int64_t> touched;
    grouped[k] = true;
    stack.assign(1, k);
    while (!stack.empty()) {
      const std::size_t m = stack.back();
      stack.pop_back();
      group.push_back(m);
      neighbours(m, next);
      for (const std::size_t q : next) {
        if (piece[q] != kMissed) touched.insert(piece[q]);
        else if (!grouped[q]) {
          grouped[q] = true;
          stack.push_back(q);
        }
      }
    }
    if (touched.size() < 2) continue;
    // The group can be the whole layer the mesh misses along the component's surface; its neck is where
    // the pieces come closest through it: from the points next to each piece, a breadth-first search in the
    // group gives every point its nearest piece, and the neck is where two of those regions meet.
    std::sort(group.begin(), group.end());
    std::map<std::size_t, std::int64_t> owner;
    std::vector<std::size_t> front;
    std::set<std::size_t> meeting;
    for (const std::size_t m : group) {
      neighbours(m, next);
      std::set<std::int64_t> near;
      for (const std::size_t q : next)
        if (piece[q] != kMissed) near.insert(piece[q]);
      if (near.empty()) continue;
      owner[m] = *near.begin();
      front.push_back(m);
      if (near.size() > 1) meeting.insert(m);
    }
    for (std::size_t f = 0; f < front.size(); ++f) {
      neighbours(front[f], next);
      for (const std::size_t q : next) {
        if (piece[q] != kMissed) continue;
        const auto it = owner.find(q);
        if (it == owner.end()) {
          owner[q] = owner[front[f]];
          front.push_back(q);
        } else if (it->second != owner[front[f]]) {
          meeting.insert(q);
          meeting.insert(front[f]);
        }
      }
    }
    std::vector<Vec3> points;
    for (const std::size_t m : meeting) points.push_back(component.points[m]);
    neck(std::move(points));
  }
  return necks;
}

std::map<Label, double> label_volumes(const Complex& complex) {
  std::map<Label, double> volume;
  const Rt& rt = complex.triangulation();
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c) {
    if (c->info().label != 0) volume[c->info().label] += tet_volume(c);
  }
  return volume;
}

}  // namespace volmesh::mesher
