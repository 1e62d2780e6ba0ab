// Rules R1, R2 and R3 of the paper (section 3) on CGAL's regular triangulation with zero weights: the
// weights are what sliver pumping (section 6.2) will change, so the refiner builds on the same structure.
//
// Per cell, cached once when the cell is born: its circumcentre, the subdomain label of the
// circumcentre (D|O(P)), and for each of its 4 facets the surface Delaunay ball (the crossing of the facet's
// dual Voronoi edge with the boundary, largest radius first). Only the cells an insertion creates are
// examined; queue entries of dead cells are recognised by a cell id that is never reused.
#include "volmesh/mesher/refine.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Triangulation_cell_base_3.h>
#include <CGAL/Regular_triangulation_vertex_base_3.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <map>
#include <memory>
#include <set>
#include <tuple>
#include <cmath>
#include <queue>
#include <string>
#include <vector>

#include "volmesh/core/error.hpp"
#include "volmesh/mesh/quality.hpp"
#include "volmesh/mesh/surface_topology.hpp"

namespace volmesh {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using WeightedPoint = K::Weighted_point_3;

struct VertexInfo {
  bool on_surface = false;  // inserted on the boundary (seed or surface Delaunay ball centre)
  bool far = false;         // one of the 8 far box corners
  std::uint64_t index = 0;  // insertion order: a deterministic key for edges
};

// The surface Delaunay ball of a restricted facet: the crossing of its dual Voronoi edge with the boundary
// that has the largest ball (Rule R2 refines with that one).
struct FacetBall {
  Vec3 center;
  double radius = 0;
  Label a = 0, b = 0;  // the labels it separates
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
  std::uint64_t id = 0;
  Vec3 circumcenter;  // weighted (orthocentre) once pumping has given weights
  Label label = 0;    // subdomain of the circumcentre: the cell is in D|O(P) when non-zero
  std::uint32_t mark = 0;  // pumping: in the star being evaluated when equal to the current epoch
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

using Vb = CGAL::Triangulation_vertex_base_with_info_3<VertexInfo, K, CGAL::Regular_triangulation_vertex_base_3<K>>;
using Cb = CGAL::Triangulation_cell_base_with_info_3<CellInfo, K, NoHiddenPointsCellBase<K>>;
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
using Rt = CGAL::Regular_triangulation_3<K, Tds>;
using Cell = Rt::Cell_handle;
using Vertex = Rt::Vertex_handle;

Vec3 vec(const Point& p) { return {p.x(), p.y(), p.z()}; }
Point point(Vec3 v) { return {v.x, v.y, v.z}; }

double smallest_angle_deg(Vec3 a, Vec3 b, Vec3 c) {
  const auto angle = [](Vec3 p, Vec3 q, Vec3 r) {
    const Vec3 u = q - p, v = r - p;
    return std::atan2(norm(cross(u, v)), dot(u, v)) * 180 / 3.14159265358979323846;
  };
  return std::min({angle(a, b, c), angle(b, c, a), angle(c, a, b)});
}

Vec3 triangle_circumcenter(Vec3 a, Vec3 b, Vec3 c) {
  const Vec3 u = b - a, v = c - a, n = cross(u, v);
  return a + (1 / (2 * dot(n, n))) * (dot(u, u) * cross(v, n) + dot(v, v) * cross(n, u));
}

struct Entry {
  double priority;
  std::uint64_t id;
  Cell cell;
  int facet;  // -1 for a cell entry
  bool operator<(const Entry& o) const { return priority != o.priority ? priority < o.priority : id > o.id; }
};

class Refiner {
 public:
  Refiner(const Oracle& oracle, const RefineCriteria& criteria, Reporter& reporter)
      : oracle_(oracle), criteria_(criteria), reporter_(reporter) {}

  // The weighted Delaunay triangulation of given points (weights 0, plus the far corners), cells labelled
  // by the oracle at their circumcentres, then pumped: no refinement.
  RefineResult pump_only(const std::vector<Vec3>& points) {
    insert_far_corners();
    for (const Vec3& p : points) {
      const Vertex v = rt_.insert(WeightedPoint(point(p), 0), hint_);
      if (v->info().index == 0) v->info().index = next_vertex_index_++;
      hint_ = v->cell();
    }
    for (auto c = rt_.all_cells_begin(); c != rt_.all_cells_end(); ++c) born(c);
    RefineResult result;
    result.vertices = static_cast<std::int64_t>(rt_.number_of_vertices());
    result.pump = pump(criteria_.pump);
    result.mesh = output();
    return result;
  }

  RefineResult run() {
    const auto start = std::chrono::steady_clock::now();
    initialize();
    RefineResult result;
    std::int64_t step = 0;
    // Up to 100 rounds of the manifold repair below; each round refines until the queues are empty.
    for (int round = 0; round < 100 && !result.hit_max_vertices; ++round) {
      while (true) {
        if (++step % 1024 == 0) {
          reporter_.throw_if_cancelled("refine");
          report_progress();
        }
        if (static_cast<std::int64_t>(rt_.number_of_vertices()) >= criteria_.max_vertices) {
          result.hit_max_vertices = true;
          break;
        }
        // Rules in the paper's order: facets (R1, R2) before cells (R3).
        if (refine_next_facet(result)) continue;
        if (refine_next_cell(result)) continue;
        break;
      }
      if (result.hit_max_vertices || repair_non_manifold_edges(result) == 0) break;
    }
    reporter_.progress("refine", 1, std::to_string(rt_.number_of_vertices()) + " vertices");
    if (criteria_.min_size_mm > 0) result.skipped_min_size = count_left_by_min_size();
    result.vertices = static_cast<std::int64_t>(rt_.number_of_vertices());
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    facets_ = {};
    cells_ = {};
    if (criteria_.pump.enabled) result.pump = pump(criteria_.pump);
    result.mesh = output();
    return result;
  }

