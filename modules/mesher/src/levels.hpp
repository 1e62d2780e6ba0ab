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
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <unordered_map>
#include <vector>

#include "complex.hpp"
#include "criteria_eval.hpp"
#include "volmesh/core/parallel.hpp"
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

// The bad elements, larger rank first, then larger priority; ties go to the older cell, then to the smaller
// facet index: a total order, so the pops do not depend on how the queue is laid out.
//
// 9 in 10 of the entries queued on skull-S were of cells removed before their turn (1.7 million of 1.9
// million), and a heap of all entries made each pop walk down through levels out of cache: the binary heap
// of 40-byte entries was a tenth of the refinement's time, mostly waiting on memory (perf annotate). So the
// entries go into buckets by priority (its binade and 4 bits of mantissa, per rank: a bucket's entries all
// come before a lower bucket's), appended unsorted; only the highest non-empty bucket is a heap (4-ary), made
// when it is first popped, after dropping its dead entries. The pops stay in the exact order. The whole
// queue is purged of dead entries whenever it has doubled since the last purge, which bounds its memory.
// (A queue by classes of priority, in a fixed shuffled order within a class, was cheaper still but
// unstable: on the liver without a minimum size the manifold repair then never converged, where the exact
// order takes 4 rounds.)
struct Candidate;

class BadQueue {
 public:
  // The complex whose cells the entries name (Complex::current tells the removed ones).
  explicit BadQueue(const Complex& complex) : complex_(complex), buckets_(kBuckets) {}

  void push(const QueueEntry& e) {
    const std::size_t b = bucket_of(e.rank, e.priority);
    Bucket& bucket = buckets_[b];
    bucket.slots.push_back({e.priority, e.id << 3 | static_cast<std::uint64_t>(e.facet + 1), e.cell});
    if (bucket.heap) sift_up(bucket.slots, bucket.slots.size() - 1);
    set_occupied(b, true);
    if (++size_ > 2 * purged_size_ + 4096) purge();
  }
  bool empty() const { return size_ == 0; }
  std::size_t size() const { return size_; }
  std::uint64_t popped() const { return popped_; }
  // Pops up to n live entries into batch[0..), each element once, and returns how many: accept(entry,
  // candidate) judges a live entry, fills its candidate and returns true if it is still to refine.
  template <class Accept>
  std::size_t take(std::size_t n, std::vector<Candidate>& batch, Accept&& accept);
  // The first element, or nothing if the queue is empty: the entries left may all turn out to be dead.
  std::optional<QueueEntry> pop() {
    while (size_ > 0) {
      const std::size_t b = highest_occupied();
      Bucket& bucket = buckets_[b];
      if (!bucket.heap) {
        size_ -= drop_dead(bucket.slots);
        make_heap(bucket.slots);
        bucket.heap = true;
        if (bucket.slots.empty()) {
          set_occupied(b, false);
          continue;
        }
      }
      std::vector<Slot>& heap = bucket.slots;
      const Slot top = heap.front();
      heap.front() = heap.back();
      heap.pop_back();
      if (!heap.empty()) sift_down(heap, 0);
      else set_occupied(b, false);
      --size_;
      ++popped_;
      return QueueEntry{static_cast<int>(b / kPerRank), top.priority, top.key >> 3, top.cell, static_cast<int>(top.key & 7) - 1};
    }
    return std::nullopt;
  }

