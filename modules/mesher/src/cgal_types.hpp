// Every CGAL type the mesher uses, in one private header: the regular triangulation with the refiner's
// per-vertex and per-cell data. CGAL's cells and vertices are handles here; no CGAL type leaves src/.
#pragma once

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Regular_triangulation_vertex_base_3.h>
#include <CGAL/Triangulation_cell_base_3.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <CGAL/tags.h>

#include <array>
#include <cstddef>
#include <cmath>
#include <cstdint>
#include <memory>

#include "criteria_eval.hpp"
#include "volmesh/core/geometry.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh::mesher {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using WeightedPoint = K::Weighted_point_3;

struct VertexInfo {
  bool on_surface = false;  // inserted on the boundary (seed or surface Delaunay ball centre)
  bool far = false;         // one of the 8 far box corners
  std::uint64_t index = 0;  // insertion order: a deterministic key for edges and output numbering
};

// The balls of a cell's restricted facets. Most cells have none (only those along the boundary do), so
// the four balls live in one heap block that exists only while at least one facet is restricted: this
// keeps a cell at 112 bytes instead of 300, which on skull-S is most of the refiner's memory.
class FacetBalls {
 public:
  FacetBalls() = default;
  FacetBalls(const FacetBalls& o) : mask_(o.mask_), balls_(o.balls_ ? std::make_unique<std::array<FacetBall, 4>>(*o.balls_) : nullptr) {}
  FacetBalls& operator=(const FacetBalls& o) {
    if (this != &o) *this = FacetBalls(o);
    return *this;
  }
  FacetBalls(FacetBalls&&) = default;
  FacetBalls& operator=(FacetBalls&&) = default;

  // nullptr when facet i is not restricted.
  const FacetBall* get(int i) const { return mask_ >> i & 1 ? &(*balls_)[i] : nullptr; }
  void set(int i, const FacetBall* ball) {
    if (ball) {
      if (!balls_) balls_ = std::make_unique<std::array<FacetBall, 4>>();
      (*balls_)[i] = *ball;
      mask_ |= 1 << i;
    } else {
      mask_ &= ~(1 << i);
      if (mask_ == 0) balls_.reset();
    }
  }

 private:
  std::uint8_t mask_ = 0;
  std::unique_ptr<std::array<FacetBall, 4>> balls_;
};

struct CellInfo {
  std::uint64_t id = 0;    // never reused: a queue entry with a stale id is a dead cell's
  Vec3 circumcenter;       // weighted (orthocentre) once pumping has given weights
  Label label = 0;         // subdomain of the circumcentre: the cell is in D|O(P) when non-zero
  std::uint32_t mark = 0;  // pumping: in the star being evaluated when equal to the complex's epoch
  FacetBalls facets;
};

// CGAL's regular cell base keeps a list of hidden points in every cell (24 bytes each). The refiner inserts
// with zero weights and sliver pumping keeps weights below a quarter of the squared nearest-neighbour
// distance, so no point is ever hidden: like Mesh_3's compact cell, this base stores none.
template <typename GT, typename Cb = CGAL::Triangulation_cell_base_3<GT>>
class NoHiddenPointsCellBase : public Cb {
 public:
  using Point = typename GT::Weighted_point_3;
  using Point_iterator = const Point*;
  template <typename Tds2>
  struct Rebind_TDS {
    using Other = NoHiddenPointsCellBase<GT, typename Cb::template Rebind_TDS<Tds2>::Other>;
  };
  using Cb::Cb;
  Point_iterator hidden_points_begin() const { return nullptr; }
  Point_iterator hidden_points_end() const { return nullptr; }
  void hide_point(const Point&) const {}
};

// CGAL orders and hashes handles by address unless an element carries a time stamp (its creation number in
// its container). Its vertex removal (pumping changes a weight by removing and reinserting) keeps maps keyed
// by handles, so without stamps the mesh follows where malloc put CGAL's blocks: the same input gave another
// vertex numbering under another allocator setting. Mesh_3's bases carry stamps for the same reason.
template <typename Base>
class TimeStamped : public Base {
 public:
  template <typename Tds2>
  struct Rebind_TDS {
    using Other = TimeStamped<typename Base::template Rebind_TDS<Tds2>::Other>;
  };
  using Base::Base;
  using Has_timestamp = CGAL::Tag_true;
  std::size_t time_stamp() const { return time_stamp_; }
  void set_time_stamp(const std::size_t& stamp) { time_stamp_ = stamp; }

 private:
  std::size_t time_stamp_ = static_cast<std::size_t>(-1);
};

using Vb = CGAL::Triangulation_vertex_base_with_info_3<VertexInfo, K, TimeStamped<CGAL::Regular_triangulation_vertex_base_3<K>>>;
using Cb = CGAL::Triangulation_cell_base_with_info_3<CellInfo, K, TimeStamped<NoHiddenPointsCellBase<K>>>;
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
using Rt = CGAL::Regular_triangulation_3<K, Tds>;
using Cell = Rt::Cell_handle;
using Vertex = Rt::Vertex_handle;

inline Vec3 vec(const Point& p) { return {p.x(), p.y(), p.z()}; }
inline Point point(Vec3 v) { return {v.x, v.y, v.z}; }
inline Vec3 position(Vertex v) { return vec(v->point().point()); }

// A cell's four vertex positions, in CGAL's vertex order.
inline std::array<Vec3, 4> corners(Cell c) { return {position(c->vertex(0)), position(c->vertex(1)), position(c->vertex(2)), position(c->vertex(3))}; }
// The (unsigned) volume of a cell, mm3.
inline double tet_volume(Cell c) {
  const std::array<Vec3, 4> p = corners(c);
  return std::abs(dot(p[1] - p[0], cross(p[2] - p[0], p[3] - p[0]))) / 6;
}
// Facet i's three vertex positions: vertices i+1, i+2, i+3 (mod 4).
inline std::array<Vec3, 3> facet_corners(Cell c, int i) {
  return {position(c->vertex((i + 1) & 3)), position(c->vertex((i + 2) & 3)), position(c->vertex((i + 3) & 3))};
}

}  // namespace volmesh::mesher
