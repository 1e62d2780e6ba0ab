// The manifold fix (manifold.hpp): relabel the tets around each non-manifold edge and pinched vertex.
#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numeric>
#include <set>
#include <tuple>
#include <vector>

#include "label_surfaces.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/mesher/manifold.hpp"

namespace volmesh {

namespace {

using mesher::Cell;
using mesher::Complex;
using mesher::Rt;
using mesher::Vertex;

constexpr double kNever = std::numeric_limits<double>::infinity();

double volume(Cell c) {
  const std::array<Vec3, 4> p = mesher::corners(c);
  return std::abs(dot(p[1] - p[0], cross(p[2] - p[0], p[3] - p[0]))) / 6;
}

// A label's non-manifold edge (a, b), or its pinched vertex a (b = 0: vertex indices start at 1).
struct Defect {
  Label label;
  std::uint64_t a, b;
};

std::vector<Defect> find_defects(const Complex& complex, ManifoldFixResult* count = nullptr) {
  std::vector<Defect> defects;
  for (const auto& [label, surface] : mesher::label_surfaces(complex)) {
    const auto edges = nonmanifold_edges(surface.triangles);
    const auto vertices = pinched_vertices(surface.triangles);
    for (const auto& e : edges) defects.push_back({label, e[0], e[1]});
    for (const std::uint64_t v : vertices) defects.push_back({label, v, 0});
    if (count) {
      count->nonmanifold_edges_left += static_cast<std::int64_t>(edges.size());
      count->pinched_vertices_left += static_cast<std::int64_t>(vertices.size());
    }
  }
  return defects;
}

// A set of cells that would all take one new label, and what that costs.
struct Move {
  std::vector<Cell> cells;
  Label to = 0;
};

class Relabeller {
 public:
  Relabeller(Complex& complex, ManifoldFixResult& result) : complex_(complex), result_(result) {}

  // What the moves cost: the volume of the relabelled cells whose centroid the oracle puts in another label
  // than the new one, then (a thousandth as much) the volume relabelled; kNever if one of them would remove
  // a connected component of a label from the mesh (every cell of it relabelled): joining or separating must
  // not lose a tissue. A cell's label is the oracle's at its circumcentre, which can lie far outside a flat
  // cell; its centroid says better which side the cell is on, so where two sheets were sampled too coarsely
  // to be told apart, the cells spanning the gap go to the gap and the sheets stay apart.
  double cost(const std::vector<Move>& moves) const {
    std::vector<Cell> all;
    double total = 0, disagreeing = 0;
    for (const Move& m : moves)
      for (const Cell& c : m.cells) {
        all.push_back(c);
        const double v = volume(c);
        total += v;
        const std::array<Vec3, 4> p = mesher::corners(c);
        if (complex_.oracle().subdomain_at(0.25 * (p[0] + p[1] + p[2] + p[3])) != m.to) disagreeing += v;
      }
    return removes_a_component(all) ? kNever : disagreeing + 1e-3 * total;
  }

