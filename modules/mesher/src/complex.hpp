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

// The buffers and the locate hint one refinement step uses: kept between steps so they are not
// reallocated, and one per thread in a parallel mode.
struct Scratch {
  Cell hint;                         // where the next point location starts
  std::vector<Crossing> crossings;   // of a dual Voronoi edge with the boundary
  std::vector<Cell> conflicts;       // the conflict zone of a candidate point (Rule R3.2)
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
  // flat tets; so a point within coincidence_mm of a vertex of the cell it falls in is not inserted. Else
  // true, with the new cells born in scratch.new_cells (the caller computes their facets' balls).
  bool insert(Vec3 p, bool on_surface, Cell hint, Scratch& scratch);

  // A new cell: a fresh id and its orthocentre; its label is that of the subdomain containing the
  // orthocentre (D|O(P)), or `inherited` (pumping: the label of the cell it replaces, which keeps the
  // boundary). Infinite cells get an id too, so a recycled slot cannot pass for the cell queued before.
  void born(Cell c, std::optional<Label> inherited = std::nullopt);

  // The cell containing p (an infinite one outside the hull), starting the walk at `hint`.
  Cell locate(Vec3 p, Cell hint) const { return rt_.locate(WeightedPoint(point(p), 0), hint); }

  // The weighted circumcentre of c's four vertices; not finite for a flat cell.
  Point orthocenter(Cell c) const;

  // The surface ball of facet (c, i): the crossing of its dual Voronoi edge with the boundary that has the
  // largest ball, stored on both sides of the facet (none if the edge crosses nothing).
  void compute_facet_ball(Cell c, int i, Scratch& scratch);

  // A handle taken with `id` still points to that cell. Cells are never freed, only recycled, so a handle
  // always points into the container: in use and with the same id is the same cell (Triangulation::is_cell
  // would search the container's blocks).
  bool alive(Cell c, std::uint64_t id) const { return rt_.tds().cells().is_used(c) && c->info().id == id; }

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

  TetMesh to_mesh() const;
  // Empty when the complex is consistent (see MeshComplex::is_valid), else the first problem found.
  std::string problem() const;

 private:
  const Oracle& oracle_;
  double coincidence_mm_;
  Rt rt_;
  std::uint64_t next_id_ = 1, next_vertex_index_ = 1;
  std::uint32_t epoch_ = 0;
};

}  // namespace volmesh::mesher
