#include <iterator>

#include "levels.hpp"

namespace volmesh::mesher {

FacetVerdict FacetLevel::judge(Cell c, int i, MinSize min_size) const {
  const FacetBall* ball = c->info().facets.get(i);
  if (!ball) return {};  // not restricted: its dual edge crosses no boundary
  return judge_facet(criteria_, *ball, facet_corners(c, i), Complex::all_on_surface(c, i), min_size);
}

void FacetLevel::enqueue(Cell c, std::uint64_t first_new_id, Scratch& scratch) {
  if (complex_.is_infinite(c)) return;
  for (int i = 0; i < 4; ++i) {
    const Cell n = c->neighbor(i);
    if (!complex_.is_infinite(n) && n->info().id >= first_new_id && n->info().id < c->info().id) continue;
    complex_.compute_facet_ball(c, i, scratch);
    // A facet is queued from one side only; its verdict is the same from both.
    const FacetVerdict verdict = judge(c, i, MinSize::Respect);
    if (verdict.rule != FacetRule::None) push(c, i, verdict);
  }
}

void FacetLevel::requeue(const std::set<Label>& labels) {
  const Rt& rt = complex_.triangulation();
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c)
    for (int i = 0; i < 4; ++i) {
      if (!complex_.first_side(c, i)) continue;
      const FacetBall* ball = c->info().facets.get(i);
      if (!ball || (!labels.count(ball->a) && !labels.count(ball->b))) continue;
      const FacetVerdict verdict = judge(c, i, MinSize::Respect);
      if (verdict.rule != FacetRule::None) push(c, i, verdict);
    }
}

bool FacetLevel::refine_one(Inserter& inserter, RefineStats& stats) {
  while (!queue_.empty()) {
    const QueueEntry e = queue_.top();
    queue_.pop();
    ++popped_;
    if (!complex_.alive(e.cell, e.id)) continue;
    const FacetVerdict verdict = judge(e.cell, e.facet, MinSize::Respect);
    if (verdict.rule == FacetRule::None) continue;
    // Rules R1 and R2 both insert the centre of the facet's surface Delaunay ball, a surface point.
    const FacetBall ball = *e.cell->info().facets.get(e.facet);
    if (!inserter.insert(ball.center, true, e.cell)) continue;
    ++(verdict.rule == FacetRule::R1 ? stats.insertions_r1 : stats.insertions_r2);
    return true;
  }
  return false;
}

std::optional<FacetBall> FacetLevel::encroached_ball(Vec3 p, Cell start, Scratch& scratch) const {
  scratch.conflicts.clear();
  complex_.triangulation().find_conflicts(WeightedPoint(point(p), 0), start, CGAL::Emptyset_iterator(), std::back_inserter(scratch.conflicts),
                                          CGAL::Emptyset_iterator());
  const FacetBall* encroached = nullptr;
  for (const Cell& k : scratch.conflicts)
    for (int i = 0; i < 4; ++i) {
      const FacetBall* ball = k->info().facets.get(i);
      if (ball && norm(p - ball->center) < ball->radius && (!encroached || ball->radius > encroached->radius)) encroached = ball;
    }
  if (!encroached) return std::nullopt;
  return *encroached;
}

}  // namespace volmesh::mesher
