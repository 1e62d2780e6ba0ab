// What a pumping move does to the boundary: replacing a region of cells by the star of a vertex v removes
// the region's inner facets and creates the facets (v, a, b) over the edges of its boundary. Pumping keeps
// the boundary and interface triangles exactly, with their label pairs, so a move is allowed only if the
// labelled facets it creates are those it removes.
#pragma once

#include <algorithm>
#include <cstdint>
#include <tuple>
#include <vector>

#include "volmesh/oracle/oracle.hpp"

namespace volmesh::mesher {

class BoundaryGuard {
 public:
  void clear() {
    removed_.clear();
    created_.clear();
    edges_.clear();
  }

  // An inner facet of the region (vertex keys a, b, c) between cells labelled x and y: it disappears.
  void inner_facet(std::uint64_t a, std::uint64_t b, std::uint64_t c, Label x, Label y) {
    if (x != y) removed_.push_back(key(a, b, c, x, y));
  }

  // An edge (a, b) of a boundary facet of the region, on the side of a region cell labelled `label`: the
  // new cell on that facet will carry the label.
  void boundary_edge(std::uint64_t a, std::uint64_t b, Label label) { edges_.push_back({std::min(a, b), std::max(a, b), label}); }

  // True if the region's boundary is closed (each edge shared by two of its facets: two new cells meet
  // across the new facet (v, a, b)) and the labelled facets created are exactly those removed.
  bool unchanged(std::uint64_t v) {
    std::sort(edges_.begin(), edges_.end(), [](const Edge& x, const Edge& y) { return std::tie(x.a, x.b, x.label) < std::tie(y.a, y.b, y.label); });
    for (std::size_t k = 0; k + 1 < edges_.size(); k += 2) {
      if (edges_[k].a != edges_[k + 1].a || edges_[k].b != edges_[k + 1].b) return false;
      if (edges_[k].label != edges_[k + 1].label) created_.push_back(key(v, edges_[k].a, edges_[k].b, edges_[k].label, edges_[k + 1].label));
    }
    std::sort(removed_.begin(), removed_.end());
    std::sort(created_.begin(), created_.end());
    return removed_ == created_;
  }

 private:
  // A labelled facet: its sorted vertex keys and its sorted label pair.
  using Key = std::tuple<std::uint64_t, std::uint64_t, std::uint64_t, Label, Label>;
  static Key key(std::uint64_t a, std::uint64_t b, std::uint64_t c, Label x, Label y) {
    std::uint64_t k[3] = {a, b, c};
    std::sort(k, k + 3);
    return Key{k[0], k[1], k[2], std::min(x, y), std::max(x, y)};
  }
  struct Edge {
    std::uint64_t a, b;
    Label label;
  };
  std::vector<Key> removed_, created_;
  std::vector<Edge> edges_;
};

}  // namespace volmesh::mesher
