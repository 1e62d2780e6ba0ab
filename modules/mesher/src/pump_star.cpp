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

double measure(PumpQuality quality, const TetQuality& q) { return quality == PumpQuality::MinDihedral ? q.min_dihedral_deg : q.radius_ratio; }

}  // namespace

double StarPumper::quality(Cell c) const {
  const std::array<Vec3, 4> p = corners(c);
  return measure(criteria_.quality, tet_quality(p[0], p[1], p[2], p[3]));
}

double StarPumper::quality(const Point& a, const Point& b, const Point& c, const Point& d) const {
  return measure(criteria_.quality, tet_quality(vec(a), vec(b), vec(c), vec(d)));
}

double StarPumper::evaluate_star(Vertex v, const std::vector<Cell>& region, double& old_min) {
  const Point& p = v->point().point();
  const std::uint32_t epoch = complex_.epoch();
  const auto orientation = complex_.triangulation().geom_traits().orientation_3_object();
  old_min = kInfinity;
  double new_min = kInfinity;
  guard_.clear();
  for (const Cell& c : region) {
    if (c->info().label != 0) old_min = std::min(old_min, quality(c));
    for (int i = 0; i < 4; ++i) {
      const Cell n = c->neighbor(i);
      if (complex_.is_infinite(n)) return -1;
      const Vertex f[3] = {c->vertex((i + 1) & 3), c->vertex((i + 2) & 3), c->vertex((i + 3) & 3)};
      if (n->info().mark == epoch) {
        if (c->info().id < n->info().id) guard_.inner_facet(f[0]->info().index, f[1]->info().index, f[2]->info().index, c->info().label, n->info().label);
        continue;
      }
      // Boundary facet: the new cell is c with vertex i replaced by v.
      Point q[4];
      for (int k = 0; k < 4; ++k) q[k] = k == i ? p : c->vertex(k)->point().point();
      if (orientation(q[0], q[1], q[2], q[3]) != CGAL::POSITIVE) return -1;
      if (c->info().label != 0) new_min = std::min(new_min, quality(q[0], q[1], q[2], q[3]));
      for (int e = 0; e < 3; ++e) guard_.boundary_edge(f[e]->info().index, f[(e + 1) % 3]->info().index, c->info().label);
    }
  }
  if (!guard_.unchanged(v->info().index)) return -1;
  return new_min;
}

double StarPumper::critical_weight(const Point& p, Cell c) const {
  const Point z = complex_.orthocenter(c);
  const WeightedPoint& q = c->vertex(0)->point();
  const double r2 = CGAL::squared_distance(z, q.point()) - q.weight();
  return CGAL::squared_distance(p, z) - r2;
}

void StarPumper::best_move_for(Vertex v, PumpMove& best) {
  const Rt& rt = complex_.triangulation();
  const Point& p = v->point().point();
  double nearest = kInfinity;
  adjacent_.clear();
  rt.finite_adjacent_vertices(v, std::back_inserter(adjacent_));
  for (const Vertex& u : adjacent_) nearest = std::min(nearest, CGAL::squared_distance(p, u->point().point()));
  const double bound = criteria_.weight_bound * criteria_.weight_bound * nearest;
  const double current = v->point().weight();
  if (!(bound > current)) return;
  const std::uint32_t epoch = complex_.next_epoch();
  region_.clear();
  rt.incident_cells(v, std::back_inserter(region_));
  using Candidate = std::pair<double, Cell>;
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<>> frontier;
  const auto add = [&](Cell c) {
    c->info().mark = epoch;
    region_.push_back(c);
    for (int i = 0; i < 4; ++i) {
      const Cell n = c->neighbor(i);
      if (n->info().mark != epoch && !rt.is_infinite(n)) frontier.push({critical_weight(p, n), n});
    }
  };
  const std::vector<Cell> star = region_;
  region_.clear();
  for (const Cell& c : star) {
    if (rt.is_infinite(c)) return;
    c->info().mark = epoch;
  }
  for (const Cell& c : star) add(c);
  for (int event = 0; event < criteria_.max_events && !frontier.empty(); ++event) {
    const double w = std::max(frontier.top().first, current);
    if (w >= bound) break;
    while (!frontier.empty() && frontier.top().first <= w) {
      const Cell c = frontier.top().second;
      frontier.pop();
      if (c->info().mark != epoch) add(c);
    }
    const double next = frontier.empty() ? bound : std::min(std::max(frontier.top().first, w), bound);
    double old_min = 0;
    const double new_min = evaluate_star(v, region_, old_min);
    if (new_min > old_min + 1e-9 && new_min > best.new_min) {
      best.v = v;
      best.weight = 0.5 * (w + next);
      best.new_min = new_min;
      best.region = region_;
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
