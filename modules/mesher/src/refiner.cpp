// The refinement driver (paper, section 3): the initial sample, then the levels in the rules' order until
// no element breaks a criterion, with the manifold repair between rounds; progress, cancellation and the
// safety limits. Only the cells an insertion creates are examined; queue entries of dead cells are
// recognised by a cell id that is never reused.
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "initial_sample.hpp"
#include "levels.hpp"
#include "volmesh/core/parallel.hpp"
#include "volmesh/mesher/refine.hpp"

namespace volmesh {

namespace mesher {
namespace {

class Refiner {
 public:
  // The criteria are copied: the volume guard tightens per-label facet distances as it goes.
  Refiner(Complex& complex, const RefineCriteria& criteria, Reporter& reporter, int threads)
      : complex_(complex), criteria_(criteria), reporter_(reporter), facets_(complex, criteria_), cells_(complex, criteria_), team_(threads) {}

  RefineStats run() {
    const auto start = std::chrono::steady_clock::now();
    // Asked for first, while the triangulation is small: the oracle's component search holds a copy of
    // its grid.
    const std::size_t small = criteria_.small_component_points;
    census_ = complex_.oracle().component_census([small](Label, std::size_t points) { return points <= small; },
                                                 criteria_.volume_tolerance > 0 ? kVolumeSamples : 0);
    initialize();
    RefineStats stats;
    // The junction and volume guards first, on the refined mesh before any manifold repair: their rounds
    // then need no repair of their own (each repair round scans the whole complex; on brodmann after the
    // repair, the volume guard's rounds took 20 repair rounds more).
    drain(stats);
    guard_junctions(stats);
    guard_volumes(stats);
    settle(stats);
    guard_components(stats);
    guard_splits(stats);
    const std::int64_t vertices = static_cast<std::int64_t>(complex_.triangulation().number_of_vertices());
    reporter_.progress("refine", 1, std::to_string(vertices) + " vertices");
    if (criteria_.min_size_mm > 0) stats.skipped_min_size = left_by_min_size(stats.min_size_spots);
    if (follows_junctions()) {
      // The junction edges as refinement leaves them (the guards after the junction guard move some).
      const JunctionScan last = junction_points(complex_, criteria_.junction_distance_mm);
      stats.junction_edges = last.edges;
      stats.junction_edges_far = last.far;
      stats.junction_edges_unlocated = last.unlocated;
    }
    stats.vertices = vertices;
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return stats;
  }

  // One point, outside the batches (the guards): its new cells are judged at once.
  bool insert(Vec3 p, bool on_surface, Cell hint) {
    if (!complex_.insert(p, on_surface, hint, scratch_)) return false;
    for (const Cell& c : scratch_.new_cells) enqueue(c, scratch_.first_new_id);
    return true;
  }

 private:
  // Each round refines until the queues are empty; then the manifold repair inserts points where a
  // surface is pinched and the next round refines around them.
  void settle(RefineStats& stats) {
    while (true) {
      drain(stats);
      if (stats.hit_max_vertices) break;
      const std::vector<Vec3> repair = manifold_repair_points(complex_, criteria_, team_);
      if (repair.empty()) break;
      if (stats.manifold_rounds == criteria_.max_manifold_rounds) {
        stats.hit_manifold_round_limit = true;
        break;
      }
      std::int64_t inserted = 0;
      for (const Vec3& p : repair) inserted += insert(p, true, scratch_.hint);
      if (inserted == 0) break;
      stats.insertions_manifold += inserted;
      ++stats.manifold_rounds;
    }
  }

  void initialize() {
    complex_.insert_far_corners();
    for (const Vec3& p : initial_sample(complex_.oracle(), criteria_)) complex_.insert_sample(p, true, scratch_);
    const std::uint64_t first_new_id = complex_.next_id();
    const Rt& rt = complex_.triangulation();
    for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c) complex_.born(c);
    for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c) enqueue(c, first_new_id);
  }

  void enqueue(Cell c, std::uint64_t first_new_id) {
    facets_.enqueue(c, first_new_id, scratch_);
    cells_.enqueue(c);
  }

