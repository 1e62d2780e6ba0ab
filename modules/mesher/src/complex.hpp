// The mesh complex: the regular triangulation of the sample with, per cell, a never-reused id, the
// orthocentre, the subdomain label and the surface balls of its restricted facets. Every stage acts on it:
// the refinement levels insert through insert(), pumping replaces stars, to_mesh() reads the result.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cgal_types.hpp"
#include "volmesh/mesh/tet_mesh.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh::mesher {

// A set of cells, each with a flag: open addressing on cell addresses, for searches that must not write
// to the cells (several threads search at once); one per thread, kept warm in its cache between searches,
// emptied through the list of used slots.
class CellTable {
 public:
  void clear() {
    for (const std::size_t u : used_) table_[u].first = nullptr;
    used_.clear();
  }
  // c's flag: known (the pair's second false) or given by `test` and remembered (second true).
  template <typename Test>
  std::pair<bool, bool> get(Cell c, Test test) {
    if (4 * (used_.size() + 1) > 3 * table_.size()) grow();
    const std::size_t h = slot(&*c);
    if (table_[h].first) return {table_[h].second, false};
    const bool flag = test();
    table_[h] = {&*c, flag};
    used_.push_back(h);
    return {flag, true};
  }
  // Adds c (flag true); false if it was there.
  bool insert(Cell c) { return get(c, [] { return true; }).second; }
  bool contains(Cell c) const { return table_[slot(&*c)].first != nullptr; }

 private:
  std::size_t slot(const void* key) const {
    // Fibonacci hashing: the top bits of the address times 2^64 / golden ratio.
    std::size_t h = static_cast<std::size_t>(reinterpret_cast<std::uintptr_t>(key) * 0x9E3779B97F4A7C15ull >> (64 - bits_));
    while (table_[h].first && table_[h].first != key) h = (h + 1) & (table_.size() - 1);
    return h;
  }
  void grow() {
    std::vector<std::pair<const void*, bool>> old(std::size_t{2} << bits_, {nullptr, false});
    old.swap(table_);
    ++bits_;
    used_.clear();
    for (const auto& e : old)
      if (e.first) {
        const std::size_t h = slot(e.first);
        table_[h] = e;
        used_.push_back(h);
      }
  }

  int bits_ = 8;
  std::vector<std::pair<const void*, bool>> table_ = std::vector<std::pair<const void*, bool>>(std::size_t{1} << 8, {nullptr, false});
  std::vector<std::size_t> used_;
};

// The cells incident to v (finite or not), found through `seen` without writing to the triangulation
// (CGAL's incident_cells marks the cells it visits), in a fixed order: breadth first from v->cell().
void incident_cells(Vertex v, CellTable& seen, std::vector<Cell>& out);

// A facet on a conflict zone's boundary: facet `facet` of the zone cell `cell`, which is facet `mirror` of
// the cell across it, outside the zone.
struct ZoneFacet {
  Cell cell;
  int facet;
  int mirror;
};

// The conflict zone of a point (zero weight): the cells whose power sphere holds it, and the facets on the
// zone's boundary. Found without writing to the triangulation, so several threads can find zones at once
// (Complex::find_zone).
struct ConflictZone {
  Vec3 point;
  bool coincident = false;
  std::vector<Cell> cells;
  std::vector<ZoneFacet> boundary;
};

// The ids of the cells insert_in_zone() removed, one bit each: the refinement queues' entries are
// mostly of removed cells (9 in 10 on skull-S), and this tells them apart without reading the cell.
class RetiredIds {
 public:
  void retire(std::uint64_t id) {
    if (id / 64 >= bits_.size()) bits_.resize(std::max<std::size_t>(2 * bits_.size(), id / 64 + 1));
    bits_[id / 64] |= std::uint64_t{1} << (id % 64);
  }
  bool retired(std::uint64_t id) const { return id / 64 < bits_.size() && (bits_[id / 64] >> (id % 64) & 1); }

 private:
  std::vector<std::uint64_t> bits_;
};

// The buffers and the locate hint of the refiner's one-point insertions (Complex::insert: the initial
// sample and the guards' points; the batches have their own), kept between insertions so they are not
// reallocated.
struct Scratch {
  Cell hint;                         // where the next point location starts
  std::vector<Crossing> crossings;   // of a dual Voronoi edge with the boundary
  ConflictZone zone;                 // of the last insertion
  std::vector<Cell> new_cells;       // the cells of the last insertion, born
  std::uint64_t first_new_id = 0;    // the id of the first of them
};