 private:
  // The 8 corners of a box well beyond the domain, so every facet near the domain has two finite cells
  // (their Voronoi edges are segments); their own cells are outside every subdomain.
  void insert_far_corners() {
    const Box3 box = oracle_.bounding_box();
    const Vec3 center = 0.5 * (box.lo + box.hi);
    const double half = 2 * norm(box.hi - box.lo) + 1;
    for (int c = 0; c < 8; ++c) {
      const Vec3 corner = center + Vec3{c & 1 ? half : -half, c & 2 ? half : -half, c & 4 ? half : -half};
      const Vertex v = rt_.insert(WeightedPoint(point(corner), 0));
      v->info().far = true;
      v->info().index = next_vertex_index_++;
    }
  }

  void initialize() {
    insert_far_corners();
    const Box3 box = oracle_.bounding_box();
    for (const Vec3& p : initial_sample(box)) {
      const Vertex v = rt_.insert(WeightedPoint(point(p), 0), hint_);
      v->info().on_surface = true;
      if (v->info().index == 0) v->info().index = next_vertex_index_++;
      hint_ = v->cell();
    }
    const std::uint64_t first_new_id = next_id_;
    for (auto c = rt_.finite_cells_begin(); c != rt_.finite_cells_end(); ++c) born(c);
    for (auto c = rt_.finite_cells_begin(); c != rt_.finite_cells_end(); ++c) enqueue(c, first_new_id);
  }

  // The total work is not known in advance. Each popped queue entry is work done and each queued one work
  // to do, so done / (done + queued) rises towards 1 as the queues drain; it is kept non-decreasing.
  void report_progress() {
    const double done = static_cast<double>(popped_), queued = static_cast<double>(facets_.size() + cells_.size());
    progress_ = std::max(progress_, done / std::max(1.0, done + queued));
    reporter_.progress("refine", progress_,
                       std::to_string(rt_.number_of_vertices()) + " vertices, " + std::to_string(facets_.size()) + " facets and " +
                           std::to_string(cells_.size()) + " cells queued");
  }

  // The initial sample P_i (section 3): the oracle's seeds, one or more on every boundary component, and
  // the crossings of the boundary with the edges of a lattice over the domain, so that the first restricted
  // Delaunay triangulation is not empty. The lattice step is a few facet sizes: refinement adds the rest.
  // Points closer than a third of the step to an earlier one are dropped (the paper's P_i is sparse).
  std::vector<Vec3> initial_sample(const Box3& box) const {
    const Vec3 extent = box.hi - box.lo;
    const double longest = std::max({extent.x, extent.y, extent.z});
    double step = criteria_.facet_size_mm > 0 ? 4 * criteria_.facet_size_mm : 4 * criteria_.facet_distance_mm * 8;
    step = std::clamp(step, longest / 64, longest / 8);
    std::vector<Vec3> candidates;
    for (const SurfaceSeed& seed : oracle_.seeds()) candidates.push_back(seed.point);
    const Vec3 start = box.lo;
    int n[3];
    for (int a = 0; a < 3; ++a) n[a] = static_cast<int>(std::ceil(extent[a] / step)) + 1;
    std::vector<Crossing> cut;
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const Vec3 p = start + Vec3{i * step, j * step, k * step};
          for (int axis = 0; axis < 3; ++axis) {
            Vec3 q = p;
            q[axis] += step;
            cut.clear();
            oracle_.crossings(p, q, cut);
            for (const Crossing& x : cut) candidates.push_back(x.point);
          }
        }
    // Greedy thinning on a hash grid of cell size `spacing`: deterministic (candidates in a fixed order).
    const double spacing = step / 3;
    std::map<std::array<std::int64_t, 3>, std::vector<Vec3>> grid;
    std::vector<Vec3> kept;
    for (const Vec3& c : candidates) {
      std::array<std::int64_t, 3> key;
      for (int a = 0; a < 3; ++a) key[a] = static_cast<std::int64_t>(std::floor((c[a] - box.lo[a]) / spacing));
      bool close = false;
      for (int dz = -1; dz <= 1 && !close; ++dz)
        for (int dy = -1; dy <= 1 && !close; ++dy)
          for (int dx = -1; dx <= 1 && !close; ++dx) {
            const auto it = grid.find({key[0] + dx, key[1] + dy, key[2] + dz});
            if (it == grid.end()) continue;
            for (const Vec3& other : it->second) close |= norm(other - c) < spacing;
          }
      if (close) continue;
      grid[key].push_back(c);
      kept.push_back(c);
    }
    return kept;
  }

  // A new cell: a fresh id, its circumcentre and label. Its facets' balls, and those of the neighbours
  // sharing them (their dual edges now end at this cell's circumcentre), are computed by enqueue.
  void born(Cell c) {
    CellInfo& info = c->info();
    // Infinite cells get an id too: a slot recycled for one must not pass for the cell queued before.
    info.id = next_id_++;
    info.label = 0;
    if (rt_.is_infinite(c)) return;
    const Point cc = rt_.geom_traits().construct_weighted_circumcenter_3_object()(c->vertex(0)->point(), c->vertex(1)->point(),
                                                                                 c->vertex(2)->point(), c->vertex(3)->point());
    info.circumcenter = vec(cc);
    // Four exactly coplanar and cocircular points (a symmetric input, e.g. the tanglecube at 128^3) can make
    // a flat cell, whose circumcentre is not finite: it stands at the cell's centroid, so its label and its
    // facets' dual edges stay defined.
    if (!std::isfinite(info.circumcenter.x) || !std::isfinite(info.circumcenter.y) || !std::isfinite(info.circumcenter.z))
      info.circumcenter = 0.25 * (vec(c->vertex(0)->point().point()) + vec(c->vertex(1)->point().point()) + vec(c->vertex(2)->point().point()) +
                                  vec(c->vertex(3)->point().point()));
    info.label = oracle_.subdomain_at(info.circumcenter);
  }