  // Refines until no queued element breaks a criterion, or the vertex limit. In batches, so that the
  // work around each insertion runs on several threads and the mesh is the same for any thread count:
  //  1. take up to kBatch bad elements from the first non-empty queue, in the rules' order (facets, R1 and
  //     R2, before cells, R3), the worst first (BadQueue);
  //  2. plan each (in parallel): its refinement point and that point's conflict zone, on the triangulation
  //     as the batch began;
  //  3. insert them in priority order, each whose zone has no cell in or next to an earlier one's zone;
  //     the others go back to their queue. A new cell of an earlier insertion holds a point in its power
  //     sphere only if a cell of the earlier zone or next to it does (the spheres through a boundary facet
  //     form a pencil), so each zone is still its point's zone when its turn comes: the result is the
  //     triangulation of the inserted points, as one-by-one insertion would make it. Which insertions are
  //     made, and their cells, are decided in order (sequential); the zones are filled in parallel;
  //  4. give each insertion's new cells their orthocentre and label, then their facets' balls and the
  //     verdicts (in parallel, by insertion, with step 3's filling), and queue the bad ones in the order of
  //     their ids (sequential).
  // Every parallel step writes only its own element's slot and reads what the batch began with, and every
  // choice is made in a fixed order, so no result depends on the threads' timing.
  void drain(RefineStats& stats) {
    while (true) {
      if (++step_ % 16 == 0) {
        reporter_.throw_if_cancelled("refine");
        report_progress();
      }
      const std::int64_t vertices = static_cast<std::int64_t>(complex_.triangulation().number_of_vertices());
      if (vertices >= criteria_.max_vertices) {
        stats.hit_max_vertices = true;
        return;
      }
      // Never past the vertex limit: at most the room left is inserted.
      const std::size_t n = static_cast<std::size_t>(std::min<std::int64_t>(kBatch, criteria_.max_vertices - vertices));
      if (batch_.size() < kBatch) batch_.resize(kBatch);
      std::size_t count = facets_.take(n, batch_);
      const bool facet_batch = count > 0;
      if (!facet_batch) count = cells_.take(n, batch_);
      if (count == 0) return;
      team_.chunks(count, 1, [&](std::size_t, std::size_t begin, std::size_t end) {
        for (std::size_t k = begin; k < end; ++k) facet_batch ? facets_.plan(batch_[k]) : cells_.plan(batch_[k]);
      });
      insert_batch(count, stats);
      for (std::size_t k = 0; k < count; ++k) {
        const Candidate& c = batch_[k];
        if ((c.requeue || c.insertion == Insertion::Deferred) && complex_.current(c.entry.id))
          facet_batch ? facets_.push(c.entry) : cells_.push(c.entry);
      }
    }
  }

