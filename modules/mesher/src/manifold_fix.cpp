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
#include "relabel.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/mesher/manifold.hpp"

namespace volmesh {

namespace {

using mesher::Cell;
using mesher::Complex;
using mesher::Piece;
using mesher::Relabeller;
using mesher::Rt;
using mesher::Vertex;


// A label's non-manifold edge (a, b), or its pinched vertex a (b = 0: vertex indices start at 1).
struct Defect {
  Label label;
  std::uint64_t a, b;
};

std::vector<Defect> find_defects(const Complex& complex, ThreadTeam& team) {
  std::vector<Defect> defects;
  for (const auto& [label, surface] : mesher::label_surfaces(complex, team)) {
    for (const auto& e : nonmanifold_edges(surface.triangles)) defects.push_back({label, e[0], e[1]});
    for (const std::uint64_t v : pinched_vertices(surface.triangles)) defects.push_back({label, v, 0});
  }
  return defects;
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
    else runs.back().volume += tet_volume(ring[k]);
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
    else groups[g].volume += tet_volume(star[p]);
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
  if (threads < 0) throw Error(ErrorCode::InvalidArgument, "threads", std::to_string(threads) + " must be >= 0");
}

ManifoldFixResult fix_manifold(MeshComplex& handle, const ManifoldFixCriteria& criteria, Reporter& reporter) {
  criteria.validate();
  Complex& complex = handle.impl();
  ManifoldFixResult result;
  Relabeller relabeller(complex, result);
  std::set<std::tuple<Label, std::uint64_t, std::uint64_t>> fixed_before;
  // Every exit below leaves `defects` as found on the complex as it is (the loop stops when nothing was
  // relabelled since): what is left needs no scan of its own.
  std::vector<Defect> defects;
  ThreadTeam team(resolve_threads(criteria.threads));
  while (true) {
    reporter.throw_if_cancelled("manifold");
    defects = find_defects(complex, team);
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
  for (const Defect& d : defects) ++(d.b != 0 ? result.nonmanifold_edges_left : result.pinched_vertices_left);
  return result;
}

}  // namespace volmesh