  static double circumradius(Cell c) { return norm(c->info().circumcenter - vec(c->vertex(0)->point().point())); }

  void compute_facet(Cell c, int i) {
    FacetBall ball;
    bool restricted = false;
    const Cell n = c->neighbor(i);
    if (!rt_.is_infinite(c) && !rt_.is_infinite(n)) {
      // The dual edge in a fixed direction (lexicographic order of its ends), so that the oracle's answer,
      // exact only up to rounding, does not depend on which of the two cells asks.
      Vec3 from = c->info().circumcenter, to = n->info().circumcenter;
      if (std::tie(to.x, to.y, to.z) < std::tie(from.x, from.y, from.z)) std::swap(from, to);
      crossings_.clear();
      oracle_.crossings(from, to, crossings_);
      const Vec3 v0 = vec(c->vertex((i + 1) & 3)->point().point());
      for (const Crossing& x : crossings_) {
        const double r = norm(x.point - v0);
        if (!restricted || r > ball.radius) ball = {x.point, r, std::min(x.before, x.after), std::max(x.before, x.after)};
        restricted = true;
      }
    }
    c->info().facets.set(i, restricted ? &ball : nullptr);
    if (!rt_.is_infinite(n)) n->info().facets.set(n->index(c), restricted ? &ball : nullptr);
  }

  // Computes the balls of c's facets, except those shared with a new cell born before c (already computed
  // from that side: a facet between two new cells is done once), and queues the facets and the cell that
  // violate a criterion. A facet is queued from one side only; facet_priority is the same from both.
  void enqueue(Cell c, std::uint64_t first_new_id) {
    if (rt_.is_infinite(c)) return;
    for (int i = 0; i < 4; ++i) {
      const Cell n = c->neighbor(i);
      if (!rt_.is_infinite(n) && n->info().id >= first_new_id && n->info().id < c->info().id) continue;
      compute_facet(c, i);
      const double priority = facet_priority(c, i);
      if (priority > 0) facets_.push({priority, c->info().id, c, i});
    }
    const double priority = cell_priority(c);
    if (priority > 0) cells_.push({priority, c->info().id, c, -1});
  }

  // The size bound at a surface Delaunay ball's centre / a cell's circumcentre: the smallest of the
  // constant, the field and the labels' values that are set (0: none is).
  static void tighten(double& size, double bound) {
    if (bound > 0 && (size == 0 || bound < size)) size = bound;
  }
  double facet_size_at(const FacetBall& ball) const {
    double size = criteria_.facet_size_mm;
    if (criteria_.facet_size_field) tighten(size, criteria_.facet_size_field(ball.center));
    for (const Label l : {ball.a, ball.b}) {
      const auto it = criteria_.facet_size_per_label.find(l);
      if (it != criteria_.facet_size_per_label.end()) tighten(size, it->second);
    }
    return size;
  }
  double cell_size_at(const CellInfo& info) const {
    double size = criteria_.cell_size_mm;
    if (criteria_.cell_size_field) tighten(size, criteria_.cell_size_field(info.circumcenter));
    const auto it = criteria_.cell_size_per_label.find(info.label);
    if (it != criteria_.cell_size_per_label.end()) tighten(size, it->second);
    return size;
  }

  // > 0 when the restricted facet (c, i) must be refined: R1 facets first (a vertex off the surface), then
  // R2 by how much the ball exceeds the size, distance or angle bound.
  double facet_priority(Cell c, int i) const {
    const FacetBall* found = c->info().facets.get(i);
    if (!found) return 0;
    const FacetBall& ball = *found;
    Vec3 p[3];
    bool all_on_surface = true;
    for (int k = 0; k < 3; ++k) {
      const Vertex v = c->vertex((i + 1 + k) & 3);
      p[k] = vec(v->point().point());
      all_on_surface &= v->info().on_surface;
    }
    if (respect_min_size_ && criteria_.min_size_mm > 0 && ball.radius < criteria_.min_size_mm) return 0;
    if (!all_on_surface) return 1e9 + ball.radius;  // Rule R1
    double worst = 0;
    const double size = facet_size_at(ball);
    if (size > 0) worst = std::max(worst, ball.radius / size - 1);
    if (criteria_.facet_distance_mm > 0)
      worst = std::max(worst, norm(ball.center - triangle_circumcenter(p[0], p[1], p[2])) / criteria_.facet_distance_mm - 1);
    if (criteria_.facet_angle_deg > 0) worst = std::max(worst, criteria_.facet_angle_deg / std::max(smallest_angle_deg(p[0], p[1], p[2]), 1e-9) - 1);
    return worst > 1e-12 ? worst : 0;
  }

  static bool all_vertices_on_surface(Cell c) {
    for (int k = 0; k < 4; ++k)
      if (!c->vertex(k)->info().on_surface) return false;
    return true;
  }
  static TetQuality cell_quality(Cell c) {
    return tet_quality(vec(c->vertex(0)->point().point()), vec(c->vertex(1)->point().point()), vec(c->vertex(2)->point().point()),
                       vec(c->vertex(3)->point().point()));
  }

