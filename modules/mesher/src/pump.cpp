// The pumping loop (section 6.2): slivers worst first; for each, the best weight of its four vertices.
#include "volmesh/mesher/pump.hpp"

#include <algorithm>
#include <chrono>
#include <iterator>
#include <limits>
#include <queue>
#include <string>

#include "pump_star.hpp"
#include "volmesh/core/parallel.hpp"

namespace volmesh {

namespace {

// A queued sliver: worst first (priority = target - quality), ties to the older cell.
struct Sliver {
  double priority;
  std::uint64_t id;
  mesher::Cell cell;
  bool operator<(const Sliver& o) const { return priority != o.priority ? priority < o.priority : id > o.id; }
};

// The labelled cells, in the container's order, and their qualities, found on the threads: the two scans
// of every cell (before and after) were a third of pumping's sequential time on skull-S (perf).
struct Scored {
  std::vector<mesher::Cell> cells;
  std::vector<double> quality;
};
Scored score_labelled(const mesher::Complex& complex, const mesher::StarPumper& pumper, ThreadTeam& team) {
  Scored s;
  const mesher::Rt& rt = complex.triangulation();
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c)
    if (c->info().label != 0) s.cells.push_back(c);
  s.quality.resize(s.cells.size());
  team.chunks(s.cells.size(), 4096, [&](std::size_t, std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k) s.quality[k] = pumper.quality(s.cells[k]);
  });
  return s;
}

// The worst quality over the labelled cells, and how many are below the target.
void measure_after(const mesher::Complex& complex, const mesher::StarPumper& pumper, double target, ThreadTeam& team, PumpResult& r) {
  r.min_quality_after = std::numeric_limits<double>::infinity();
  for (const double q : score_labelled(complex, pumper, team).quality) {
    r.min_quality_after = std::min(r.min_quality_after, q);
    r.slivers_after += q < target;
  }
}

}  // namespace

std::string_view to_string(PumpStop stop) {
  switch (stop) {
    case PumpStop::Target: return "target";
    case PumpStop::NoImprovement: return "no improvement";
    case PumpStop::TimeLimit: return "time limit";
  }
  return "target";
}

PumpResult pump(MeshComplex& complex_handle, const PumpCriteria& pc, Reporter& reporter, const PumpObserver& after_each_move, int threads) {
  pc.validate();
  const auto start = std::chrono::steady_clock::now();
  mesher::Complex& complex = complex_handle.impl();
  const mesher::Rt& rt = complex.triangulation();
  const mesher::StarPumper pumper(complex, pc);
  PumpResult r;
  ThreadTeam team(resolve_threads(threads));
  std::priority_queue<Sliver> slivers;
  r.min_quality_before = std::numeric_limits<double>::infinity();
  {
    const Scored before = score_labelled(complex, pumper, team);
    for (std::size_t k = 0; k < before.cells.size(); ++k) {
      const double q = before.quality[k];
      r.min_quality_before = std::min(r.min_quality_before, q);
      if (q < pc.target) {
        ++r.slivers_before;
        slivers.push({pc.target - q, before.cells[k]->info().id, before.cells[k]});
      }
    }
  }
  // In batches, as the refinement (refiner.cpp): the worst kBatch slivers, the best move of each found in
  // parallel on the complex as the batch began, then the moves made in that order, each whose region and
  // the cells next to it touch no earlier move's (the others wait for the next batch). A move's evaluation
  // reads only its region and the cells next to it, so it is still exact when its turn comes, and the
  // result does not depend on the thread count.
  constexpr std::size_t kBatch = 32;
  struct Planned {
    Sliver sliver;
    mesher::PumpMove best;
  };
  std::vector<Planned> batch;
  std::int64_t round = 0;
  bool unimproved = false;
  std::vector<mesher::Cell> star;
  mesher::CellTable seen;
  while (!slivers.empty()) {
    if (round++ % 8 == 0) {  // from the first round: a cancel request is honoured at once
      reporter.throw_if_cancelled("pump");
      reporter.progress("pump", 1 - static_cast<double>(slivers.size()) / static_cast<double>(std::max<std::int64_t>(1, r.slivers_before)),
                        std::to_string(r.pumped) + " weights changed, " + std::to_string(slivers.size()) + " slivers queued");
    }
    if (pc.time_limit_s > 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > pc.time_limit_s) {
      r.stopped_by = PumpStop::TimeLimit;
      break;
    }
    batch.clear();
    while (batch.size() < kBatch && !slivers.empty()) {
      const Sliver e = slivers.top();
      slivers.pop();
      if (!complex.alive(e.cell, e.id) || pumper.quality(e.cell) >= pc.target) continue;
      if (std::any_of(batch.begin(), batch.end(), [&](const Planned& p) { return p.sliver.id == e.id; })) continue;
      batch.push_back({e, {}});
    }
    team.chunks(batch.size(), 1, [&](std::size_t, std::size_t begin, std::size_t end) {
      thread_local mesher::PumpScratch scratch;
      for (std::size_t k = begin; k < end; ++k) {
        const mesher::Cell c = batch[k].sliver.cell;
        for (int v = 0; v < 4; ++v)
          if (!c->vertex(v)->info().far) pumper.best_move_for(c->vertex(v), batch[k].best, scratch);
      }
    });
    const std::uint32_t epoch = complex.next_epoch();
    const std::uint64_t first_new_id = complex.next_id();
    for (Planned& p : batch) {
      const mesher::PumpMove& best = p.best;
      if (best.v == mesher::Vertex()) {
        unimproved = true;
        continue;
      }
      // Free: the region and the cells next to it are cells of the batch's start (a slot an earlier move
      // emptied may hold one of its new cells) that no earlier move touched.
      bool free = true;
      for (const mesher::Cell& c : best.region)
        for (int i = -1; i < 4 && free; ++i) {
          const mesher::Cell n = i < 0 ? c : c->neighbor(i);
          free = complex.alive_before(n, first_new_id) && n->info().mark != epoch;
        }
      if (!free) {
        slivers.push(p.sliver);
        continue;
      }
      for (const mesher::Cell& c : best.region) {
        c->info().mark = epoch;
        for (int i = 0; i < 4; ++i) c->neighbor(i)->info().mark = epoch;
      }
      mesher::apply_move(complex, best);
      ++r.pumped;
      if (after_each_move) after_each_move(complex_handle);
      mesher::incident_cells(best.v, seen, star);
      for (const mesher::Cell& c : star) {
        if (rt.is_infinite(c) || c->info().label == 0) continue;
        const double q = pumper.quality(c);
        if (q < pc.target) slivers.push({pc.target - q, c->info().id, c});
      }
    }
  }
  measure_after(complex, pumper, pc.target, team, r);
  if (r.stopped_by == PumpStop::Target && (unimproved || r.slivers_after > 0)) r.stopped_by = PumpStop::NoImprovement;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  reporter.progress("pump", 1, std::to_string(r.pumped) + " weights changed");
  return r;
}

}  // namespace volmesh
