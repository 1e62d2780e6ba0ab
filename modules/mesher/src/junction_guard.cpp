// The junction curves, where three labels or more meet. The paper's sampling conditions assume a smooth
// boundary; along a curve where three subdomains meet the interfaces are not smooth, and the restricted
// Delaunay surface follows the curve only as well as the sample points near it happen to lie on it: on a
// ball cut into labelled quarters, junction edges ended up to 1.4 facet distances from the curves. Mesh_3
// protects such curves with weighted balls placed on polylines detected beforehand; here the refinement
// itself puts points on the curve, as Rule R1 puts them on the surface: the point of the curve near the
// midpoint or an end of each junction edge that is farther than the junction distance from it
// (RefineCriteria::junction_distance_mm).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>
#include <vector>

#include "levels.hpp"

namespace volmesh::mesher {

namespace {

// A point where three labels meet near m, in the plane through m perpendicular to the unit vector
// `direction`, within the square of half-side `radius_mm` centred on m, to `tolerance_mm`; none if no cell
// of a 5 x 5 lattice on that square has three labels at its corners (or the search loses the curve
// between the samples further down). Only the oracle's labels are asked, so it works for every oracle.
std::optional<Vec3> junction_near(const Oracle& oracle, Vec3 m, Vec3 direction, double radius_mm, double tolerance_mm) {
  Vec3 u, w;
  perpendicular_axes(direction, u, w);
  // A square of the plane, sampled on a kGrid x kGrid lattice; among its cells whose four corners hold
  // three labels or more, the one nearest m is the next square's centre, at half the side: each level
  // halves the uncertainty, and the cells nearest m keep the curve found the one nearest m.
  constexpr int kGrid = 5;
  Vec3 center = m;
  double side = 2 * radius_mm;
  std::array<Label, kGrid * kGrid> label;
  bool found = false;
  while (true) {
    const double step = side / (kGrid - 1);
    const Vec3 corner = center - (0.5 * side) * (u + w);
    const auto at = [&](int i, int j) { return corner + (step * i) * u + (step * j) * w; };
    for (int j = 0; j < kGrid; ++j)
      for (int i = 0; i < kGrid; ++i) label[j * kGrid + i] = oracle.subdomain_at(at(i, j));
    double nearest = std::numeric_limits<double>::infinity();
    Vec3 next;
    for (int j = 0; j + 1 < kGrid; ++j)
      for (int i = 0; i + 1 < kGrid; ++i) {
        std::array<Label, 4> l{label[j * kGrid + i], label[j * kGrid + i + 1], label[(j + 1) * kGrid + i], label[(j + 1) * kGrid + i + 1]};
        std::sort(l.begin(), l.end());
        if (std::unique(l.begin(), l.end()) - l.begin() < 3) continue;
        const Vec3 c = at(i, j) + (0.5 * step) * (u + w);
        if (norm(c - m) < nearest) {
          nearest = norm(c - m);
          next = c;
        }
      }
    // A junction between the samples (a third label that no corner of a cell falls in) is not seen: none
    // found at the first level, or only as far as the last level's cells.
    if (nearest == std::numeric_limits<double>::infinity()) return found && step <= tolerance_mm ? std::optional<Vec3>(center) : std::nullopt;
    found = true;
    center = next;
    if (step <= tolerance_mm) return center;
    side *= 0.5;
  }
}

// The point of a junction curve near x: in the plane perpendicular to the edge, within twice the junction
// distance first (so that the nearest curve is the one found), then four times. A short edge across the
// curve has it in its perpendicular plane's half-space, not in the plane: then the nearest found in the
// planes perpendicular to the axes.
std::optional<Vec3> curve_point_near(const Oracle& oracle, Vec3 x, Vec3 direction, double distance_mm) {
  for (const double radius : {2 * distance_mm, 4 * distance_mm})
    if (const std::optional<Vec3> q = junction_near(oracle, x, direction, radius, 1e-2 * distance_mm)) return q;
  std::optional<Vec3> nearest;
  for (const Vec3 axis : {Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}}) {
    const std::optional<Vec3> q = junction_near(oracle, x, axis, 2 * distance_mm, 1e-2 * distance_mm);
    if (q && (!nearest || norm(*q - x) < norm(*nearest - x))) nearest = q;
  }
  return nearest;
}

}  // namespace