  // > 0 when the cell of D|O(P) must be refined: Rule R3 (size, radius-edge), then the boundary slivers
  // (RefineCriteria::boundary_sliver_angle_deg) that pumping cannot remove.
  double cell_priority(Cell c) const {
    const double r3 = r3_priority(c);
    return r3 > 0 ? r3 : boundary_sliver_priority(c);
  }
  double boundary_sliver_priority(Cell c) const {
    const double bound = criteria_.boundary_sliver_angle_deg;
    if (bound <= 0 || c->info().label == 0 || !all_vertices_on_surface(c)) return 0;
    if (respect_min_size_ && criteria_.min_size_mm > 0 && circumradius(c) < criteria_.min_size_mm) return 0;
    const double angle = cell_quality(c).min_dihedral_deg;
    return angle < bound ? bound / std::max(angle, 1e-3) - 1 : 0;
  }
  double r3_priority(Cell c) const {
    const CellInfo& info = c->info();
    if (info.label == 0) return 0;
    const double radius = circumradius(c);
    if (respect_min_size_ && criteria_.min_size_mm > 0 && radius < criteria_.min_size_mm) return 0;
    double worst = 0;
    const double size = cell_size_at(info);
    if (size > 0) worst = std::max(worst, radius / size - 1);
    if (criteria_.radius_edge > 0) {
      double shortest = 1e300;
      for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b) shortest = std::min(shortest, norm(vec(c->vertex(a)->point().point()) - vec(c->vertex(b)->point().point())));
      worst = std::max(worst, radius / shortest / criteria_.radius_edge - 1);
    }
    return worst > 1e-12 ? worst : 0;
  }

  // The paper's guarantees need a sample fine enough for the local feature size; where the criteria are
  // coarser than a thin part or a junction of three labels, a label's boundary can come out pinched (an
  // edge with 4 triangles of one label's surface, or two sheets touching at a vertex). Like CGAL Mesh_3's
  // manifold criterion, these places are refined: around each pinched vertex (or edge end) the largest
  // surface Delaunay ball gets its centre inserted, and refinement resumes. Returns how many points were
  // inserted.
  std::int64_t repair_non_manifold_edges(RefineResult& result) {
    struct Side {
      Cell cell;
      int facet;
    };
    // Each label's boundary: the facets between cells of different labels, each once (from the side of
    // the smaller label), with the vertices' insertion indices as keys.
    std::map<Label, std::vector<SurfaceTriangle>> surfaces;
    std::map<Label, std::vector<Side>> sides;
    for (auto c = rt_.finite_cells_begin(); c != rt_.finite_cells_end(); ++c)
      for (int i = 0; i < 4; ++i) {
        const Cell n = c->neighbor(i);
        const Label a = c->info().label, b = rt_.is_infinite(n) ? 0 : n->info().label;
        if (a >= b) continue;
        const SurfaceTriangle t{c->vertex((i + 1) & 3)->info().index, c->vertex((i + 2) & 3)->info().index, c->vertex((i + 3) & 3)->info().index};
        for (const Label l : {a, b})
          if (l != 0) {
            surfaces[l].push_back(t);
            sides[l].push_back({c, i});
          }
      }
    // Around each pinched edge or vertex, the largest surface Delaunay ball gets its centre inserted.
    std::vector<Vec3> centers;
    for (const auto& [label, triangles] : surfaces) {
      std::set<std::uint64_t> bad;
      for (const auto& e : nonmanifold_edges(triangles)) bad.insert(e.begin(), e.end());
      for (const std::uint64_t v : pinched_vertices(triangles)) bad.insert(v);
      if (bad.empty()) continue;
      std::map<std::uint64_t, const FacetBall*> biggest;
      for (std::size_t f = 0; f < triangles.size(); ++f) {
        const FacetBall* ball = sides.at(label)[f].cell->info().facets.get(sides.at(label)[f].facet);
        if (!ball || (criteria_.min_size_mm > 0 && ball->radius < criteria_.min_size_mm)) continue;
        for (const std::uint64_t v : triangles[f])
          if (bad.count(v) && (!biggest[v] || ball->radius > biggest[v]->radius)) biggest[v] = ball;
      }
      for (const auto& [v, ball] : biggest)
        if (ball) centers.push_back(ball->center);
    }
    std::sort(centers.begin(), centers.end(), [](Vec3 p, Vec3 q) { return std::make_tuple(p.x, p.y, p.z) < std::make_tuple(q.x, q.y, q.z); });
    centers.erase(std::unique(centers.begin(), centers.end()), centers.end());
    std::int64_t inserted = 0;
    for (const Vec3& p : centers) inserted += insert(p, true, hint_);
    result.insertions_manifold += inserted;
    return inserted;
  }

  // Restricted facets and cells that still violate a criterion: only the minimum size can have left them.
  std::int64_t count_left_by_min_size() {
    respect_min_size_ = false;
    std::int64_t left = 0;
    for (auto c = rt_.finite_cells_begin(); c != rt_.finite_cells_end(); ++c) {
      left += cell_priority(c) > 0;
      for (int i = 0; i < 4; ++i) {
        const Cell n = c->neighbor(i);
        // Each facet once: from the cell with the smaller id (or the finite one).
        if (rt_.is_infinite(n) || c->info().id < n->info().id) left += facet_priority(c, i) > 0;
      }
    }
    respect_min_size_ = true;
    return left;
  }

  // Cells are never freed during refinement, only recycled, so a queued handle always points into the
  // container: used and with the same id means it is the cell that was queued. (is_cell would search the
  // container's blocks.)
  bool alive(const Entry& e) const { return rt_.tds().cells().is_used(e.cell) && e.cell->info().id == e.id; }

