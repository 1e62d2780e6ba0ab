#include "relabel.hpp"

#include <algorithm>
#include <cmath>

namespace volmesh::mesher {

double Relabeller::cost(const std::vector<Move>& moves) const {
  std::vector<Cell> all;
  double total = 0, disagreeing = 0;
  for (const Move& m : moves)
    for (const Cell& c : m.cells) {
      all.push_back(c);
      const double v = tet_volume(c);
      total += v;
      const std::array<Vec3, 4> p = corners(c);
      if (complex_.oracle().subdomain_at(0.25 * (p[0] + p[1] + p[2] + p[3])) != m.to) disagreeing += v;
    }
  return removes_a_component(all) ? kNever : disagreeing + 1e-3 * total;
}

void Relabeller::apply(const std::vector<Move>& moves) {
  for (const Move& m : moves)
    for (const Cell& c : m.cells) {
      const Label from = c->info().label;
      if (from == m.to) continue;
      const double v = tet_volume(c);
      if (from != 0) {
        ++result_.changes[from].tets_lost;
        result_.changes[from].volume_lost_mm3 += v;
      }
      if (m.to != 0) {
        ++result_.changes[m.to].tets_gained;
        result_.changes[m.to].volume_gained_mm3 += v;
      }
      c->info().label = m.to;
      ++result_.tets_relabelled;
    }
}

bool Relabeller::removes_a_component(const std::vector<Cell>& cells) const {
  const auto in = [&](Cell c) { return std::find(cells.begin(), cells.end(), c) != cells.end(); };
  std::vector<Cell> seen, stack;
  for (const Cell& start : cells) {
    const Label label = start->info().label;
    if (label == 0 || std::find(seen.begin(), seen.end(), start) != seen.end()) continue;
    bool escapes = false;
    stack = {start};
    seen.push_back(start);
    while (!stack.empty() && !escapes) {
      const Cell c = stack.back();
      stack.pop_back();
      for (int i = 0; i < 4 && !escapes; ++i) {
        const Cell n = c->neighbor(i);
        if (complex_.label_of(n) != label) continue;
        if (!in(n)) escapes = true;
        else if (std::find(seen.begin(), seen.end(), n) == seen.end()) {
          seen.push_back(n);
          stack.push_back(n);
        }
      }
    }
    if (!escapes) return true;
  }
  return false;
}

bool join_or_separate(const std::vector<Piece>& pieces, Label label, Relabeller& relabeller) {
  std::vector<const Piece*> mine, others;
  for (const Piece& p : pieces) (p.in_label ? mine : others).push_back(&p);
  const auto largest = [](const std::vector<const Piece*>& ps) {
    return *std::max_element(ps.begin(), ps.end(), [](const Piece* a, const Piece* b) { return a->volume < b->volume; });
  };
  std::vector<Move> separate, join;
  if (mine.size() >= 2) {
    const Piece* keep = largest(mine);
    for (const Piece* p : mine)
      if (p != keep) separate.push_back({p->cells, p->neighbour});
  }
  const auto infinite = std::count_if(others.begin(), others.end(), [](const Piece* p) { return p->has_infinite; });
  if (others.size() >= 2 && infinite <= 1) {
    const Piece* keep = infinite == 1 ? *std::find_if(others.begin(), others.end(), [](const Piece* p) { return p->has_infinite; }) : largest(others);
    for (const Piece* p : others)
      if (p != keep) join.push_back({p->cells, label});
  }
  const double separate_cost = separate.empty() ? kNever : relabeller.cost(separate);
  const double join_cost = join.empty() ? kNever : relabeller.cost(join);
  if (separate.empty() && join.empty()) return false;
  // A move that would lose a component is taken only when the other is impossible too.
  if (join_cost < separate_cost || separate.empty())
    relabeller.apply(join);
  else
    relabeller.apply(separate);
  return true;
}

bool make_uniform(const Complex& complex, const std::vector<Cell>& cells, Relabeller& relabeller) {
  std::vector<std::pair<Label, double>> volumes;
  for (const Cell& c : cells) {
    if (complex.is_infinite(c)) continue;
    const auto it = std::find_if(volumes.begin(), volumes.end(), [&](const auto& lv) { return lv.first == c->info().label; });
    if (it == volumes.end()) volumes.push_back({c->info().label, tet_volume(c)});
    else it->second += tet_volume(c);
  }
  if (volumes.size() < 2) return false;
  // Largest volume first (ties: the smaller label); the first whose move loses no component.
  std::sort(volumes.begin(), volumes.end(), [](const auto& a, const auto& b) { return a.second != b.second ? a.second > b.second : a.first < b.first; });
  std::vector<Move> best;
  for (const auto& [to, v] : volumes) {
    std::vector<Move> moves{{{}, to}};
    for (const Cell& c : cells)
      if (!complex.is_infinite(c) && c->info().label != to) moves[0].cells.push_back(c);
    if (best.empty()) best = moves;
    if (relabeller.cost(moves) < kNever) {
      best = moves;
      break;
    }
  }
  relabeller.apply(best);
  return true;
}

}  // namespace volmesh::mesher
