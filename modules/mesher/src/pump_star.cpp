#include "pump_star.hpp"

#include <algorithm>
#include <functional>
#include <iterator>
#include <limits>
#include <queue>
#include <utility>

#include "volmesh/mesh/quality.hpp"

namespace volmesh::mesher {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

double measure(PumpQuality quality, Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
  return quality == PumpQuality::MinDihedral ? min_dihedral_deg(a, b, c, d) : tet_quality(a, b, c, d).radius_ratio;
}

}  // namespace

double StarPumper::quality(Cell c) const {
  const std::array<Vec3, 4> p = corners(c);
  return measure(criteria_.quality, p[0], p[1], p[2], p[3]);
}

double StarPumper::quality(const Point& a, const Point& b, const Point& c, const Point& d) const {
  return measure(criteria_.quality, vec(a), vec(b), vec(c), vec(d));
}

double StarPumper::evaluate_star(Vertex v, PumpScratch& s, double beat) const {
  const Point& p = v->point().point();
  const auto orientation = complex_.triangulation().geom_traits().orientation_3_object();
  double new_min = kInfinity;
  s.guard.clear();
  for (const Cell& c : s.region) {
    for (int i = 0; i < 4; ++i) {
      const Cell n = c->neighbor(i);
      if (complex_.is_infinite(n)) return -1;
      const Vertex f[3] = {c->vertex((i + 1) & 3), c->vertex((i + 2) & 3), c->vertex((i + 3) & 3)};
      if (s.in_region.contains(n)) {
        if (c->info().id < n->info().id) s.guard.inner_facet(f[0]->info().index, f[1]->info().index, f[2]->info().index, c->info().label, n->info().label);
        continue;
      }
      // Boundary facet: the new cell is c with vertex i replaced by v.
      Point q[4];
      for (int k = 0; k < 4; ++k) q[k] = k == i ? p : c->vertex(k)->point().point();
      if (orientation(q[0], q[1], q[2], q[3]) != CGAL::POSITIVE) return -1;
      if (c->info().label != 0) new_min = std::min(new_min, quality(q[0], q[1], q[2], q[3]));
      for (int e = 0; e < 3; ++e) s.guard.boundary_edge(f[e]->info().index, f[(e + 1) % 3]->info().index, c->info().label);
    }
  }
  if (!(new_min > s.region_min + 1e-9 && new_min > beat)) return -1;
  if (!s.guard.unchanged(v->info().index)) return -1;
  return new_min;
}

double StarPumper::critical_weight(const Point& p, Cell c) const {
  const Point z = complex_.orthocenter(c);
  const WeightedPoint& q = c->vertex(0)->point();
  const double r2 = CGAL::squared_distance(z, q.point()) - q.weight();
  return CGAL::squared_distance(p, z) - r2;
}

void StarPumper::best_move_for(Vertex v, PumpMove& best, PumpScratch& s) const {
  const Rt& rt = complex_.triangulation();
  const Point& p = v->point().point();
  incident_cells(v, s.seen, s.star);
  double nearest = kInfinity;
  for (const Cell& c : s.star) {
    if (rt.is_infinite(c)) return;
    for (int k = 0; k < 4; ++k)
      if (c->vertex(k) != v) nearest = std::min(nearest, CGAL::squared_distance(p, c->vertex(k)->point().point()));
  }
  const double bound = criteria_.weight_bound * criteria_.weight_bound * nearest;
  const double current = v->point().weight();
  if (!(bound > current)) return;
  s.in_region.clear();
  s.region.clear();
  s.frontier.clear();
  s.region_min = kInfinity;
  const auto later = std::greater<>();
  const auto add = [&](Cell c) {
    s.in_region.insert(c);
    s.region.push_back(c);
    if (c->info().label != 0) s.region_min = std::min(s.region_min, quality(c));
    for (int i = 0; i < 4; ++i) {
      const Cell n = c->neighbor(i);
      if (!s.in_region.contains(n) && !rt.is_infinite(n)) {
        s.frontier.emplace_back(critical_weight(p, n), n);
        std::push_heap(s.frontier.begin(), s.frontier.end(), later);
      }
    }
  };
  for (const Cell& c : s.star) s.in_region.insert(c);
  for (const Cell& c : s.star) add(c);
  for (int event = 0; event < criteria_.max_events && !s.frontier.empty(); ++event) {
    const double w = std::max(s.frontier.front().first, current);
    if (w >= bound) break;
    while (!s.frontier.empty() && s.frontier.front().first <= w) {
      const Cell c = s.frontier.front().second;
      std::pop_heap(s.frontier.begin(), s.frontier.end(), later);
      s.frontier.pop_back();
      if (!s.in_region.contains(c)) add(c);
    }
    const double next = s.frontier.empty() ? bound : std::min(std::max(s.frontier.front().first, w), bound);
    const double new_min = evaluate_star(v, s, best.new_min);
    if (new_min >= 0) {
      best.v = v;
      best.weight = 0.5 * (w + next);
      best.new_min = new_min;
      best.region = s.region;
    }
  }
}

void apply_move(Complex& complex, const PumpMove& move) {
  struct Outside {
    Cell cell;
    int facet;
    Label label;
  };
  std::vector<Outside> outside;
  const std::uint32_t epoch = complex.next_epoch();
  for (const Cell& c : move.region) c->info().mark = epoch;
  Cell start;
  int start_facet = -1;
  for (const Cell& c : move.region)
    for (int i = 0; i < 4; ++i) {
      const Cell n = c->neighbor(i);
      if (n->info().mark == epoch) continue;
      outside.push_back({n, n->index(c), c->info().label});
      start = c;
      start_facet = i;
    }
  complex.triangulation().tds().insert_in_hole(move.region.begin(), move.region.end(), start, start_facet, move.v);
  move.v->set_point(WeightedPoint(move.v->point().point(), move.weight));
  for (const Outside& o : outside) complex.born(o.cell->neighbor(o.facet), o.label);
}

}  // namespace volmesh::mesher