JunctionScan junction_points(const Complex& complex, double distance_mm) {
  JunctionScan scan;
  const Rt& rt = complex.triangulation();
  std::vector<std::pair<Vertex, Vertex>> edges;
  std::vector<std::pair<Label, Label>> pairs;
  for (auto e = rt.finite_edges_begin(); e != rt.finite_edges_end(); ++e) {
    const Vertex a = e->first->vertex(e->second), b = e->first->vertex(e->third);
    // Restricted facets have every vertex on the surface once Rule R1 is met.
    if (!a->info().on_surface || !b->info().on_surface) continue;
    pairs.clear();
    Rt::Cell_circulator c = rt.incident_cells(*e), done = c;
    do {
      Rt::Cell_circulator next = c;
      ++next;
      const Label l = complex.label_of(c), n = complex.label_of(next);
      if (l != n) pairs.emplace_back(std::min(l, n), std::max(l, n));
      c = next;
    } while (c != done);
    std::sort(pairs.begin(), pairs.end());
    if (std::unique(pairs.begin(), pairs.end()) - pairs.begin() >= 3) edges.emplace_back(a, b);
  }
  scan.edges = static_cast<std::int64_t>(edges.size());
  // The curve's tangent at each junction vertex, estimated by its junction edges (oriented alike); each
  // vertex judged once.
  struct JunctionVertex {
    Vec3 tangent{0, 0, 0};
    std::optional<bool> far;
  };
  std::map<std::uint64_t, JunctionVertex> vertices;
  for (const auto& [a, b] : edges) {
    const Vec3 d = position(b) - position(a), unit = (1 / norm(d)) * d;
    for (const Vertex v : {a, b}) {
      JunctionVertex& j = vertices[v->info().index];
      j.tangent = j.tangent + (dot(j.tangent, unit) < 0 ? -1.0 : 1.0) * unit;
    }
  }
  // Whether x is farther than the distance from the curve point found near it (then kept).
  bool unlocated = false;
  const auto far_from_curve = [&](Vec3 x, Vec3 direction) {
    const std::optional<Vec3> q = curve_point_near(complex.oracle(), x, direction, distance_mm);
    if (!q) {
      unlocated = true;
      return false;
    }
    if (norm(*q - x) <= distance_mm) return false;
    scan.points.push_back(*q);
    return true;
  };
  // The midpoint, the analogue of a facet's distance to the surface, and the ends: an edge can cross the
  // curve at a slant, its midpoint near the curve and its ends not (on the quartered ball, the curves
  // were up to 1.1 times the distance from the junction edges when only midpoints were held to it).
  for (const auto& [a, b] : edges) {
    const Vec3 pa = position(a), pb = position(b);
    unlocated = false;
    bool far = far_from_curve(0.5 * (pa + pb), (1 / norm(pb - pa)) * (pb - pa));
    for (const Vertex v : {a, b}) {
      JunctionVertex& j = vertices.at(v->info().index);
      if (!j.far) j.far = norm(j.tangent) > 0 && far_from_curve(position(v), (1 / norm(j.tangent)) * j.tangent);
      far |= *j.far;
    }
    scan.far += far;
    scan.unlocated += unlocated;
  }
  std::sort(scan.points.begin(), scan.points.end(), [](Vec3 p, Vec3 q) { return std::make_tuple(p.x, p.y, p.z) < std::make_tuple(q.x, q.y, q.z); });
  scan.points.erase(std::unique(scan.points.begin(), scan.points.end()), scan.points.end());
  return scan;
}

}  // namespace volmesh::mesher