  // Steps 3 and 4 of drain().
  void insert_batch(std::size_t count, RefineStats& stats) {
    const std::uint32_t epoch = complex_.next_epoch();
    const std::uint64_t first_new_id = complex_.next_id();
    new_cells_.clear();
    inserted_.assign(1, 0);
    pending_.clear();
    shared_.clear();
    std::size_t old_ids = 0;
    // Which insertions are made, and their vertices and cells reserved, in priority order. No cell is
    // rewritten or freed before the batch's last reservation (Complex::fill and finish come after), so every
    // zone cell is still the cell its zone was found with, and a zone is free when none of its cells is
    // marked.
    for (std::size_t k = 0; k < count; ++k) {
      Candidate& c = batch_[k];
      if (c.insertion == Insertion::None) continue;
      bool free = true;
      for (const Cell& z : c.zone.cells) free = free && z->info().mark != epoch;
      if (!free) {
        c.insertion = Insertion::Deferred;
        continue;
      }
      for (const Cell& z : c.zone.cells) z->info().mark = epoch;
      // A cell next to this zone and already marked is next to an earlier one's too (were it in one, this
      // zone would have a cell next to it): its side of the facets is written in order, not in parallel.
      for (const ZoneFacet& f : c.zone.boundary) {
        CellInfo& outside = f.cell->neighbor(f.facet)->info();
        if (outside.mark == epoch) shared_.insert(f.cell->neighbor(f.facet));
        outside.mark = epoch;
      }
      pending_.push_back({&c.zone, complex_.reserve(c.zone, c.on_surface, new_cells_), old_ids});
      old_ids += c.zone.cells.size();
      inserted_.push_back(new_cells_.size());
      switch (c.insertion) {
        case Insertion::R1: ++stats.insertions_r1; break;
        case Insertion::R2: ++stats.insertions_r2; break;
        case Insertion::R31: ++stats.insertions_r31; break;
        case Insertion::R32: ++stats.insertions_r32; break;
        case Insertion::BoundarySliver31:
        case Insertion::BoundarySliver32: ++stats.insertions_boundary_sliver; break;
        case Insertion::None:
        case Insertion::Deferred: break;
      }
    }
    if (new_cells_.empty()) return;
    for (std::size_t j = 0; j < pending_.size(); ++j) pending_[j].reserved.cells = new_cells_.data() + inserted_[j];
    old_ids_.resize(old_ids);
    // By insertion: the new cells of one are next to none of another's, so an insertion fills its zone, and
    // its cells get their orthocentres and labels, then their facets' balls, with no other insertion's
    // results needed (a cell next to two zones is written in different neighbour slots, and otherwise read
    // only for its id and orthocentre: its balls are stored in order, after).
    if (work_.size() < new_cells_.size()) work_.resize(new_cells_.size());
    // Chunk 0 grows the cell container when it runs low (Complex::grow_cells): taken first, beside the fills.
    const std::size_t grow = complex_.cells_running_low() ? 1 : 0;
    team_.chunks(grow + pending_.size(), 1, [&](std::size_t chunk, std::size_t, std::size_t) {
      thread_local std::vector<Crossing> crossings;
      if (chunk < grow) {
        complex_.grow_cells();
        return;
      }
      const std::size_t j = chunk - grow;
      Complex::fill(*pending_[j].zone, pending_[j].reserved, old_ids_.data() + pending_[j].old_ids);
      for (std::size_t k = inserted_[j]; k < inserted_[j + 1]; ++k) complex_.born_geometry(new_cells_[k]);
      for (std::size_t k = inserted_[j]; k < inserted_[j + 1]; ++k) {
        facets_.compute(new_cells_[k], first_new_id, shared_, crossings, work_[k]);
        work_[k].cell = cells_.judge(new_cells_[k], MinSize::Respect);
      }
    });
    for (const Pending& p : pending_) complex_.finish(*p.zone, p.reserved, old_ids_.data() + p.old_ids);
    scratch_.hint = new_cells_.back();
    for (std::size_t k = 0; k < new_cells_.size(); ++k) {
      facets_.apply(new_cells_[k], work_[k]);
      cells_.push(new_cells_[k], work_[k].cell);
    }
  }

  // Junction edges far from their curve get the curve's point near them (RefineCriteria::
  // junction_distance_mm), and refinement resumes around those, for a few rounds: each round's points make
  // new junction edges, shorter and closer to the curve. Not closer to a vertex than half the distance: a
  // curve point a minimum size away from a vertex made facets and cells refined down to that size (JHU
  // atlas: 81,600 -> 131,800 vertices, with a junction edge in six still far). The rounds stop when one
  // brings less than a tenth of the far edges in. Before the volume guard, which measures the result.
  // Asked for, and possible: three label pairs need two labels besides the outside.
  bool follows_junctions() const { return criteria_.junction_distance_mm > 0 && complex_.oracle().labels().size() >= 2; }

  void guard_junctions(RefineStats& stats) {
    if (!follows_junctions()) return;
    std::int64_t previous_far = 0;  // of the round before; none before round 1
    for (int round = 0;; ++round) {
      const JunctionScan scan = junction_points(complex_, criteria_.junction_distance_mm);
      if (round == 0) stats.junction_edges_far_before = scan.far;
      // (A start of "infinitely many" made 9 * INT64_MAX overflow: UndefinedBehaviorSanitizer.)
      if (scan.points.empty() || round == kJunctionRounds || stats.hit_max_vertices || (round > 0 && 10 * scan.far > 9 * previous_far)) break;
      previous_far = scan.far;
      std::int64_t inserted = 0;
      const double spacing_mm = std::max(0.5 * criteria_.junction_distance_mm, criteria_.min_size_mm);
      for (const Vec3& p : scan.points) {
        const Vertex v = complex_.triangulation().nearest_power_vertex(point(p), scratch_.hint);
        if (norm(position(v) - p) >= spacing_mm) inserted += insert(p, true, scratch_.hint);
      }
      if (inserted == 0) break;
      stats.insertions_junction += inserted;
      drain(stats);
    }
  }

