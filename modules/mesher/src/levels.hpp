// The refinement levels, stacked as in the paper's rule order (and CGAL Mesh_3's mesher levels): the
// facet level (rules R1, R2) goes first, the cell level (R3) only when the facet level has nothing to do,
// and R3.2 looks up the surface balls of the facets around a cell's refinement point. Each level keeps a
// queue of its bad elements; the refiner (refiner.cpp) takes them in batches and drives the insertions.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <unordered_map>
#include <vector>

#include "complex.hpp"
#include "criteria_eval.hpp"
#include "volmesh/mesher/refine.hpp"

namespace volmesh::mesher {

// A queued bad element: a facet (cell, facet index) or a cell (facet -1), with the id its cell had when
// queued.
struct QueueEntry {
  int rank;  // facets: 2 for R1, 1 for R2 (every R1 facet before any R2 one); cells: 0
  double priority;
  std::uint64_t id;
  Cell cell;
  int facet;
};

// The bad elements, larger rank first, then larger priority; ties go to the older cell. A heap, purged of
// the entries of cells gone since whenever it has doubled since the last purge: 9 in 10 of the entries
// queued on skull-S were of cells removed before their turn (1.7 million of 1.9 million), and popping them
// one by one from a heap of a million entries cost a dozen cache misses each. (A queue by classes of
// priority, in a fixed shuffled order within a class, was cheaper still but unstable: on the liver without
// a minimum size the manifold repair then never converged, where the exact order takes 4 rounds.)
class BadQueue {
 public:
  // The complex whose cells the entries name (Complex::current tells the removed ones).
  explicit BadQueue(const Complex& complex) : complex_(complex) {}

  void push(const QueueEntry& e) {
    heap_.push_back(e);
    std::push_heap(heap_.begin(), heap_.end(), later);
    if (heap_.size() <= 2 * purged_size_ + 4096) return;
    heap_.erase(std::remove_if(heap_.begin(), heap_.end(), [&](const QueueEntry& q) { return !complex_.current(q.id); }), heap_.end());
    std::make_heap(heap_.begin(), heap_.end(), later);
    purged_size_ = heap_.size();
  }
  bool empty() const { return heap_.empty(); }
  std::size_t size() const { return heap_.size(); }
  // The first element; the queue must not be empty.
  QueueEntry pop() {
    std::pop_heap(heap_.begin(), heap_.end(), later);
    const QueueEntry e = heap_.back();
    heap_.pop_back();
    return e;
  }

 private:
  static bool later(const QueueEntry& a, const QueueEntry& b) {
    if (a.rank != b.rank) return a.rank < b.rank;
    return a.priority != b.priority ? a.priority < b.priority : a.id > b.id;
  }
  const Complex& complex_;
  std::vector<QueueEntry> heap_;
  std::size_t purged_size_ = 0;
};

// Deferred: its zone touched an earlier insertion's in the batch; it goes back to its queue.
enum class Insertion { None, Deferred, R1, R2, R31, R32, BoundarySliver31, BoundarySliver32 };

// An element of a refinement batch (refiner.cpp): taken from a level's queue, then planned by the level
// (its refinement point and that point's conflict zone, found on the triangulation as the batch began).
struct Candidate {
  QueueEntry entry;
  bool sliver = false;  // a cell judged a boundary sliver when taken
  Insertion insertion = Insertion::None;  // None: nothing to insert (the point is a vertex already)
  bool on_surface = false;
  bool requeue = false;  // Rule R3.2: the cell is still to refine if the insertion leaves it alive
  ConflictZone zone;     // of the point to insert
  ConflictZone spare;    // R3: the circumcentre's zone, while a surface ball's centre is tried
};

// The balls and verdicts of a new cell's facets (those it is the one to compute, FacetLevel::compute) and
// the cell's own verdict, found in parallel and applied in a fixed order.
struct NewCellWork {
  std::array<FacetBall, 4> ball;
  std::array<FacetVerdict, 4> verdict;
  std::uint8_t computed = 0, restricted = 0, outside = 0;  // bit i: facet i (outside: shared with an older cell)
  CellVerdict cell;
};

// Rules R1 and R2 on the restricted facets D|dO(P), and the surface balls R3.2 looks up.
class FacetLevel {
 public:
  FacetLevel(Complex& complex, const RefineCriteria& criteria) : complex_(complex), criteria_(criteria), queue_(complex) {}

  // Computes the balls of c's facets, except those shared with a cell born in the same insertion before c
  // (id in [first_new_id, c's id): already computed from that side), and queues those breaking R1 or R2.
  void enqueue(Cell c, std::uint64_t first_new_id, Scratch& scratch);
  FacetVerdict judge(Cell c, int i, MinSize min_size) const;

  // Queues every restricted facet of these labels that breaks a criterion (after the criteria changed).
  void requeue(const std::set<Label>& labels);

  // Batches (refiner.cpp). take(): pops up to n live bad facets into batch[0..), returns how many (each
  // facet once). plan(): its ball centre and that point's zone (read-only; parallel). compute(): the balls
  // and verdicts of a new cell's facets but those shared with a new cell of a smaller id >= first_new_id
  // (parallel: it stores them on the sides that are this insertion's cells); apply() stores them on the
  // older cells' sides and queues the bad ones (in id order).
  std::size_t take(std::size_t n, std::vector<Candidate>& batch);
  void plan(Candidate& c) const;
  void compute(Cell c, std::uint64_t first_new_id, std::vector<Crossing>& crossings, NewCellWork& work) const;
  void apply(Cell c, const NewCellWork& work);
  void push(const QueueEntry& e) { queue_.push(e); }

  std::size_t queued() const { return queue_.size(); }
  std::uint64_t popped() const { return popped_; }

 private:
  void push(Cell c, int i, const FacetVerdict& verdict) { push({verdict.rule == FacetRule::R1 ? 2 : 1, verdict.excess, c->info().id, c, i}); }

  Complex& complex_;
  const RefineCriteria& criteria_;
  BadQueue queue_;
  std::uint64_t popped_ = 0;
};

// Rule R3 on the cells of D|O(P) (R3.2 through the facet level), and the boundary slivers.
class CellLevel {
 public:
  CellLevel(Complex& complex, const RefineCriteria& criteria) : complex_(complex), criteria_(criteria), queue_(complex) {}

  void enqueue(Cell c);
  // Batches, as FacetLevel's: plan() applies Rule R3.2 (a surface ball holding the circumcentre gives its
  // centre instead) then R3.1 (the circumcentre).
  std::size_t take(std::size_t n, std::vector<Candidate>& batch);
  void plan(Candidate& c) const;
  void push(const QueueEntry& e) { queue_.push(e); }
  void push(Cell c, const CellVerdict& verdict) {
    if (verdict.rule != CellRule::None) push({0, verdict.excess, c->info().id, c, -1});
  }
  CellVerdict judge(Cell c, MinSize min_size) const;

  std::size_t queued() const { return queue_.size(); }
  std::uint64_t popped() const { return popped_; }

 private:
  Complex& complex_;
  const RefineCriteria& criteria_;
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
