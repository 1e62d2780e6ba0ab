// Perturbation (perturb.hpp): the contraction of short sliver edges, then passes of vertex moves over the
// tets below the target, worst first, until none is left, a pass moves nothing, or a limit.
#include "volmesh/mesher/perturb.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "boundary_flip.hpp"
#include "collapse.hpp"
#include "dihedral.hpp"
#include "vertex_mover.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/core/parallel.hpp"

namespace volmesh {
namespace {

using mesher::min_dihedral_deg;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

void PerturbCriteria::validate() const {
  if (!(target_deg > 0 && target_deg < 70.5))
    throw Error(ErrorCode::InvalidArgument, "target_deg", std::to_string(target_deg) + " must be in (0, 70.5) degrees");
  if (max_passes < 1) throw Error(ErrorCode::InvalidArgument, "max_passes", std::to_string(max_passes) + " must be >= 1");
  if (!(max_step > 0 && max_step < 1)) throw Error(ErrorCode::InvalidArgument, "max_step", std::to_string(max_step) + " must be in (0, 1)");
  if (!(contract_ratio >= 0 && contract_ratio < 1))
    throw Error(ErrorCode::InvalidArgument, "contract_ratio", std::to_string(contract_ratio) + " must be in [0, 1)");
  if (!(worst_contract_ratio >= 0 && worst_contract_ratio < 1))
    throw Error(ErrorCode::InvalidArgument, "worst_contract_ratio", std::to_string(worst_contract_ratio) + " must be in [0, 1)");
  if (!(facet_distance_mm >= 0) || !std::isfinite(facet_distance_mm))
    throw Error(ErrorCode::InvalidArgument, "facet_distance_mm", std::to_string(facet_distance_mm) + " must be >= 0");
  if (!(time_limit_s >= 0) || !std::isfinite(time_limit_s))
    throw Error(ErrorCode::InvalidArgument, "time_limit_s", std::to_string(time_limit_s) + " must be >= 0");
}

std::string_view to_string(PerturbStop stop) {
  switch (stop) {
    case PerturbStop::Target: return "target";
    case PerturbStop::NoImprovement: return "no improvement";
    case PerturbStop::PassLimit: return "pass limit";
    case PerturbStop::TimeLimit: return "time limit";
  }
  return "unknown";
}

PerturbResult perturb(TetMesh& mesh, const Oracle& oracle, const PerturbCriteria& criteria, Reporter& reporter, int threads) {
  criteria.validate();
  const auto start = std::chrono::steady_clock::now();
  PerturbResult r;
  // The tets below the target, worst first (ties by index: deterministic), and the smallest angle. By chunks
  // of tets on the threads, joined in chunk order before the sort.
  const int workers = resolve_threads(threads);
  const auto slivers = [&](double* smallest) {
    constexpr std::size_t kGrain = 16384;
    struct Part {
      std::vector<std::pair<double, std::uint32_t>> found;
      double smallest = 180;
    };
    std::vector<Part> parts(chunk_count(mesh.tets.size(), kGrain));
    parallel_chunks(mesh.tets.size(), kGrain, workers, [&](std::size_t chunk, std::size_t begin, std::size_t end) {
      Part& part = parts[chunk];
      for (std::size_t t = begin; t < end; ++t) {
        const Tet& tet = mesh.tets[t];
        const Vec3 p[4] = {mesh.points[tet.v[0]], mesh.points[tet.v[1]], mesh.points[tet.v[2]], mesh.points[tet.v[3]]};
        const double angle = min_dihedral_deg(p);
        part.smallest = std::min(part.smallest, angle);
        if (angle < criteria.target_deg) part.found.emplace_back(angle, static_cast<std::uint32_t>(t));
      }
    });
    std::vector<std::pair<double, std::uint32_t>> found;
    *smallest = 180;
    for (const Part& part : parts) {
      found.insert(found.end(), part.found.begin(), part.found.end());
      *smallest = std::min(*smallest, part.smallest);
    }
    std::sort(found.begin(), found.end());
    return found;
  };
  std::vector<std::pair<double, std::uint32_t>> bad = slivers(&r.min_dihedral_before_deg);
  double smallest_now = r.min_dihedral_before_deg;  // of the last scan
  r.slivers_before = static_cast<std::int64_t>(bad.size());
  if ((criteria.contract_ratio > 0 || criteria.worst_contract_ratio > 0) && !bad.empty()) {
    r.edges_contracted =
        mesher::contract_short_edges(mesh, bad, criteria.target_deg, criteria.contract_ratio, criteria.worst_contract_ratio).edges_contracted;
    bad = slivers(&smallest_now);
  }
  mesher::VertexMover perturber(mesh, oracle, criteria);
  r.fixed_vertices = perturber.fixed_vertices();
  const std::vector<Vec3> original = mesh.points;
  std::vector<char> moved(mesh.points.size(), 0);
  r.stopped_by = PerturbStop::Target;
  while (!bad.empty()) {
    if (r.passes == criteria.max_passes) {
      r.stopped_by = PerturbStop::PassLimit;
      break;
    }
    ++r.passes;
    std::int64_t moves_in_pass = 0;
    bool out_of_time = false;
    for (std::size_t i = 0; i < bad.size() && !out_of_time; ++i) {
      if (i % 256 == 0) {
        reporter.throw_if_cancelled("perturb");
        reporter.progress("perturb", static_cast<double>(i) / static_cast<double>(bad.size()), "pass " + std::to_string(r.passes));
        out_of_time = criteria.time_limit_s > 0 && seconds_since(start) > criteria.time_limit_s;
      }
      const std::uint32_t t = bad[i].second;
      for (int k = 0; k < 4 && perturber.tet_angle(t) < criteria.target_deg; ++k) {
        const VertexId v = mesh.tets[t].v[k];
        if (!perturber.improve(v)) continue;
        ++moves_in_pass;
        moved[v] = 1;
      }
    }
    r.moves += moves_in_pass;
    bad = slivers(&smallest_now);
    if (out_of_time) {
      r.stopped_by = PerturbStop::TimeLimit;
      break;
    }
    if (moves_in_pass == 0) {
      r.stopped_by = PerturbStop::NoImprovement;
      break;
    }
  }
  for (VertexId v = 0; v < mesh.points.size(); ++v) {
    if (!moved[v]) continue;
    ++r.vertices_moved;
    r.surface_vertices_moved += perturber.is_surface(v);
    r.max_displacement_mm = std::max(r.max_displacement_mm, norm(mesh.points[v] - original[v]));
  }
  // Last, the slivers still flat on a surface go to the label across it (this renumbers the mesh). Without
  // it, `bad` is the last scan's, of the mesh as it is.
  if (!bad.empty()) {
    r.boundary_slivers_flipped = mesher::flip_boundary_slivers(mesh, criteria.target_deg);
    bad = slivers(&smallest_now);
  }
  r.slivers_after = static_cast<std::int64_t>(bad.size());
  r.min_dihedral_after_deg = smallest_now;
  r.seconds = seconds_since(start);
  reporter.progress("perturb", 1, std::to_string(r.vertices_moved) + " vertices moved");
  return r;
}

}  // namespace volmesh
