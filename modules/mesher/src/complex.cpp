#include "complex.hpp"

#include "volmesh/mesher/refine.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <set>
#include <tuple>

namespace volmesh::mesher {

void Complex::insert_far_corners() {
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

void Complex::insert_sample(Vec3 p, bool on_surface, Scratch& scratch) {
  const Vertex v = rt_.insert(WeightedPoint(point(p), 0), scratch.hint);
  if (on_surface) v->info().on_surface = true;
  // A point given twice is one vertex, numbered once.
  if (v->info().index == 0) v->info().index = next_vertex_index_++;
  scratch.hint = v->cell();
}

bool Complex::insert(Vec3 p, bool on_surface, Cell hint, Scratch& scratch) {
  Rt::Locate_type type;
  int li, lj;
  const Cell located = rt_.locate(WeightedPoint(point(p), 0), type, li, lj, hint);
  if (type == Rt::VERTEX || !find_zone(p, located, -1, scratch.zone) || scratch.zone.coincident) return false;
  scratch.new_cells.clear();
  scratch.first_new_id = next_id_;
  const Vertex v = insert_in_zone(scratch.zone, on_surface, scratch.new_cells);
  scratch.hint = v->cell();
  for (const Cell& c : scratch.new_cells) born_geometry(c);
  return true;
}

Point Complex::orthocenter(Cell c) const {
  return rt_.geom_traits().construct_weighted_circumcenter_3_object()(c->vertex(0)->point(), c->vertex(1)->point(), c->vertex(2)->point(),
                                                                     c->vertex(3)->point());
}

namespace {

bool finite(Vec3 p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

// The point a cell stands for: its orthocentre, or for a flat cell (four exactly coplanar and cocircular
// points of a symmetric input, e.g. the tanglecube at 128^3), whose orthocentre is not finite, its
// centroid, so its label and its facets' dual edges stay defined.
Vec3 cell_center(const Complex& complex, Cell c) {
  const Vec3 center = vec(complex.orthocenter(c));
  if (finite(center)) return center;
  const std::array<Vec3, 4> p = corners(c);
  return 0.25 * (p[0] + p[1] + p[2] + p[3]);
}

}  // namespace

void incident_cells(Vertex v, CellTable& seen, std::vector<Cell>& out) {
  seen.clear();
  out.clear();
  out.push_back(v->cell());
  seen.insert(v->cell());
  for (std::size_t k = 0; k < out.size(); ++k) {
    const Cell c = out[k];
    for (int i = 0; i < 4; ++i) {
      const Cell n = c->neighbor(i);
      // Each cell is read when its turn comes, and those across the star's boundary by the callers after
      // (pumping's region): asked for from memory now (see find_zone).
      __builtin_prefetch(&*n);
      if (c->vertex(i) != v && seen.insert(n)) out.push_back(n);
    }
  }
}

bool Complex::find_zone(Vec3 p, Cell start, int i, ConflictZone& zone) const {
  zone.point = p;
  zone.coincident = false;
  zone.cells.clear();
  zone.boundary.clear();
  thread_local CellTable visited;
  visited.clear();
  const WeightedPoint wp(point(p), 0);
  // The same test as CGAL's insertion (Regular_triangulation_3::in_conflict_3, symbolic perturbation on),
  // so the zone is the one it would find; an infinite cell is never in conflict with a point inside the
  // far box.
  const auto test = [&](Cell c) {
    return visited.get(c, [&] { return !rt_.is_infinite(c) && rt_.side_of_power_sphere(c, wp, true) == CGAL::ON_BOUNDED_SIDE; });
  };
  if (!test(start).first) {
    if (i < 0) return false;
    start = start->neighbor(i);
    if (!test(start).first) return false;
  }
  zone.cells.push_back(start);
  for (std::size_t k = 0; k < zone.cells.size(); ++k) {
    const Cell c = zone.cells[k];
    for (int j = 0; j < 4; ++j) {
      const Cell n = c->neighbor(j);
      const auto [conflict, first] = test(n);
      if (!conflict) {
        zone.boundary.push_back({c, j, n->index(c)});
      } else if (first) {
        zone.cells.push_back(n);
        // The search waits on memory (the cells are spread over the container: a cell's first read is a
        // cache miss): n's neighbours are read when n's turn comes, so they are asked for now (skull-S
        // refinement 8% faster on one thread, 6% on two).
        for (int t = 0; t < 4; ++t) __builtin_prefetch(&*n->neighbor(t));
      }
    }
  }
  // p's nearest vertex is joined to it once inserted, so it is a vertex of the zone's boundary.
  for (const auto& [c, j, mirror] : zone.boundary)
    for (int k = 1; k < 4; ++k)
      if (norm(position(c->vertex((j + k) & 3)) - p) < coincidence_mm_) zone.coincident = true;
  return true;
}

Vertex Complex::insert_in_zone(const ConflictZone& zone, bool on_surface, std::vector<Cell>& new_cells) {
  const std::size_t first = new_cells.size();
  Reservation reserved = reserve(zone, on_surface, new_cells);
  reserved.cells = new_cells.data() + first;
  thread_local std::vector<std::uint64_t> old_ids;
  old_ids.resize(zone.cells.size());
  fill(zone, reserved, old_ids.data());
  finish(zone, reserved, old_ids.data());
  return reserved.vertex;
}

Complex::Reservation Complex::reserve(const ConflictZone& zone, bool on_surface, std::vector<Cell>& new_cells) {
  Tds& tds = rt_.tds();
  const Vertex v = tds.create_vertex();
  v->set_point(WeightedPoint(point(zone.point), 0));
  v->info().on_surface = on_surface;
  v->info().index = next_vertex_index_++;
  const std::size_t reused = std::min(zone.cells.size(), zone.boundary.size());
  new_cells.insert(new_cells.end(), zone.cells.begin(), zone.cells.begin() + static_cast<std::ptrdiff_t>(reused));
  for (std::size_t m = reused; m < zone.boundary.size(); ++m) new_cells.push_back(tds.create_cell());
  const Reservation reserved{v, next_id_, nullptr};
  next_id_ += zone.boundary.size();
  return reserved;
}

namespace {

// The edges of a zone's boundary, each shared by two boundary facets: open addressing on the pair of
// vertex addresses (only matched, never ordered by), one table per thread.
class EdgeTable {
 public:
  void reset(std::size_t edges) {
    std::size_t size = 16;
    while (size < 2 * edges) size *= 2;
    slots_.assign(size, Slot{});
  }
  // Joins facet i of n to the new cell met before across the same edge (a, b), or records it.
  void join(Vertex a, Vertex b, Cell n, int i) {
    std::uintptr_t lo = reinterpret_cast<std::uintptr_t>(&*a), hi = reinterpret_cast<std::uintptr_t>(&*b);
    if (hi < lo) std::swap(lo, hi);
    const std::size_t mask = slots_.size() - 1;
    std::size_t h = static_cast<std::size_t>((lo ^ hi * 31) * 0x9E3779B97F4A7C15ull >> 40) & mask;
    while (slots_[h].lo && !(slots_[h].lo == lo && slots_[h].hi == hi)) h = (h + 1) & mask;
    Slot& slot = slots_[h];
    if (!slot.lo) {
      slot = {lo, hi, n, i};
      return;
    }
    n->set_neighbor(i, slot.cell);
    slot.cell->set_neighbor(slot.index, n);
  }

 private:
  struct Slot {
    std::uintptr_t lo = 0, hi = 0;
    Cell cell;
    int index = 0;
  };
  std::vector<Slot> slots_;
};

}  // namespace

void Complex::fill(const ConflictZone& zone, const Reservation& reserved, std::uint64_t* old_ids) {
  // The zone is star-shaped from its point (it is the union of the cells whose power spheres hold it), so
  // each boundary facet and the point make a new cell: the zone cell with the point in place of the vertex
  // opposite the facet, which keeps the cell's orientation (as CGAL's create_star_3 makes it). Two new
  // cells are neighbours across the triangle of the point and a boundary edge, the edge their facets share.
  // The zone cells are rewritten as new cells, so what is read of them is read first.
  struct Side {
    std::array<Vertex, 4> vertices;
    Cell outside;
    int facet, mirror;
  };
  thread_local std::vector<Side> sides;
  sides.clear();
  for (const auto& [c, j, mirror] : zone.boundary) sides.push_back({{c->vertex(0), c->vertex(1), c->vertex(2), c->vertex(3)}, c->neighbor(j), j, mirror});
  for (std::size_t k = 0; k < zone.cells.size(); ++k) old_ids[k] = zone.cells[k]->info().id;
  thread_local EdgeTable edges;
  edges.reset(3 * sides.size() / 2);
  const Vertex v = reserved.vertex;
  for (std::size_t m = 0; m < sides.size(); ++m) {
    const Side& side = sides[m];
    const int j = side.facet;
    const Cell n = reserved.cells[m];
    n->info() = CellInfo();
    n->info().id = reserved.first_id + m;
    n->set_vertices(side.vertices[0], side.vertices[1], side.vertices[2], side.vertices[3]);
    n->set_vertex(j, v);
    n->set_neighbor(j, side.outside);
    side.outside->set_neighbor(side.mirror, n);
    for (int i = 0; i < 4; ++i) {
      if (i == j) continue;
      // Facet i of n: the point and the boundary facet's edge without vertex i.
      int e[2], k = 0;
      for (int t = 0; t < 4; ++t)
        if (t != i && t != j) e[k++] = t;
      edges.join(side.vertices[e[0]], side.vertices[e[1]], n, i);
    }
  }
  v->set_cell(reserved.cells[0]);
}

void Complex::finish(const ConflictZone& zone, const Reservation& reserved, const std::uint64_t* old_ids) {
  // A boundary vertex may point at a zone cell; it is in a new cell of every zone it is on, and the last
  // one written (in the batch's order) is where it points.
  for (std::size_t m = 0; m < zone.boundary.size(); ++m) {
    const Cell n = reserved.cells[m];
    const int j = zone.boundary[m].facet;
    for (int k = 0; k < 4; ++k)
      if (k != j) n->vertex(k)->set_cell(n);
  }
  for (std::size_t k = 0; k < zone.cells.size(); ++k) retire(old_ids[k]);
  if (zone.cells.size() > zone.boundary.size())
    rt_.tds().delete_cells(zone.cells.begin() + static_cast<std::ptrdiff_t>(zone.boundary.size()), zone.cells.end());
}

namespace {

constexpr std::size_t kCellHeadroom = 8192;

}  // namespace

bool Complex::cells_running_low() const {
  const auto& cells = rt_.tds().cells();
  return cells.capacity() - cells.size() < kCellHeadroom;
}

void Complex::grow_cells() {
  auto& cells = rt_.tds().cells();
  cells.reserve(cells.capacity() + 1);
}

void Complex::born_geometry(Cell c, std::optional<Label> inherited) {
  CellInfo& info = c->info();
  info.label = 0;
  if (rt_.is_infinite(c)) return;
  info.circumcenter = cell_center(*this, c);
  info.label = inherited ? *inherited : oracle_.subdomain_at(info.circumcenter);
}

void Complex::born(Cell c, std::optional<Label> inherited) {
  c->info().id = next_id_++;
  born_geometry(c, inherited);
}

bool Complex::facet_ball(Cell c, int i, std::vector<Crossing>& crossings, FacetBall& ball) const {
  const Cell n = c->neighbor(i);
  if (rt_.is_infinite(c) || rt_.is_infinite(n)) return false;
  // The dual edge in a fixed direction (lexicographic order of its ends), so that the oracle's answer,
  // exact only up to rounding, does not depend on which of the two cells asks.
  Vec3 from = c->info().circumcenter, to = n->info().circumcenter;
  if (std::tie(to.x, to.y, to.z) < std::tie(from.x, from.y, from.z)) std::swap(from, to);
  crossings.clear();
  oracle_.crossings(from, to, crossings);
  const Vec3 v0 = position(c->vertex((i + 1) & 3));
  bool restricted = false;
  for (const Crossing& x : crossings) {
    const double r = norm(x.point - v0);
    if (!restricted || r > ball.radius) ball = {x.point, r, std::min(x.before, x.after), std::max(x.before, x.after)};
    restricted = true;
  }
  return restricted;
}

void Complex::compute_facet_ball(Cell c, int i, Scratch& scratch) {
  FacetBall ball;
  set_facet_ball(c, i, facet_ball(c, i, scratch.crossings, ball) ? &ball : nullptr);
}

bool Complex::all_on_surface(Cell c) {
  for (int k = 0; k < 4; ++k)
    if (!c->vertex(k)->info().on_surface) return false;
  return true;
}

bool Complex::all_on_surface(Cell c, int facet) {
  for (int k = 1; k < 4; ++k)
    if (!c->vertex((facet + k) & 3)->info().on_surface) return false;
  return true;
}

std::vector<Cell> Complex::finite_cells() const {
  std::vector<Cell> cells;
  cells.reserve(rt_.tds().number_of_cells());
  for (auto c = rt_.finite_cells_begin(); c != rt_.finite_cells_end(); ++c) cells.push_back(c);
  return cells;
}

TetMesh Complex::to_mesh() const {
  // CGAL's cells are positive in the grid frame (exact predicates); a reflecting grid-to-world map turns
  // all of them inside out. Decided once from the map, not per tet in rounded world coordinates, where a
  // near-flat sliver's sign is noise. The flip swaps local vertices 2 and 3.
  const Vec3 o = oracle_.grid_to_world({0, 0, 0});
  const bool flip = orientation(o, oracle_.grid_to_world({1, 0, 0}), oracle_.grid_to_world({0, 1, 0}), oracle_.grid_to_world({0, 0, 1})) < 0;
  constexpr int kFlipped[4] = {0, 1, 3, 2};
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
        mesh.points.push_back(oracle_.grid_to_world(position(v)));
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

std::string Complex::problem() const {
  if (!rt_.is_valid()) return "the triangulation is not a valid regular triangulation";
  std::set<std::uint64_t> ids, indices;
  for (auto v = rt_.finite_vertices_begin(); v != rt_.finite_vertices_end(); ++v)
    if (v->info().index == 0 || v->info().index >= next_vertex_index_ || !indices.insert(v->info().index).second)
      return "vertex index " + std::to_string(v->info().index) + " is unset or used twice";
  for (auto c = rt_.all_cells_begin(); c != rt_.all_cells_end(); ++c) {
    const CellInfo& info = c->info();
    if (info.id >= next_id_ || (info.id != 0 && !ids.insert(info.id).second)) return "cell id " + std::to_string(info.id) + " is used twice";
    if (rt_.is_infinite(c)) {
      if (info.label != 0) return "an infinite cell has label " + std::to_string(info.label);
      continue;
    }
    if (info.id == 0) return "a finite cell was never born";
    if (!(info.circumcenter == cell_center(*this, c))) return "cell " + std::to_string(info.id) + " has a stale orthocentre";
    for (int i = 0; i < 4; ++i) {
      const Cell n = c->neighbor(i);
      const FacetBall* mine = info.facets.get(i);
      const FacetBall* theirs = rt_.is_infinite(n) ? nullptr : n->info().facets.get(n->index(c));
      if (mine && theirs && !(mine->center == theirs->center && mine->radius == theirs->radius))
        return "cell " + std::to_string(info.id) + " and its neighbour hold different balls for their common facet";
    }
  }
  return {};
}

}  // namespace volmesh::mesher

namespace volmesh {

MeshComplex::MeshComplex(std::unique_ptr<mesher::Complex> impl) : impl_(std::move(impl)) {}
MeshComplex::MeshComplex(MeshComplex&&) noexcept = default;
MeshComplex& MeshComplex::operator=(MeshComplex&&) noexcept = default;
MeshComplex::~MeshComplex() = default;

TetMesh MeshComplex::to_mesh() const { return impl_->to_mesh(); }

std::int64_t MeshComplex::vertices() const { return static_cast<std::int64_t>(impl_->triangulation().number_of_vertices()); }

bool MeshComplex::is_valid(std::string* problem) const {
  std::string found = impl_->problem();
  if (problem) *problem = found;
  return found.empty();
}

}  // namespace volmesh
