// The refinement levels, stacked as in the paper's rule order (and CGAL Mesh_3's mesher levels): the
// facet level (rules R1, R2) goes first, the cell level (R3) only when the facet level has nothing to do,
// and R3.2 asks the facet level whether a cell's refinement point would encroach on a surface ball.
// Each level keeps a queue of its bad elements; the refiner (refiner.cpp) drives them.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <queue>
#include <set>
#include <unordered_map>
#include <vector>

#include "complex.hpp"
#include "criteria_eval.hpp"
#include "volmesh/mesher/refine.hpp"

namespace volmesh::mesher {

// A queued bad element: a facet (cell, facet index) or a cell (facet -1), with the id its cell had when
// queued. Larger rank first, then larger priority; ties go to the older cell.
struct QueueEntry {
  int rank;  // facets: 2 for R1, 1 for R2 (every R1 facet before any R2 one); cells: 0
  double priority;
  std::uint64_t id;
  Cell cell;
  int facet;
  bool operator<(const QueueEntry& o) const {
    if (rank != o.rank) return rank < o.rank;
    return priority != o.priority ? priority < o.priority : id > o.id;
  }
};
using BadQueue = std::priority_queue<QueueEntry>;

// The one way a level adds a point: the refiner's insert, which queues what the new cells break at every
// level. False if nothing was inserted (the point coincides with a vertex).
class Inserter {
 public:
  virtual bool insert(Vec3 p, bool on_surface, Cell hint) = 0;

 protected:
  ~Inserter() = default;
};

// Rules R1 and R2 on the restricted facets D|dO(P), and the surface balls R3.2 looks up.
class FacetLevel {
 public:
  FacetLevel(Complex& complex, const RefineCriteria& criteria) : complex_(complex), criteria_(criteria) {}

  // Computes the balls of c's facets, except those shared with a cell born in the same insertion before c
  // (id in [first_new_id, c's id): already computed from that side), and queues those breaking R1 or R2.
  void enqueue(Cell c, std::uint64_t first_new_id, Scratch& scratch);
  // Pops until a live bad facet's ball centre is inserted (true) or the queue is empty (false).
  bool refine_one(Inserter& inserter, RefineStats& stats);
  FacetVerdict judge(Cell c, int i, MinSize min_size) const;

  // Rule R3.2: the largest surface ball containing p among the facets of the cells in conflict with p
  // (a ball that contains p lies in its facet's Delaunay balls, so its facet belongs to the conflict zone).
  std::optional<FacetBall> encroached_ball(Vec3 p, Cell start, Scratch& scratch) const;

  // Queues every restricted facet of these labels that breaks a criterion (after the criteria changed).
  void requeue(const std::set<Label>& labels);

  std::size_t queued() const { return queue_.size(); }
  std::uint64_t popped() const { return popped_; }
  void clear() { queue_ = {}; }

 private:
  void push(Cell c, int i, const FacetVerdict& verdict) { queue_.push({verdict.rule == FacetRule::R1 ? 2 : 1, verdict.excess, c->info().id, c, i}); }

  Complex& complex_;
  const RefineCriteria& criteria_;
  BadQueue queue_;
  std::uint64_t popped_ = 0;
};

// Rule R3 on the cells of D|O(P) (R3.2 through the facet level), and the boundary slivers.
class CellLevel {
 public:
  CellLevel(Complex& complex, const RefineCriteria& criteria, const FacetLevel& facets) : complex_(complex), criteria_(criteria), facets_(facets) {}

  void enqueue(Cell c);
  // Pops until a live bad cell is refined (true) or the queue is empty (false).
  bool refine_one(Inserter& inserter, Scratch& scratch, RefineStats& stats);
  CellVerdict judge(Cell c, MinSize min_size) const;

  std::size_t queued() const { return queue_.size(); }
  std::uint64_t popped() const { return popped_; }
  void clear() { queue_ = {}; }

 private:
  Complex& complex_;
  const RefineCriteria& criteria_;
  const FacetLevel& facets_;
  BadQueue queue_;
  std::uint64_t popped_ = 0;
};

// Where a label's surface is pinched, the centre of the largest surface ball around each pinched vertex or
// edge end, in a fixed order, each once: the points the manifold repair inserts. Empty when every label's
// surface is a manifold, or the balls left there are under the minimum size.
std::vector<Vec3> manifold_repair_points(const Complex& complex, const RefineCriteria& criteria);

// The junction curves, where three labels or more meet (the triple lines of an atlas, the rim where two
// tissues meet the background): the restricted facets give them as the edges of facets of three label
// pairs or more. Each such edge whose midpoint lies farther than `distance_mm` from the true curve gets
// the point of the curve found near its midpoint (through the oracle), and so does each of its ends that
// is that far. `edges` junction edges were examined, `far` of them were that far (the points are theirs,
// in a fixed order, each once), `unlocated` of them had no curve point found near one of the three.
struct JunctionScan {
  std::vector<Vec3> points;
  std::int64_t edges = 0, far = 0, unlocated = 0;
};
JunctionScan junction_points(const Complex& complex, double distance_mm);

// Whether a small component of a label is in the mesh: one of its grid points lies in a cell of its label.
bool component_present(const Complex& complex, const LabelComponent& component, Cell& hint);

// Surface points of a component missing from the mesh: from up to 8 of its grid points, the first crossing
// of the boundary along each of 14 directions (the 6 axes and the 8 diagonals), within 1.5 grid spacings.
// Their Delaunay cells have circumcentres inside the component, so refinement takes it from there.
// `extent_mm`: the farthest of them from the grid point it was found from, `nearest_mm` the nearest
// (half the thickness of a neck around that point). Rays::All adds the 12
// directions of a cube's edges (26 in all): for a neck, where the first 14 can be in the mesh already.
enum class Rays { AxesAndDiagonals, All };
struct ComponentSurface {
  std::vector<Vec3> points;
  double extent_mm = 0;
  double nearest_mm = std::numeric_limits<double>::infinity();
};
ComponentSurface component_surface(const Oracle& oracle, const LabelComponent& component, Rays rays = Rays::AxesAndDiagonals);

// The components of each label in the mesh: the cells of D|O(P) of one label, joined across their facets
// (as the mesh check counts them). The component number of each cell only for the labels `numbered`: the
// count alone is a flood fill over epoch marks, where a map entry per cell took 0.6 s on skull-S.
struct MeshComponents {
  std::map<Label, std::int64_t> count;
  std::unordered_map<const void*, std::uint32_t> of_cell;  // the component number of each cell of those labels
};
MeshComponents mesh_components(Complex& complex, const std::set<Label>& numbered = {});

// Where an image component lies in two components of the mesh or more, the grid points of each neck
// between them: a face-connected group of its points that the mesh does not give its label (their cells
// have another one) where the nearest pieces through it meet, or the midpoint of two face-adjacent points
// in different mesh components. Empty when the mesh keeps the component in one piece.
std::vector<LabelComponent> split_necks(const Complex& complex, const MeshComponents& mesh, const LabelComponent& component, Cell& hint);

// The volume of each label's cells of D|O(P), mm3.
std::map<Label, double> label_volumes(const Complex& complex);

}  // namespace volmesh::mesher