  bool refine_next_facet(RefineResult& result) {
    while (!facets_.empty()) {
      const Entry e = facets_.top();
      facets_.pop();
      ++popped_;
      if (!alive(e)) continue;
      const double priority = facet_priority(e.cell, e.facet);
      if (priority <= 0) continue;
      const FacetBall ball = *e.cell->info().facets.get(e.facet);
      const bool r1 = priority >= 1e9;
      if (!insert(ball.center, true, e.cell)) continue;
      ++(r1 ? result.insertions_r1 : result.insertions_r2);
      return true;
    }
    return false;
  }

  bool refine_next_cell(RefineResult& result) {
    while (!cells_.empty()) {
      const Entry e = cells_.top();
      cells_.pop();
      ++popped_;
      if (!alive(e) || cell_priority(e.cell) <= 0) continue;
      const bool sliver = r3_priority(e.cell) <= 0;
      const Vec3 c = e.cell->info().circumcenter;
      // Rule R3.2: if the circumcentre lies in a surface Delaunay ball, refine that facet instead. Such a
      // ball lies in the Delaunay balls of its facet's two cells, so its facet is a facet of a cell in
      // conflict with the circumcentre.
      conflicts_.clear();
      rt_.find_conflicts(WeightedPoint(point(c), 0), e.cell, CGAL::Emptyset_iterator(), std::back_inserter(conflicts_), CGAL::Emptyset_iterator());
      const FacetBall* encroached = nullptr;
      for (const Cell& k : conflicts_)
        for (int i = 0; i < 4; ++i) {
          const FacetBall* ball = k->info().facets.get(i);
          if (ball && norm(c - ball->center) < ball->radius && (!encroached || ball->radius > encroached->radius)) encroached = ball;
        }
      if (encroached && insert(encroached->center, true, e.cell)) {
        ++(sliver ? result.insertions_boundary_sliver : result.insertions_r32);
        // The ball's centre need not conflict with this cell; if the cell survived, it is still to refine.
        if (alive(e)) cells_.push(e);
        return true;
      }
      if (!insert(c, false, e.cell)) continue;
      ++(sliver ? result.insertions_boundary_sliver : result.insertions_r31);
      return true;
    }
    return false;
  }

  // Inserts p; false if it coincides with a vertex, or nearly (nothing changes then). Near a singular point
  // of the boundary (the tanglecube's interpolant at 128^3 has one) the dual edges of near-degenerate cells
  // are rounded far enough that their crossing is a vertex already there, to 1e-14 mm: inserting it made
  // flat tets. A point within a thousandth of the minimum size of a vertex of its cell is taken as that
  // vertex.
  bool insert(Vec3 p, bool on_surface, Cell hint) {
    Rt::Locate_type type;
    int li, lj;
    const WeightedPoint wp(point(p), 0);
    const Cell located = rt_.locate(wp, type, li, lj, hint);
    if (type == Rt::VERTEX) return false;
    if (!rt_.is_infinite(located))
      for (int k = 0; k < 4; ++k)
        if (norm(vec(located->vertex(k)->point().point()) - p) < coincidence_mm_) return false;
    const Vertex v = rt_.insert(wp, type, located, li, lj);
    if (v == Vertex()) return false;
    v->info().on_surface = on_surface;
    v->info().index = next_vertex_index_++;
    hint_ = v->cell();
    new_cells_.clear();
    rt_.incident_cells(v, std::back_inserter(new_cells_));
    const std::uint64_t first_new_id = next_id_;
    for (const Cell& c : new_cells_) born(c);
    for (const Cell& c : new_cells_) enqueue(c, first_new_id);
    return true;
  }

  // ---- Sliver pumping (section 6.2) ----

  double pump_measure(const TetQuality& q) const {
    return criteria_.pump.quality == PumpQuality::MinDihedral ? q.min_dihedral_deg : q.radius_ratio;
  }
  double quality_of(const Point& a, const Point& b, const Point& c, const Point& d) const {
    return pump_measure(tet_quality(vec(a), vec(b), vec(c), vec(d)));
  }
  double quality_of(Cell c) const { return pump_measure(cell_quality(c)); }

  // A candidate star of vertex v: the cells it replaces (marked with the current epoch) and, for each
  // boundary facet of that region, the outside neighbour and its facet index (the new cell is built on it).
  struct PumpMove {
    Vertex v;
    double weight = 0, new_min = -1;
    std::vector<Cell> region;
  };