  // Small components missing from the mesh get surface points of their own and are refined into it (a
  // second round for those the first did not bring in).
  void guard_components(RefineStats& stats) {
    const std::vector<LabelComponent>& components = census_.kept;
    if (components.empty() || stats.hit_max_vertices) return;
    stats.components_checked = static_cast<std::int64_t>(components.size());
    std::vector<const LabelComponent*> missing;
    Cell hint = scratch_.hint;
    for (const LabelComponent& c : components)
      if (!component_present(complex_, c, hint)) missing.push_back(&c);
    // A component smaller than the minimum size (a grey level barely above the isovalue at one voxel makes
    // a blob of 1e-5 mm) cannot be meshed at that resolution: it is counted apart.
    std::vector<const LabelComponent*> meshable;
    for (const LabelComponent* c : missing) {
      if (component_surface(complex_.oracle(), *c).extent_mm >= criteria_.min_size_mm) meshable.push_back(c);
      else ++stats.components_below_min_size;
    }
    missing = meshable;
    const std::size_t first_missing = missing.size();
    for (int round = 0; round < 2 && !missing.empty() && !stats.hit_max_vertices; ++round) {
      for (const LabelComponent* c : missing)
        for (const Vec3& p : component_surface(complex_.oracle(), *c).points) insert(p, true, scratch_.hint);
      // With the manifold repair: a component refined into the mesh can pinch its own surface or its
      // neighbour's (the liver's two-voxel inclusion did, once the refinement went in batches).
      settle(stats);
      std::vector<const LabelComponent*> still;
      hint = scratch_.hint;
      for (const LabelComponent* c : missing)
        if (!component_present(complex_, *c, hint)) still.push_back(c);
      missing = still;
    }
    stats.components_missing = static_cast<std::int64_t>(missing.size());
    stats.components_restored = static_cast<std::int64_t>(first_missing - missing.size());
  }

  // Labels with more components in the mesh than in the oracle's grid have a component split: the surface
  // points of its necks are inserted and refined around, for a few rounds.
  void guard_splits(RefineStats& stats) {
    if (census_.count.empty()) return;
    for (int round = 0;; ++round) {
      std::set<Label> suspects;
      for (const auto& [label, count] : mesh_components(complex_).count) {
        const auto image = census_.count.find(label);
        if (image != census_.count.end() && count > image->second) suspects.insert(label);
      }
      stats.components_split_left = stats.components_split_below_min_size = 0;
      if (suspects.empty()) break;
      const MeshComponents mesh = mesh_components(complex_, suspects);
      const ComponentCensus split = complex_.oracle().component_census([&](Label label, std::size_t) { return suspects.count(label) > 0; });
      // The surface points of the necks thick enough to mesh, and the components split only at necks
      // thinner than the minimum size.
      std::vector<Vec3> points;
      std::int64_t split_components = 0, below_min_size = 0;
      Cell hint = scratch_.hint;
      for (const LabelComponent& c : split.kept) {
        const std::vector<LabelComponent> necks = split_necks(complex_, mesh, c, hint);
        if (necks.empty()) continue;
        const std::size_t before = points.size();
        for (const LabelComponent& n : necks) {
          const ComponentSurface surface = component_surface(complex_.oracle(), n, Rays::All);
          if (2 * surface.nearest_mm >= criteria_.min_size_mm) points.insert(points.end(), surface.points.begin(), surface.points.end());
        }
        if (points.size() > before) ++split_components;
        else ++below_min_size;
      }
      if (round == 0) stats.components_split = split_components + below_min_size;
      stats.components_split_left = split_components;
      stats.components_split_below_min_size = below_min_size;
      if (points.empty() || round == kSplitRounds || stats.hit_max_vertices) break;
      // Not closer to a vertex than the minimum size: the crossings of neighbouring necks' rays can fall
      // a hair apart, and their tets would be slivers no later stage removes.
      std::int64_t inserted = 0;
      for (const Vec3& p : points) {
        const Vertex v = complex_.triangulation().nearest_power_vertex(point(p), scratch_.hint);
        if (norm(position(v) - p) >= criteria_.min_size_mm) inserted += insert(p, true, scratch_.hint);
      }
      if (inserted == 0) break;
      stats.insertions_split += inserted;
      settle(stats);
    }
  }

