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

std::size_t FacetLevel::take(std::size_t n, std::vector<Candidate>& batch) {
  return queue_.take(n, batch, [&](const QueueEntry& e, Candidate& c) {
    const FacetVerdict verdict = judge(e.cell, e.facet, MinSize::Respect);
    c.insertion = verdict.rule == FacetRule::R1 ? Insertion::R1 : Insertion::R2;
    return verdict.rule != FacetRule::None;
  });
}

void FacetLevel::plan(Candidate& c) const {
  // Rules R1 and R2 both insert the centre of the facet's surface Delaunay ball, a surface point. It lies
  // on the facet's dual edge, so it is in conflict with one of the facet's two cells.
  const FacetBall& ball = *c.entry.cell->info().facets.get(c.entry.facet);
  c.on_surface = true;
  if (!complex_.find_zone(ball.center, c.entry.cell, c.entry.facet, c.zone) || c.zone.coincident) c.insertion = Insertion::None;
}

void FacetLevel::compute(Cell c, std::uint64_t first_new_id, const CellTable& shared, std::vector<Crossing>& crossings, NewCellWork& work) const {
  work.computed = work.restricted = work.outside = 0;
  if (complex_.is_infinite(c)) return;
  for (int i = 0; i < 4; ++i) {
    const Cell n = c->neighbor(i);
    const bool fresh = !complex_.is_infinite(n) && n->info().id >= first_new_id;
    if (fresh && n->info().id < c->info().id) continue;
    work.computed |= 1 << i;
    const bool restricted = complex_.facet_ball(c, i, crossings, work.ball[i]);
    // This cell's side, and a new neighbour's (the same insertion's: no other is next to it), now; an
    // older neighbour's too, unless another insertion's cells are next to it as well: then in apply(), in
    // order.
    c->info().facets.set(i, restricted ? &work.ball[i] : nullptr);
    if (fresh || (!complex_.is_infinite(n) && !shared.contains(n))) n->info().facets.set(n->index(c), restricted ? &work.ball[i] : nullptr);
    else if (!complex_.is_infinite(n)) work.outside |= 1 << i;
    if (!restricted) continue;
    work.restricted |= 1 << i;
    work.verdict[i] = judge_facet(criteria_, work.ball[i], facet_corners(c, i), Complex::all_on_surface(c, i), MinSize::Respect);
  }
}

void FacetLevel::apply(Cell c, const NewCellWork& work) {
  for (int i = 0; i < 4; ++i) {
    if (!(work.computed >> i & 1)) continue;
    const bool restricted = work.restricted >> i & 1;
    if (work.outside >> i & 1) {
      const Cell n = c->neighbor(i);
      n->info().facets.set(n->index(c), restricted ? &work.ball[i] : nullptr);
    }
    if (restricted && work.verdict[i].rule != FacetRule::None) push(c, i, work.verdict[i]);
  }
}

}  // namespace volmesh::mesher