  // Evaluates the region: the new cells are the cones from v over its boundary facets, each taking the
  // label of the region cell it is built on. Returns the worst quality of the new labelled cells, or -1 if
  // the move is not allowed: a new cell not positively oriented, the region reaching an infinite cell, or
  // the boundary/interface triangles not exactly the same as before.
  double evaluate_star(Vertex v, const std::vector<Cell>& region, double& old_min) const {
    const Point& p = v->point().point();
    old_min = 1e300;
    // Label changes inside the region (they disappear) and between new cells (they appear).
    using Key = std::tuple<std::uint64_t, std::uint64_t, std::uint64_t, Label, Label>;
    const auto key = [](std::uint64_t a, std::uint64_t b, std::uint64_t c, Label x, Label y) {
      std::uint64_t k[3] = {a, b, c};
      std::sort(k, k + 3);
      return Key{k[0], k[1], k[2], std::min(x, y), std::max(x, y)};
    };
    std::vector<Key> before, after;
    struct EdgeLabel {
      std::uint64_t a, b;
      Label label;
    };
    std::vector<EdgeLabel> edges;
    double new_min = 1e300;
    const auto orientation = rt_.geom_traits().orientation_3_object();
    for (const Cell& c : region) {
      if (c->info().label != 0) old_min = std::min(old_min, quality_of(c));
      for (int i = 0; i < 4; ++i) {
        const Cell n = c->neighbor(i);
        if (rt_.is_infinite(n)) return -1;
        const Vertex f[3] = {c->vertex((i + 1) & 3), c->vertex((i + 2) & 3), c->vertex((i + 3) & 3)};
        if (n->info().mark == epoch_) {
          if (c->info().id < n->info().id && c->info().label != n->info().label)
            before.push_back(key(f[0]->info().index, f[1]->info().index, f[2]->info().index, c->info().label, n->info().label));
          continue;
        }
        // Boundary facet: the new cell is c with vertex i replaced by v.
        Point q[4];
        for (int k = 0; k < 4; ++k) q[k] = k == i ? p : c->vertex(k)->point().point();
        if (orientation(q[0], q[1], q[2], q[3]) != CGAL::POSITIVE) return -1;
        if (c->info().label != 0) new_min = std::min(new_min, quality_of(q[0], q[1], q[2], q[3]));
        for (int e = 0; e < 3; ++e) {
          const std::uint64_t a = f[e]->info().index, b = f[(e + 1) % 3]->info().index;
          edges.push_back({std::min(a, b), std::max(a, b), c->info().label});
        }
      }
    }
    // Each edge of the region's boundary is shared by two new cells, across the new facet (v, a, b).
    std::sort(edges.begin(), edges.end(), [](const EdgeLabel& x, const EdgeLabel& y) { return std::tie(x.a, x.b, x.label) < std::tie(y.a, y.b, y.label); });
    for (std::size_t k = 0; k + 1 < edges.size(); k += 2) {
      if (edges[k].a != edges[k + 1].a || edges[k].b != edges[k + 1].b) return -1;  // not a closed boundary
      if (edges[k].label != edges[k + 1].label)
        after.push_back(key(v->info().index, edges[k].a, edges[k].b, edges[k].label, edges[k + 1].label));
    }
    std::sort(before.begin(), before.end());
    std::sort(after.begin(), after.end());
    if (before != after) return -1;
    return new_min == 1e300 ? 1e300 : new_min;
  }

  // The power of point p against cell c's orthosphere: p (with weight w) conflicts with c when w exceeds it.
  double critical_weight(const Point& p, Cell c) const {
    const Point z = rt_.geom_traits().construct_weighted_circumcenter_3_object()(c->vertex(0)->point(), c->vertex(1)->point(),
                                                                                c->vertex(2)->point(), c->vertex(3)->point());
    const WeightedPoint& q = c->vertex(0)->point();
    const double r2 = CGAL::squared_distance(z, q.point()) - q.weight();
    return CGAL::squared_distance(p, z) - r2;
  }