  // Labels whose mesh volume is off the oracle's volume of them by more than the tolerance get a smaller
  // facet distance (from the global one, or the facet size without one: times tolerance / error, between a
  // quarter and a half), their facets are judged again and the refinement resumes; a few rounds. The
  // surface chords of a thin label cut its volume by about the facet distance times its surface area (JHU's
  // thinnest tracts lost 10% at a facet distance of one voxel). An error under one grid cell's volume per
  // component is below what the image resolves and is left: a ball of a few voxels, or a label made of
  // hundreds of fragments of 1 to 3 voxels, would take hundreds of thousands of vertices (2,000 such
  // fragments in a 48^3 image: 81k vertices without the guard, 500k with a floor of one cell per label).
  void guard_volumes(RefineStats& stats) {
    if (criteria_.volume_tolerance <= 0 || census_.volume_mm3.empty()) return;
    const double cell_mm3 = census_.step_mm.x * census_.step_mm.y * census_.step_mm.z;
    std::set<Label> tightened;
    for (int round = 0;; ++round) {
      const std::map<Label, double> volume = label_volumes(complex_);
      std::set<Label> off, changed;
      for (const auto& [label, target] : census_.volume_mm3) {
        const auto it = volume.find(label);
        const double error = it == volume.end() ? 0 : std::abs(it->second / target - 1);
        const auto components = census_.count.find(label);
        const double resolved_mm3 = cell_mm3 * static_cast<double>(components == census_.count.end() ? 1 : components->second);
        if (error <= criteria_.volume_tolerance || error * target <= resolved_mm3) continue;
        off.insert(label);
        if (round == criteria_.volume_rounds || stats.hit_max_vertices) continue;
        const auto own = criteria_.facet_distance_per_label.find(label);
        const double current = own != criteria_.facet_distance_per_label.end() ? own->second
                               : criteria_.facet_distance_mm > 0                   ? criteria_.facet_distance_mm
                                                                                  : criteria_.facet_size_mm;
        if (current <= 0) continue;
        criteria_.facet_distance_per_label[label] = current * std::clamp(criteria_.volume_tolerance / error, 0.25, 0.5);
        changed.insert(label);
      }
      stats.volume_labels_off = static_cast<std::int64_t>(off.size());
      if (changed.empty()) break;
      tightened.insert(changed.begin(), changed.end());
      stats.volume_labels_refined = static_cast<std::int64_t>(tightened.size());
      const std::int64_t before = static_cast<std::int64_t>(complex_.triangulation().number_of_vertices());
      facets_.requeue(changed);
      drain(stats);
      stats.insertions_volume += static_cast<std::int64_t>(complex_.triangulation().number_of_vertices()) - before;
    }
  }

  // The total work is not known in advance. Each popped queue entry is work done and each queued one work
  // to do, so done / (done + queued) rises towards 1 as the queues drain; it is kept non-decreasing.
  void report_progress() {
    const double done = static_cast<double>(facets_.popped() + cells_.popped()), queued = static_cast<double>(facets_.queued() + cells_.queued());
    progress_ = std::max(progress_, done / std::max(1.0, done + queued));
    reporter_.progress("refine", progress_,
                       std::to_string(complex_.triangulation().number_of_vertices()) + " vertices, " + std::to_string(facets_.queued()) +
                           " facets and " + std::to_string(cells_.queued()) + " cells queued");
  }

  // Restricted facets and cells that still break a criterion: only the minimum size can have left them.
  // The elements left breaking a criterion because of the minimum size, counted, and where: grouped by the
  // cell of a grid of kSpotSize_mm they fall in (a cell circumcentre, a facet's centroid), the fullest
  // groups first (ties by position), at most kMaxSpots.
  std::int64_t left_by_min_size(std::vector<MinSizeSpot>& spots) {
    // The judging on the threads, by chunks of the finite cells, each chunk's points in one pass's order;
    // grouped in chunk order, so the sums are those of one pass (a whole-complex scan after every refinement:
    // skull-S refined in 3.72 s instead of 3.80 on two threads).
    const std::vector<Cell> cells = complex_.finite_cells();
    constexpr std::size_t kGrain = 32768;
    std::vector<std::vector<Vec3>> left(chunk_count(cells.size(), kGrain));
    team_.chunks(cells.size(), kGrain, [&](std::size_t chunk, std::size_t begin, std::size_t end) {
      for (std::size_t k = begin; k < end; ++k) {
        const Cell c = cells[k];
        if (cells_.judge(c, MinSize::Ignore).rule != CellRule::None) left[chunk].push_back(c->info().circumcenter);
        for (int i = 0; i < 4; ++i)
          if (complex_.first_side(c, i) && facets_.judge(c, i, MinSize::Ignore).rule != FacetRule::None) {
            const std::array<Vec3, 3> f = facet_corners(c, i);
            left[chunk].push_back((1.0 / 3) * (f[0] + f[1] + f[2]));
          }
      }
    });
    std::map<std::array<std::int64_t, 3>, MinSizeSpot> groups;
    std::int64_t count = 0;
    for (const std::vector<Vec3>& points : left)
      for (const Vec3& p : points) {
        ++count;
        MinSizeSpot& spot = groups[{static_cast<std::int64_t>(std::floor(p.x / kSpotSize_mm)), static_cast<std::int64_t>(std::floor(p.y / kSpotSize_mm)),
                                    static_cast<std::int64_t>(std::floor(p.z / kSpotSize_mm))}];
        spot.point = spot.point + p;
        ++spot.elements;
      }
    spots.clear();
    for (auto& [key, spot] : groups) {
      spot.point = (1.0 / static_cast<double>(spot.elements)) * spot.point;
      spots.push_back(spot);
    }
    std::stable_sort(spots.begin(), spots.end(), [](const MinSizeSpot& a, const MinSizeSpot& b) { return a.elements > b.elements; });
    if (spots.size() > kMaxSpots) spots.resize(kMaxSpots);
    return count;
  }