 private:
  static constexpr std::size_t kRanks = 3, kPerRank = 64 * 16, kBuckets = kRanks * kPerRank;
  static constexpr std::size_t kArity = 4;
  struct Slot {
    double priority;
    std::uint64_t key;  // id << 3 | (facet + 1)
    Cell cell;
  };
  struct Bucket {
    std::vector<Slot> slots;
    bool heap = false;  // slots is a heap (only a bucket that has been the highest)
  };
  // Non-decreasing in (rank, priority): binades 2^-32 to 2^31 (the extremes clamped) split in 16 each.
  static std::size_t bucket_of(int rank, double priority) {
    std::size_t b = 0;
    if (priority > 0) {
      std::uint64_t bits;
      std::memcpy(&bits, &priority, sizeof bits);
      const int binade = static_cast<int>(bits >> 52) - 1023;
      b = binade < -32 ? 0 : binade > 31 ? kPerRank - 1 : static_cast<std::size_t>(binade + 32) << 4 | (bits >> 48 & 15);
    }
    return static_cast<std::size_t>(rank) * kPerRank + b;
  }
  void set_occupied(std::size_t b, bool occupied) {
    const std::uint64_t bit = std::uint64_t{1} << (b % 64);
    occupied_[b / 64] = occupied ? occupied_[b / 64] | bit : occupied_[b / 64] & ~bit;
  }
  // The queue must not be empty.
  std::size_t highest_occupied() const {
    std::size_t w = occupied_.size();
    while (occupied_[--w] == 0) {
    }
    return w * 64 + 63 - static_cast<std::size_t>(__builtin_clzll(occupied_[w]));
  }
  // a goes before b.
  static bool before(const Slot& a, const Slot& b) { return a.priority != b.priority ? a.priority > b.priority : a.key < b.key; }
  static void sift_up(std::vector<Slot>& heap, std::size_t i) {
    const Slot moving = heap[i];
    while (i > 0) {
      const std::size_t parent = (i - 1) / kArity;
      if (!before(moving, heap[parent])) break;
      heap[i] = heap[parent];
      i = parent;
    }
    heap[i] = moving;
  }
  static void sift_down(std::vector<Slot>& heap, std::size_t i) {
    const Slot moving = heap[i];
    const std::size_t n = heap.size();
    while (true) {
      const std::size_t first = kArity * i + 1;
      if (first >= n) break;
      std::size_t best = first;
      for (std::size_t c = first + 1; c < std::min(first + kArity, n); ++c)
        if (before(heap[c], heap[best])) best = c;
      if (!before(heap[best], moving)) break;
      heap[i] = heap[best];
      i = best;
    }
    heap[i] = moving;
  }
  static void make_heap(std::vector<Slot>& slots) {
    for (std::size_t i = slots.size() / kArity + 1; i-- > 0;)
      if (i < slots.size()) sift_down(slots, i);
  }
  // Returns how many were dropped.
  std::size_t drop_dead(std::vector<Slot>& slots) const {
    const std::size_t before = slots.size();
    slots.erase(std::remove_if(slots.begin(), slots.end(), [&](const Slot& q) { return !complex_.current(q.key >> 3); }), slots.end());
    return before - slots.size();
  }
  void purge() {
    size_ = 0;
    for (std::size_t b = 0; b < kBuckets; ++b) {
      Bucket& bucket = buckets_[b];
      if (bucket.slots.empty()) continue;
      drop_dead(bucket.slots);
      bucket.heap = false;  // made again when popped
      if (bucket.slots.empty()) set_occupied(b, false);
      size_ += bucket.slots.size();
    }
    purged_size_ = size_;
  }

  const Complex& complex_;
  std::vector<Bucket> buckets_;
  std::array<std::uint64_t, kBuckets / 64> occupied_{};
  std::size_t size_ = 0, purged_size_ = 0;
  std::uint64_t popped_ = 0;  // entries popped, dead ones included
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

template <class Accept>
std::size_t BadQueue::take(std::size_t n, std::vector<Candidate>& batch, Accept&& accept) {
  std::size_t taken = 0;
  while (taken < n) {
    const std::optional<QueueEntry> e = pop();
    if (!e) break;
    if (!complex_.current(e->id)) continue;
    const auto same = [&](const Candidate& c) { return c.entry.id == e->id && c.entry.facet == e->facet; };
    if (std::any_of(batch.begin(), batch.begin() + static_cast<std::ptrdiff_t>(taken), same)) continue;
    Candidate& c = batch[taken];
    if (!accept(*e, c)) continue;
    c.entry = *e;
    c.requeue = false;
    ++taken;
  }
  return taken;
}

// The balls and verdicts of a new cell's facets (those it is the one to compute, FacetLevel::compute) and
// the cell's own verdict, found in parallel and applied in a fixed order.
struct NewCellWork {
  std::array<FacetBall, 4> ball;
  std::array<FacetVerdict, 4> verdict;
  std::uint8_t computed = 0, restricted = 0, outside = 0;  // bit i: facet i (outside: shared with an older cell next to two zones)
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
  // (parallel: it stores them on the sides that are this insertion's cells, and on an older cell's side
  // unless that cell is in `shared`, next to another insertion's zone too); apply() stores them on the
  // older shared cells' sides and queues the bad ones (in id order).
  std::size_t take(std::size_t n, std::vector<Candidate>& batch);
  void plan(Candidate& c) const;
  void compute(Cell c, std::uint64_t first_new_id, const CellTable& shared, std::vector<Crossing>& crossings, NewCellWork& work) const;
  void apply(Cell c, const NewCellWork& work);
  void push(const QueueEntry& e) { queue_.push(e); }

  std::size_t queued() const { return queue_.size(); }
  std::uint64_t popped() const { return queue_.popped(); }

 private:
  void push(Cell c, int i, const FacetVerdict& verdict) { push({verdict.rule == FacetRule::R1 ? 2 : 1, verdict.excess, c->info().id, c, i}); }

  Complex& complex_;
  const RefineCriteria& criteria_;
  BadQueue queue_;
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
  std::uint64_t popped() const { return queue_.popped(); }

 private:
  Complex& complex_;
  const RefineCriteria& criteria_;
  BadQueue queue_;
};

// Where a label's surface is pinched, the centre of the largest surface ball around each pinched vertex or
// edge end, in a fixed order, each once: the points the manifold repair inserts. Empty when every label's
// surface is a manifold, or the balls left there are under the minimum size.
std::vector<Vec3> manifold_repair_points(const Complex& complex, const RefineCriteria& criteria, ThreadTeam& team);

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
