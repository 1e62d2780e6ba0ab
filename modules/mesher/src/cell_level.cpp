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
  if (verdict.rule != CellRule::None) queue_.push({0, verdict.excess, c->info().id, c, -1});
}

bool CellLevel::refine_one(Inserter& inserter, Scratch& scratch, RefineStats& stats) {
  while (!queue_.empty()) {
    const QueueEntry e = queue_.top();
    queue_.pop();
    ++popped_;
    if (!complex_.alive(e.cell, e.id)) continue;
    const CellVerdict verdict = judge(e.cell, MinSize::Respect);
    if (verdict.rule == CellRule::None) continue;
    const bool sliver = verdict.rule == CellRule::BoundarySliver;
    const Vec3 c = e.cell->info().circumcenter;
    // Rule R3.2: if the circumcentre lies in a surface Delaunay ball, refine that facet instead.
    const std::optional<FacetBall> encroached = facets_.encroached_ball(c, e.cell, scratch);
    if (encroached && inserter.insert(encroached->center, true, e.cell)) {
      ++(sliver ? stats.insertions_boundary_sliver : stats.insertions_r32);
      // The ball's centre need not conflict with this cell; if the cell survived, it is still to refine.
      if (complex_.alive(e.cell, e.id)) queue_.push(e);
      return true;
    }
    // Rule R3.1: the circumcentre, a point inside the domain.
    if (!inserter.insert(c, false, e.cell)) continue;
    ++(sliver ? stats.insertions_boundary_sliver : stats.insertions_r31);
    return true;
  }
  return false;
}

}  // namespace volmesh::mesher