  // Elements per refinement batch: a constant, not the thread count, so the mesh does not depend on it. Large
  // enough to keep two threads busy between the sequential steps, small enough that the batch keeps close
  // to the queues' priority order.
  static constexpr std::size_t kBatch = 64;
  static constexpr int kSplitRounds = 4;
  static constexpr int kJunctionRounds = 8;
  // The census's samples per axis in each grid cell a label's boundary crosses: even, so that none falls on
  // the cell's mid-planes, where the indicators of a label map's voxels tie (biased towards the smaller label).
  static constexpr int kVolumeSamples = 4;
  static constexpr double kSpotSize_mm = 5;
  static constexpr std::size_t kMaxSpots = 20;

  Complex& complex_;
  RefineCriteria criteria_;
  Reporter& reporter_;
  FacetLevel facets_;
  CellLevel cells_;
  ThreadTeam team_;
  Scratch scratch_;
  std::vector<Candidate> batch_;
  std::vector<Cell> new_cells_;     // of the batch being inserted, in id order
  std::vector<std::size_t> inserted_;  // insertion k's new cells: new_cells_[inserted_[k], inserted_[k + 1])
  std::vector<NewCellWork> work_;   // theirs, by position
  struct Pending {
    const ConflictZone* zone;
    Complex::Reservation reserved;
    std::size_t old_ids;  // where its zone cells' ids go in old_ids_
  };
  std::vector<Pending> pending_;    // the batch's insertions, in order
  std::vector<std::uint64_t> old_ids_;
  CellTable shared_;                // the cells next to two of the batch's zones
  ComponentCensus census_;  // the oracle's components per label, and the small ones to check once refined
  std::uint64_t step_ = 0;
  double progress_ = 0;
};

// Points closer than this to a vertex are that vertex (Complex::insert): a thousandth of the minimum size,
// or with none, of a millionth of the domain's diagonal.
double coincidence_mm(const Oracle& oracle, const RefineCriteria& criteria) {
  const Box3 box = oracle.bounding_box();
  return 1e-3 * (criteria.min_size_mm > 0 ? criteria.min_size_mm : 1e-6 * norm(box.hi - box.lo));
}

}  // namespace
}  // namespace mesher

Refinement refine(const Oracle& oracle, const RefineCriteria& criteria, Reporter& reporter, int threads) {
  criteria.validate();
  auto complex = std::make_unique<mesher::Complex>(oracle, mesher::coincidence_mm(oracle, criteria));
  const RefineStats stats = mesher::Refiner(*complex, criteria, reporter, resolve_threads(threads)).run();
  return {MeshComplex(std::move(complex)), stats};
}

MeshComplex triangulate(const Oracle& oracle, const std::vector<Vec3>& points) {
  auto complex = std::make_unique<mesher::Complex>(oracle, mesher::coincidence_mm(oracle, RefineCriteria{}));
  mesher::Scratch scratch;
  complex->insert_far_corners();
  for (const Vec3& p : points) complex->insert_sample(p, false, scratch);
  const mesher::Rt& rt = complex->triangulation();
  for (auto c = rt.all_cells_begin(); c != rt.all_cells_end(); ++c) complex->born(c);
  return MeshComplex(std::move(complex));
}

}  // namespace volmesh
