// The pumping loop (section 6.2): slivers worst first; for each, the best weight of its four vertices.
#include "volmesh/mesher/pump.hpp"

#include <algorithm>
#include <chrono>
#include <iterator>
#include <limits>
#include <queue>
#include <string>

#include "pump_star.hpp"

namespace volmesh {

namespace {

// A queued sliver: worst first (priority = target - quality), ties to the older cell.
struct Sliver {
  double priority;
  std::uint64_t id;
  mesher::Cell cell;
  bool operator<(const Sliver& o) const { return priority != o.priority ? priority < o.priority : id > o.id; }
};

// The worst quality over the labelled cells, and how many are below the target.
void measure_after(const mesher::Complex& complex, const mesher::StarPumper& pumper, double target, PumpResult& r) {
  r.min_quality_after = std::numeric_limits<double>::infinity();
  const mesher::Rt& rt = complex.triangulation();
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c) {
    if (c->info().label == 0) continue;
    const double q = pumper.quality(c);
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

PumpResult pump(MeshComplex& complex_handle, const PumpCriteria& pc, Reporter& reporter, const PumpObserver& after_each_move) {
  pc.validate();
  const auto start = std::chrono::steady_clock::now();
  mesher::Complex& complex = complex_handle.impl();
  const mesher::Rt& rt = complex.triangulation();
  mesher::StarPumper pumper(complex, pc);
  PumpResult r;
  std::priority_queue<Sliver> slivers;
  r.min_quality_before = std::numeric_limits<double>::infinity();
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c) {
    if (c->info().label == 0) continue;
    const double q = pumper.quality(c);
    r.min_quality_before = std::min(r.min_quality_before, q);
    if (q < pc.target) {
      ++r.slivers_before;
      slivers.push({pc.target - q, c->info().id, c});
    }
  }
  std::int64_t step = 0;
  bool unimproved = false;
  std::vector<mesher::Cell> star;
  while (!slivers.empty()) {
    if (step++ % 256 == 0) {  // from the first step: a cancel request is honoured at once
      reporter.throw_if_cancelled("pump");
      reporter.progress("pump", 1 - static_cast<double>(slivers.size()) / static_cast<double>(std::max<std::int64_t>(1, r.slivers_before)),
                        std::to_string(r.pumped) + " weights changed, " + std::to_string(slivers.size()) + " slivers queued");
    }
    if (pc.time_limit_s > 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > pc.time_limit_s) {
      r.stopped_by = PumpStop::TimeLimit;
      break;
    }
    const Sliver e = slivers.top();
    slivers.pop();
    if (!complex.alive(e.cell, e.id) || pumper.quality(e.cell) >= pc.target) continue;
    mesher::PumpMove best;
    for (int k = 0; k < 4; ++k) {
      const mesher::Vertex v = e.cell->vertex(k);
      if (!v->info().far) pumper.best_move_for(v, best);
    }
    if (best.v == mesher::Vertex()) {
      unimproved = true;
      continue;
    }
    mesher::apply_move(complex, best);
    ++r.pumped;
    if (after_each_move) after_each_move(complex_handle);
    star.clear();
    rt.incident_cells(best.v, std::back_inserter(star));
    for (const mesher::Cell& c : star) {
      if (rt.is_infinite(c) || c->info().label == 0) continue;
      const double q = pumper.quality(c);
      if (q < pc.target) slivers.push({pc.target - q, c->info().id, c});
    }
  }
  measure_after(complex, pumper, pc.target, r);
  if (r.stopped_by == PumpStop::Target && (unimproved || r.slivers_after > 0)) r.stopped_by = PumpStop::NoImprovement;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  reporter.progress("pump", 1, std::to_string(r.pumped) + " weights changed");
  return r;
}

}  // namespace volmesh