class Complex {
 public:
  // Points closer than `coincidence_mm` to a vertex of the cell they fall in are that vertex (insert()).
  Complex(const Oracle& oracle, double coincidence_mm) : oracle_(oracle), coincidence_mm_(coincidence_mm) {}
  Complex(const Complex&) = delete;
  Complex& operator=(const Complex&) = delete;

  const Oracle& oracle() const { return oracle_; }
  Rt& triangulation() { return rt_; }
  const Rt& triangulation() const { return rt_; }

  // The 8 corners of a box well beyond the domain, so every facet near the domain has two finite cells
  // (its Voronoi edge is a segment); their own cells are outside every subdomain.
  void insert_far_corners();

  // A point of the initial sample or of a given point set, inserted as is; the cells are born afterwards,
  // all at once (born()).
  void insert_sample(Vec3 p, bool on_surface, Scratch& scratch);

  // Inserts p during refinement. False if p is a vertex already, or nearly: near a singular point of the
  // boundary (the tanglecube's interpolant at 128^3 has one) the dual edges of near-degenerate cells are
  // rounded far enough that their crossing is a vertex already there, to 1e-14 mm, and inserting it made
  // flat tets; so a point within coincidence_mm of its nearest vertex is not inserted. Else
  // true, with the new cells born in scratch.new_cells (the caller computes their facets' balls).
  bool insert(Vec3 p, bool on_surface, Cell hint, Scratch& scratch);

  // A new cell: a fresh id and its orthocentre; its label is that of the subdomain containing the
  // orthocentre (D|O(P)), or `inherited` (pumping: the label of the cell it replaces, which keeps the
  // boundary). Infinite cells get an id too, so a recycled slot cannot pass for the cell queued before.
  void born(Cell c, std::optional<Label> inherited = std::nullopt);

  // The cell containing p (an infinite one outside the hull), starting the walk at `hint`.
  Cell locate(Vec3 p, Cell hint) const { return rt_.locate(WeightedPoint(point(p), 0), hint); }

  // The conflict zone of p, from `start`, a cell in conflict with p (or its neighbour `start->neighbor(i)`
  // for i >= 0 when start is not). False if neither is in conflict. zone.coincident: p lies within
  // coincidence_mm of a vertex of the zone (its nearest vertex is one), so it is not to be inserted
  // (insert() refuses such points too). Only reads the triangulation: safe from several threads at once
  // while nothing changes it.
  bool find_zone(Vec3 p, Cell start, int i, ConflictZone& zone) const;
  // The surface ball of facet (c, i), as compute_facet_ball() finds it, without storing it; false if the
  // facet is not restricted. Safe from several threads at once.
  bool facet_ball(Cell c, int i, std::vector<Crossing>& crossings, FacetBall& ball) const;
  // Stores facet (c, i)'s ball (nullptr: not restricted) on both sides of the facet.
  void set_facet_ball(Cell c, int i, const FacetBall* ball) {
    c->info().facets.set(i, ball);
    const Cell n = c->neighbor(i);
    if (!rt_.is_infinite(n)) n->info().facets.set(n->index(c), ball);
  }
  // Inserts zone.point into its zone, found on the current triangulation (or on an earlier one, if no
  // insertion since touched the zone or a cell next to it: then it is still the point's zone); the new
  // cells get fresh ids but no orthocentre or label yet (born_geometry()). Appends them to new_cells.
  Vertex insert_in_zone(const ConflictZone& zone, bool on_surface, std::vector<Cell>& new_cells);
  // The same in three steps, so that the insertions of a batch fill their zones on several threads. The
  // new cells, one per boundary facet, are the zone's own cells (as many as there are, with new ids) and
  // fresh ones for the rest: an insertion makes about 6 cells more than it removes, so most need no
  // allocation.
  //  - reserve(): the point's vertex, the fresh cells and the new cells' ids, appended to new_cells in the
  //    order of zone.boundary (sequential: CGAL's containers are not thread-safe);
  //  - fill(): the new cells' vertices, neighbours and ids, the outside cells' links to them, the zone
  //    cells' old ids into `old_ids`. Safe from several threads at once for zones of which none has a cell
  //    in or next to another's (then two zones share no cell and no facet: the writes to a cell next to two
  //    of them are to different neighbour slots);
  //  - finish(): the zone's vertices pointed at new cells (a vertex can be on several zones' boundaries),
  //    the old ids retired, the zone cells left over (when it had more than it has boundary facets) freed
  //    (sequential).
  struct Reservation {
    Vertex vertex;
    std::uint64_t first_id;  // of the new cells, in the order of zone.boundary
    const Cell* cells;       // the new cells (into new_cells: set once it stops growing)
  };
  Reservation reserve(const ConflictZone& zone, bool on_surface, std::vector<Cell>& new_cells);
  static void fill(const ConflictZone& zone, const Reservation& reserved, std::uint64_t* old_ids);
  void finish(const ConflictZone& zone, const Reservation& reserved, const std::uint64_t* old_ids);
  // Growing the cell container touches each new page (its free list runs through the new block): a twentieth
  // of the main thread's time in skull-S's refinement on two threads, page faults mostly. So the batches
  // grow it ahead, by one block when fewer than kCellHeadroom free cells are left (cells_running_low(), a
  // fixed rule: the slots cells get, and so the mesh, do not depend on the threads), on a thread of the
  // parallel phase (grow_cells()): safe then, as nothing else creates, frees or iterates over cells.
  bool cells_running_low() const;
  void grow_cells();
  // born() without the id (the insertions above give theirs): the orthocentre and label, cell by cell, safe
  // from several threads at once on different cells.
  void born_geometry(Cell c, std::optional<Label> inherited = std::nullopt);

