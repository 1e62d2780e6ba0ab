// One vertex's candidate weights in sliver pumping (section 6.2): the stars its weight can give it, and
// which of them is best.
#pragma once

#include <vector>

#include "boundary_guard.hpp"
#include "complex.hpp"
#include "volmesh/mesher/pump.hpp"

namespace volmesh::mesher {

// A candidate move: give v this weight, which replaces `region` by the cones from v over its boundary.
struct PumpMove {
  Vertex v;
  double weight = 0, new_min = -1;  // new_min: the worst quality of the new labelled cells
  std::vector<Cell> region;
};

// The buffers of one vertex's evaluation (StarPumper::best_move_for): one per thread.
struct PumpScratch {
  CellTable seen, in_region;
  std::vector<Cell> star, region;
  std::vector<std::pair<double, Cell>> frontier;  // a heap, smallest critical weight first
  BoundaryGuard guard;
  double region_min = 0;  // the worst quality of the region's labelled cells
};

class StarPumper {
 public:
  StarPumper(const Complex& complex, const PumpCriteria& criteria) : complex_(complex), criteria_(criteria) {}

  // The quality pumping raises (PumpCriteria::quality).
  double quality(Cell c) const;
  // Raising v's weight from its current value grows its star: a cell outside joins when the weight passes
  // its critical weight and it touches the star. Between two such events the star is fixed, so each
  // interval is tried once (at its middle), up to the bound (weight_bound * N(v))^2 and at most
  // max_events times. `best` becomes the move that improves v's star the most, if it beats `best`. Reads
  // the triangulation only: safe from several threads at once, each with its own scratch.
  void best_move_for(Vertex v, PumpMove& best, PumpScratch& scratch) const;

 private:
  double quality(const Point& a, const Point& b, const Point& c, const Point& d) const;
  // The worst quality of the new labelled cells if `region` (the cells of scratch.in_region) became v's
  // star, each new cell taking the label of the region cell it is built on, when that beats both the
  // region's worst (scratch.region_min) and `beat`. -1 if it does not, or if the move is not allowed: a
  // new cell not positively oriented, the region reaching an infinite cell, or the boundary/interface
  // triangles not exactly the same as before. The boundary guard, which sorts the region's edges, runs
  // last and only for a move that would be taken: run on every candidate it was a quarter of pumping's
  // time on skull-S (perf).
  double evaluate_star(Vertex v, PumpScratch& scratch, double beat) const;
  // The power of point p against cell c's orthosphere: p (with weight w) conflicts with c when w exceeds it.
  double critical_weight(const Point& p, Cell c) const;

  const Complex& complex_;
  const PumpCriteria& criteria_;
};

// Makes the move: replaces the region by the cones from v over its boundary and gives v its new weight;
// the new cells take the labels of the region cells they are built on.
void apply_move(Complex& complex, const PumpMove& move);

}  // namespace volmesh::mesher