  void apply(const std::vector<Move>& moves) {
    for (const Move& m : moves)
      for (const Cell& c : m.cells) {
        const Label from = c->info().label;
        if (from == m.to) continue;
        const double v = volume(c);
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

 private:
  // True if some labelled cell of `cells` is face-connected, through cells of its label, only to cells of
  // `cells`: its component would be gone. The search stays within `cells` and their neighbours.
  bool removes_a_component(const std::vector<Cell>& cells) const {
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

  Complex& complex_;
  ManifoldFixResult& result_;
};

// A run of consecutive cells (around an edge) or a face-connected group (around a vertex), all of the
// defect's label or all not.
struct Piece {
  std::vector<Cell> cells;
  bool in_label = false, has_infinite = false;
  double volume = 0;
  Label neighbour = 0;  // pieces of the label: the label they take when separated
};

// Separating keeps the largest piece of the label and gives the others their neighbour's label; joining
// keeps the largest other piece (or the one with the infinite cells, which cannot be relabelled) and gives
// the others the label. The cheaper of the two is applied; false if neither is possible.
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

// The escalation for a defect that a fix made come back (two fixes undoing each other): every finite cell
// around it takes the label that fills most of their volume, which leaves no surface through the edge or
// the vertex at all. Its own rim may be pinched in turn, and escalates in turn: the uniform region grows
// until the surface closes around it.
bool make_uniform(const Complex& complex, const std::vector<Cell>& cells, Relabeller& relabeller) {
  std::vector<std::pair<Label, double>> volumes;
  for (const Cell& c : cells) {
    if (complex.is_infinite(c)) continue;
    const auto it = std::find_if(volumes.begin(), volumes.end(), [&](const auto& lv) { return lv.first == c->info().label; });
    if (it == volumes.end()) volumes.push_back({c->info().label, volume(c)});
    else it->second += volume(c);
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

// The cells around edge (a, b), in circulation order.
std::vector<Cell> ring_of(const Complex& complex, Vertex a, Vertex b) {
  const Rt& rt = complex.triangulation();
  Cell c;
  int i, j;
  std::vector<Cell> ring;
  if (!rt.is_edge(a, b, c, i, j)) return ring;
  Rt::Cell_circulator around = rt.incident_cells(c, i, j), start = around;
  do ring.push_back(around);
  while (++around != start);
  return ring;
}

// Around a non-manifold edge the cells form a ring in which the label has two runs or more.
bool fix_edge(const Complex& complex, Vertex a, Vertex b, Label label, Relabeller& relabeller) {
  std::vector<Cell> ring = ring_of(complex, a, b);
  // Start at a cell of another label, so that no run wraps around the end.
  const auto first = std::find_if(ring.begin(), ring.end(), [&](Cell k) { return complex.label_of(k) != label; });
  if (first == ring.end()) return false;
  std::rotate(ring.begin(), first, ring.end());
  std::vector<Piece> runs;
  for (std::size_t k = 0; k < ring.size(); ++k) {
    const bool in_label = complex.label_of(ring[k]) == label;
    if (runs.empty() || runs.back().in_label != in_label) {
      runs.push_back({});
      runs.back().in_label = in_label;
      if (in_label) runs.back().neighbour = complex.label_of(ring[k - 1]);  // k >= 1: ring[0] is not of the label
    }
    runs.back().cells.push_back(ring[k]);
    if (complex.is_infinite(ring[k])) runs.back().has_infinite = true;
    else runs.back().volume += volume(ring[k]);
  }
  const auto mine = std::count_if(runs.begin(), runs.end(), [](const Piece& p) { return p.in_label; });
  return mine >= 2 && join_or_separate(runs, label, relabeller);
}

// Around a pinched vertex the cells of the label, or the others, fall into two face-connected groups or more
// (connected through facets that contain the vertex).
bool fix_vertex(const Complex& complex, Vertex v, Label label, Relabeller& relabeller) {
  std::vector<Cell> star;
  complex.triangulation().incident_cells(v, std::back_inserter(star));
  const std::size_t n = star.size();
  const auto position = [&](Cell c) { return static_cast<std::size_t>(std::find(star.begin(), star.end(), c) - star.begin()); };
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  const auto root = [&](std::size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  const auto in_label = [&](Cell c) { return complex.label_of(c) == label; };
  for (std::size_t p = 0; p < n; ++p) {
    const int iv = star[p]->index(v);
    for (int k = 0; k < 4; ++k) {
      if (k == iv) continue;
      const std::size_t q = position(star[p]->neighbor(k));
      if (q < n && in_label(star[p]) == in_label(star[q])) parent[root(p)] = root(q);
    }
  }
  std::vector<Piece> groups;
  std::vector<std::size_t> group_of_root(n, n);
  for (std::size_t p = 0; p < n; ++p) {
    std::size_t& g = group_of_root[root(p)];
    if (g == n) {
      g = groups.size();
      groups.push_back({});
      groups.back().in_label = in_label(star[p]);
    }
    groups[g].cells.push_back(star[p]);
    if (complex.is_infinite(star[p])) groups[g].has_infinite = true;
    else groups[g].volume += volume(star[p]);
  }
  std::size_t mine = 0;
  for (Piece& g : groups) {
    if (!g.in_label) continue;
    ++mine;
    // The label a separated group takes: the most common one across its facets at v (ties: the smaller).
    std::vector<Label> across;
    for (const Cell& c : g.cells)
      for (int k = 0; k < 4; ++k)
        if (k != c->index(v) && !in_label(c->neighbor(k))) across.push_back(complex.label_of(c->neighbor(k)));
    std::sort(across.begin(), across.end());
    std::size_t best = 0;
    for (std::size_t s = 0; s < across.size();) {
      std::size_t e = s;
      while (e < across.size() && across[e] == across[s]) ++e;
      if (e - s > best) {
        best = e - s;
        g.neighbour = across[s];
      }
      s = e;
    }
  }
  const std::size_t others = groups.size() - mine;
  return (mine >= 2 || others >= 2) && join_or_separate(groups, label, relabeller);
}

}  // namespace

void ManifoldFixCriteria::validate() const {
  if (max_rounds < 0) throw Error(ErrorCode::InvalidArgument, "max_rounds", std::to_string(max_rounds) + " must be >= 0");
}

ManifoldFixResult fix_manifold(MeshComplex& handle, const ManifoldFixCriteria& criteria, Reporter& reporter) {
  criteria.validate();
  Complex& complex = handle.impl();
  ManifoldFixResult result;
  Relabeller relabeller(complex, result);
  std::set<std::tuple<Label, std::uint64_t, std::uint64_t>> fixed_before;
  while (true) {
    reporter.throw_if_cancelled("manifold");
    const std::vector<Defect> defects = find_defects(complex);
    if (defects.empty()) break;
    if (result.rounds == criteria.max_rounds) {
      result.hit_round_limit = true;
      break;
    }
    std::vector<Vertex> by_index;
    const Rt& rt = complex.triangulation();
    for (auto v = rt.finite_vertices_begin(); v != rt.finite_vertices_end(); ++v) {
      if (v->info().index >= by_index.size()) by_index.resize(v->info().index + 1);
      by_index[v->info().index] = v;
    }
    bool changed = false;
    for (const Defect& d : defects) {
      const Vertex a = by_index[d.a];
      bool fixed = false;
      if (!fixed_before.insert({d.label, d.a, d.b}).second) {
        std::vector<Cell> around;
        if (d.b != 0) around = ring_of(complex, a, by_index[d.b]);
        else rt.incident_cells(a, std::back_inserter(around));
        fixed = make_uniform(complex, around, relabeller);
        result.escalations += fixed;
      } else {
        fixed = d.b != 0 ? fix_edge(complex, a, by_index[d.b], d.label, relabeller) : fix_vertex(complex, a, d.label, relabeller);
      }
      if (fixed) {
        ++(d.b != 0 ? result.edges_fixed : result.vertices_fixed);
        changed = true;
      }
    }
    if (!changed) break;
    ++result.rounds;
  }
  find_defects(complex, &result);
  return result;
}

}  // namespace volmesh