  // The weighted circumcentre of c's four vertices; not finite for a flat cell.
  Point orthocenter(Cell c) const;

  // The surface ball of facet (c, i): the crossing of its dual Voronoi edge with the boundary that has the
  // largest ball, stored on both sides of the facet (none if the edge crosses nothing).
  void compute_facet_ball(Cell c, int i, Scratch& scratch);

  // A handle taken with `id` still points to that cell. Cells are never freed, only recycled, so a handle
  // always points into the container: in use and with the same id is the same cell (Triangulation::is_cell
  // would search the container's blocks).
  bool alive(Cell c, std::uint64_t id) const { return rt_.tds().cells().is_used(c) && c->info().id == id; }

  // For the refinement's queues, where every removal is through insert_in_zone(): the cell with this id
  // is still in the triangulation (alive() without reading the cell).
  bool current(std::uint64_t id) const { return !retired_.retired(id); }
  // c is a cell in use born before the id `first_new_id` was given.
  bool alive_before(Cell c, std::uint64_t first_new_id) const { return rt_.tds().cells().is_used(c) && c->info().id < first_new_id; }

  bool is_infinite(Cell c) const { return rt_.is_infinite(c); }
  // Visits each facet once over a loop on the finite cells: true from the one of its two cells with the
  // smaller id, or from the finite one.
  bool first_side(Cell c, int i) const {
    const Cell n = c->neighbor(i);
    return rt_.is_infinite(n) || c->info().id < n->info().id;
  }
  Label label_of(Cell c) const { return rt_.is_infinite(c) ? 0 : c->info().label; }
  static bool all_on_surface(Cell c);
  static bool all_on_surface(Cell c, int facet);

  std::uint64_t next_id() const { return next_id_; }
  // Pumping marks the cells of a candidate star with a fresh epoch, so no mark ever needs clearing.
  std::uint32_t next_epoch() { return ++epoch_; }
  std::uint32_t epoch() const { return epoch_; }

  // The finite cells in the container's order, listed for the scans that split them into chunks (the
  // container has no random access).
  std::vector<Cell> finite_cells() const;

  TetMesh to_mesh() const;
  // Empty when the complex is consistent (see MeshComplex::is_valid), else the first problem found.
  std::string problem() const;

 private:
  const Oracle& oracle_;
  double coincidence_mm_;
  Rt rt_;
  std::uint64_t next_id_ = 1, next_vertex_index_ = 1;
  std::uint32_t epoch_ = 0;
  RetiredIds retired_;
  void retire(std::uint64_t id) { retired_.retire(id); }
};

}  // namespace volmesh::mesher
