#include "levels.hpp"

namespace volmesh::mesher {

CellVerdict CellLevel::judge(Cell c, MinSize min_size) const {
  const CellInfo& info = c->info();
  if (info.label == 0) return {};  // not in D|O(P)
  return judge_cell(criteria_, info.label, info.circumcenter, corners(c), Complex::all_on_surface(c), min_size);
}

void CellLevel::enqueue(Cell c) {
  if (complex_.is_infinite(c)) return;
  const CellVerdict verdict = judge(c, MinSize::Respect);
  push(c, verdict);
}

std::size_t CellLevel::take(std::size_t n, std::vector<Candidate>& batch) {
  return queue_.take(n, batch, [&](const QueueEntry& e, Candidate& c) {
    const CellVerdict verdict = judge(e.cell, MinSize::Respect);
    c.sliver = verdict.rule == CellRule::BoundarySliver;
    return verdict.rule != CellRule::None;
  });
}

void CellLevel::plan(Candidate& c) const {
  const Cell cell = c.entry.cell;
  const Vec3 center = cell->info().circumcenter;
  c.insertion = Insertion::None;
  // The circumcentre's zone (the cell is in it: its power sphere holds its centre).
  if (!complex_.find_zone(center, cell, -1, c.spare)) return;
  // Rule R3.2: if the circumcentre lies in a surface Delaunay ball, refine that facet instead: the largest
  // such ball among the zone's facets (a ball holding the point lies in its facet's Delaunay balls, so its
  // facet is one of the zone's). Its centre is on the facet's dual edge: in conflict with one of its cells.
  const FacetBall* encroached = nullptr;
  Cell owner;
  int facet = -1;
  for (const Cell& k : c.spare.cells)
    for (int i = 0; i < 4; ++i) {
      const FacetBall* ball = k->info().facets.get(i);
      if (ball && norm(center - ball->center) < ball->radius && (!encroached || ball->radius > encroached->radius)) {
        encroached = ball;
        owner = k;
        facet = i;
      }
    }
  if (encroached && complex_.find_zone(encroached->center, owner, facet, c.zone) && !c.zone.coincident) {
    c.insertion = c.sliver ? Insertion::BoundarySliver32 : Insertion::R32;
    c.on_surface = true;
    // The ball's centre need not conflict with this cell; if the cell survives, it is still to refine.
    c.requeue = true;
    return;
  }
  // Rule R3.1: the circumcentre, a point inside the domain.
  if (c.spare.coincident) return;
  std::swap(c.zone, c.spare);
  c.insertion = c.sliver ? Insertion::BoundarySliver31 : Insertion::R31;
  c.on_surface = false;
}

}  // namespace volmesh::mesher