  // Raising v's weight from its current value grows its star: a cell outside joins when the weight passes
  // its critical weight and it touches the star. Between two such events the star is fixed, so each
  // interval is tried once (at its middle), up to the bound (weight_bound * N(v))^2.
  void best_move_for(Vertex v, PumpMove& best) {
    const Point& p = v->point().point();
    double nearest = 1e300;
    adjacent_.clear();
    rt_.finite_adjacent_vertices(v, std::back_inserter(adjacent_));
    for (const Vertex& u : adjacent_) nearest = std::min(nearest, CGAL::squared_distance(p, u->point().point()));
    const double bound = criteria_.pump.weight_bound * criteria_.pump.weight_bound * nearest;
    const double current = v->point().weight();
    if (!(bound > current)) return;
    ++epoch_;
    region_.clear();
    rt_.incident_cells(v, std::back_inserter(region_));
    using Candidate = std::pair<double, Cell>;
    std::priority_queue<Candidate, std::vector<Candidate>, std::greater<>> frontier;
    const auto add = [&](Cell c) {
      c->info().mark = epoch_;
      region_.push_back(c);
      for (int i = 0; i < 4; ++i) {
        const Cell n = c->neighbor(i);
        if (n->info().mark != epoch_ && !rt_.is_infinite(n)) frontier.push({critical_weight(p, n), n});
      }
    };
    const std::vector<Cell> star = region_;
    region_.clear();
    for (const Cell& c : star) {
      if (rt_.is_infinite(c)) return;
      c->info().mark = epoch_;
    }
    for (const Cell& c : star) add(c);
    for (int event = 0; event < criteria_.pump.max_events && !frontier.empty(); ++event) {
      const double w = std::max(frontier.top().first, current);
      if (w >= bound) break;
      while (!frontier.empty() && frontier.top().first <= w) {
        const Cell c = frontier.top().second;
        frontier.pop();
        if (c->info().mark != epoch_) add(c);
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

  // Replaces the region by the cones from v over its boundary and gives v its new weight; the new cells
  // take the labels of the region cells they are built on. Returns the new cells.
  void apply(const PumpMove& move) {
    struct Outside {
      Cell cell;
      int facet;
      Label label;
    };
    std::vector<Outside> outside;
    ++epoch_;
    for (const Cell& c : move.region) c->info().mark = epoch_;
    Cell start;
    int start_facet = -1;
    for (const Cell& c : move.region)
      for (int i = 0; i < 4; ++i) {
        const Cell n = c->neighbor(i);
        if (n->info().mark == epoch_) continue;
        outside.push_back({n, n->index(c), c->info().label});
        start = c;
        start_facet = i;
      }
    rt_.tds().insert_in_hole(move.region.begin(), move.region.end(), start, start_facet, move.v);
    move.v->set_point(WeightedPoint(move.v->point().point(), move.weight));
    for (const Outside& o : outside) {
      const Cell c = o.cell->neighbor(o.facet);
      c->info().id = next_id_++;
      c->info().label = o.label;
      c->info().circumcenter = vec(rt_.geom_traits().construct_weighted_circumcenter_3_object()(
          c->vertex(0)->point(), c->vertex(1)->point(), c->vertex(2)->point(), c->vertex(3)->point()));
    }
  }

  PumpResult pump(const PumpCriteria& pc) {
    const auto start = std::chrono::steady_clock::now();
    PumpResult r;
    r.ran = true;
    std::priority_queue<Entry> slivers;  // worst first: priority = target - quality
    r.min_quality_before = 1e300;
    for (auto c = rt_.finite_cells_begin(); c != rt_.finite_cells_end(); ++c) {
      if (c->info().label == 0) continue;
      const double q = quality_of(c);
      r.min_quality_before = std::min(r.min_quality_before, q);
      if (q < pc.target) {
        ++r.slivers_before;
        slivers.push({pc.target - q, c->info().id, c, -1});
      }
    }
    r.stopped_by = "target";
    std::int64_t step = 0;
    bool unimproved = false;
    while (!slivers.empty()) {
      if (step++ % 256 == 0) {  // from the first step: a cancel request is honoured at once
        reporter_.throw_if_cancelled("pump");
        reporter_.progress("pump", 1 - static_cast<double>(slivers.size()) / static_cast<double>(std::max<std::int64_t>(1, r.slivers_before)),
                           std::to_string(r.pumped) + " weights changed, " + std::to_string(slivers.size()) + " slivers queued");
      }
      if (pc.time_limit_s > 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > pc.time_limit_s) {
        r.stopped_by = "time limit";
        break;
      }
      const Entry e = slivers.top();
      slivers.pop();
      if (!alive(e) || quality_of(e.cell) >= pc.target) continue;
      PumpMove best;
      for (int k = 0; k < 4; ++k) {
        const Vertex v = e.cell->vertex(k);
        if (!v->info().far) best_move_for(v, best);
      }
      if (best.v == Vertex()) {
        unimproved = true;
        continue;
      }
      apply(best);
      ++r.pumped;
      new_cells_.clear();
      rt_.incident_cells(best.v, std::back_inserter(new_cells_));
      for (const Cell& c : new_cells_) {
        if (rt_.is_infinite(c) || c->info().label == 0) continue;
        const double q = quality_of(c);
        if (q < pc.target) slivers.push({pc.target - q, c->info().id, c, -1});
      }
    }
    r.min_quality_after = 1e300;
    for (auto c = rt_.finite_cells_begin(); c != rt_.finite_cells_end(); ++c) {
      if (c->info().label == 0) continue;
      const double q = quality_of(c);
      r.min_quality_after = std::min(r.min_quality_after, q);
      r.slivers_after += q < pc.target;
    }
    if (r.stopped_by == "target" && (unimproved || r.slivers_after > 0)) r.stopped_by = "no improvement";
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    reporter_.progress("pump", 1, std::to_string(r.pumped) + " weights changed");
    return r;
  }

  // The cells of D|O(P) as tets, and the facets between cells of different labels (or a labelled cell and
  // an unlabelled or infinite one) as boundary/interface triangles, read off the adjacency directly.
  TetMesh output() const {
    // CGAL's cells are positive in the grid frame (exact predicates); a reflecting grid-to-world map turns
    // all of them inside out. Decided once from the map, not per tet in rounded world coordinates, where a
    // near-flat sliver's sign is noise. The flip swaps local vertices 2 and 3.
    const Vec3 o = oracle_.grid_to_world({0, 0, 0});
    const bool flip = orientation(o, oracle_.grid_to_world({1, 0, 0}), oracle_.grid_to_world({0, 1, 0}), oracle_.grid_to_world({0, 0, 1})) < 0;
    constexpr int kFlipped[4] = {0, 1, 3, 2};
    const auto label_of = [this](Cell c) { return rt_.is_infinite(c) ? 0 : c->info().label; };
    TetMesh mesh;
    std::size_t labelled = 0;
    for (auto c = rt_.finite_cells_begin(); c != rt_.finite_cells_end(); ++c) labelled += c->info().label != 0;
    mesh.tets.reserve(labelled);
    constexpr VertexId kUnset = ~VertexId(0);
    std::vector<VertexId> index(next_vertex_index_, kUnset);  // by insertion index
    for (auto c = rt_.finite_cells_begin(); c != rt_.finite_cells_end(); ++c) {
      const Label label = c->info().label;
      if (label == 0) continue;
      Tet t;
      for (int k = 0; k < 4; ++k) {
        const Vertex v = c->vertex(flip ? kFlipped[k] : k);
        VertexId& id = index[v->info().index];
        if (id == kUnset) {
          id = static_cast<VertexId>(mesh.points.size());
          mesh.points.push_back(oracle_.grid_to_world(vec(v->point().point())));
        }
        t.v[k] = id;
      }
      t.label = label;
      mesh.tets.push_back(t);
      // A boundary face once, from its labelled side; an interface once, from the smaller label.
      for (int i = 0; i < 4; ++i) {
        const Label other = label_of(c->neighbor(i));
        if (other != label && (other == 0 || label < other)) mesh.faces.push_back(outward_face(t, flip ? kFlipped[i] : i, other));
      }
    }
    sort_faces(mesh.faces);
    return mesh;
  }

  const Oracle& oracle_;
  const RefineCriteria& criteria_;
  Reporter& reporter_;
  Rt rt_;
  Cell hint_;
  std::uint64_t next_id_ = 1, next_vertex_index_ = 1;
  bool respect_min_size_ = true;
  std::uint64_t popped_ = 0;  // queue entries taken, for the progress estimate
  double progress_ = 0;
  std::priority_queue<Entry> facets_, cells_;
  std::vector<Crossing> crossings_;
  std::vector<Cell> conflicts_, new_cells_, region_;
  std::vector<Vertex> adjacent_;
  std::uint32_t epoch_ = 0;  // pumping: marks the cells of the star under evaluation
  // Points closer than this to a vertex are that vertex (see insert).
  double coincidence_mm_ = 1e-3 * (criteria_.min_size_mm > 0 ? criteria_.min_size_mm : 1e-6 * norm(oracle_.bounding_box().hi - oracle_.bounding_box().lo));
};

}  // namespace

void PumpCriteria::validate() const {
  if (!enabled) return;
  if (!std::isfinite(target) || target <= 0 || (quality == PumpQuality::MinDihedral ? target > 70.5 : target > 1.0 / 3))
    throw Error(ErrorCode::InvalidArgument, "--pump-target-angle " + std::to_string(target) + ": must be above 0 and at most the regular tetrahedron's");
  if (!(weight_bound > 0 && weight_bound < 0.5))
    throw Error(ErrorCode::InvalidArgument, "pump weight bound " + std::to_string(weight_bound) + " must be in (0, 0.5)");
  if (!std::isfinite(time_limit_s) || time_limit_s < 0)
    throw Error(ErrorCode::InvalidArgument, "--pump-time-limit " + std::to_string(time_limit_s) + " must be >= 0");
  if (max_events < 1) throw Error(ErrorCode::InvalidArgument, "pump max events must be >= 1");
}

void RefineCriteria::validate() const {
  pump.validate();
  const auto check = [](double value, const char* name) {
    if (!std::isfinite(value) || value < 0) throw Error(ErrorCode::InvalidArgument, std::string(name) + " " + std::to_string(value) + " must be >= 0");
  };
  check(facet_angle_deg, "--facet-angle");
  check(facet_size_mm, "--facet-size");
  check(facet_distance_mm, "--facet-distance");
  check(cell_size_mm, "--cell-size");
  check(radius_edge, "--radius-edge");
  check(min_size_mm, "--min-size");
  check(boundary_sliver_angle_deg, "--boundary-sliver-angle");
  if (boundary_sliver_angle_deg > 70.5)
    throw Error(ErrorCode::InvalidArgument, "--boundary-sliver-angle " + std::to_string(boundary_sliver_angle_deg) + " deg: no tetrahedron has all its dihedral angles above 70.5");
  if (facet_angle_deg > 30) throw Error(ErrorCode::InvalidArgument, "--facet-angle " + std::to_string(facet_angle_deg) + " deg: above 30 the refinement may not terminate");
  if (radius_edge > 0 && radius_edge < 1) throw Error(ErrorCode::InvalidArgument, "--radius-edge " + std::to_string(radius_edge) + " is below 1: no tetrahedron meets it");
  if (max_vertices < 9) throw Error(ErrorCode::InvalidArgument, "--max-vertices " + std::to_string(max_vertices) + " is too small");
  for (const auto& [label, size] : cell_size_per_label) check(size, "--label-size");
  for (const auto& [label, size] : facet_size_per_label) check(size, "--label-size");
  if (facet_size_mm == 0 && facet_distance_mm == 0 && !facet_size_field && facet_size_per_label.empty())
    throw Error(ErrorCode::InvalidArgument, "neither --facet-size nor --facet-distance is set: nothing bounds the surface sampling");
}

std::vector<float> lipschitz_lift(const std::vector<float>& values, const std::array<std::int64_t, 3>& size, Vec3 spacing_mm) {
  std::vector<float> lifted = values;
  const auto index = [&](std::int64_t i, std::int64_t j, std::int64_t k) { return static_cast<std::size_t>(i + size[0] * (j + size[1] * k)); };
  // The 13 neighbours before a node in x-fastest order (and, mirrored, the 13 after it).
  std::vector<std::array<int, 3>> before;
  for (int dk = -1; dk <= 0; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di)
        if (dk < 0 || dj < 0 || (dj == 0 && di < 0)) before.push_back({di, dj, dk});
  bool changed = true;
  for (int sweep = 0; sweep < 10 && changed; ++sweep) {
    changed = false;
    for (const int direction : {1, -1})
      for (std::int64_t kk = 0; kk < size[2]; ++kk)
        for (std::int64_t jj = 0; jj < size[1]; ++jj)
          for (std::int64_t ii = 0; ii < size[0]; ++ii) {
            const std::int64_t i = direction > 0 ? ii : size[0] - 1 - ii, j = direction > 0 ? jj : size[1] - 1 - jj,
                               k = direction > 0 ? kk : size[2] - 1 - kk;
            float& here = lifted[index(i, j, k)];
            for (const auto& d : before) {
              const std::int64_t ni = i + direction * d[0], nj = j + direction * d[1], nk = k + direction * d[2];
              if (ni < 0 || nj < 0 || nk < 0 || ni >= size[0] || nj >= size[1] || nk >= size[2]) continue;
              const double step = norm(Vec3{d[0] * spacing_mm.x, d[1] * spacing_mm.y, d[2] * spacing_mm.z});
              const float through = static_cast<float>(lifted[index(ni, nj, nk)] + step);
              if (through < here) {
                here = through;
                changed = true;
              }
            }
          }
  }
  return lifted;
}

RefineResult refine(const Oracle& oracle, const RefineCriteria& criteria, Reporter& reporter) {
  criteria.validate();
  return Refiner(oracle, criteria, reporter).run();
}

RefineResult pump_points(const Oracle& oracle, const std::vector<Vec3>& points, const PumpCriteria& pump, Reporter& reporter) {
  RefineCriteria criteria;
  criteria.facet_size_mm = 1;  // unused: validate() wants some surface bound
  criteria.pump = pump;
  criteria.pump.enabled = true;
  criteria.validate();
  return Refiner(oracle, criteria, reporter).pump_only(points);
}

}  // namespace volmesh
