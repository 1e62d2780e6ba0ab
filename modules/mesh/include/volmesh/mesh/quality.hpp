// Element quality, the figures a FEM user checks before a solve. Dihedral angles in degrees; the
// radius-radius ratio r_in / R_circ as in the paper's histograms (1/3 for the regular tet, 0 for a
// degenerate one); the radius-edge ratio R_circ / shortest edge (sqrt(6)/4 ~ 0.612 for the regular tet).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "volmesh/mesh/tet_mesh.hpp"

namespace volmesh {

struct TetQuality {
  double min_dihedral_deg = 0;
  double max_dihedral_deg = 0;
  double radius_ratio = 0;  // r_in / R_circ
  double radius_edge = 0;   // R_circ / shortest edge
};

TetQuality tet_quality(Vec3 a, Vec3 b, Vec3 c, Vec3 d);
// tet_quality(a, b, c, d).min_dihedral_deg alone (the same bits, a third of the work): for the passes that
// need only it (pumping's default measure, the boundary-sliver rule, the .vtu's MinDihedral).
double min_dihedral_deg(Vec3 a, Vec3 b, Vec3 c, Vec3 d);

struct Histogram {
  double lo = 0, hi = 1;             // range covered by the bins
  std::vector<std::int64_t> counts;  // equal-width bins over [lo, hi]; values outside are clamped in
  void add(double value);
};

struct QualityReport {
  std::int64_t tets = 0;
  double min_dihedral_deg = 0, max_dihedral_deg = 0;
  double min_radius_ratio = 0, mean_radius_ratio = 0;
  double max_radius_edge = 0;
  std::int64_t tets_below_10_deg = 0;   // min dihedral < 10
  std::int64_t tets_above_170_deg = 0;  // max dihedral > 170
  Histogram min_dihedral{0, 90, std::vector<std::int64_t>(45)};      // 2-degree bins
  Histogram max_dihedral{60, 180, std::vector<std::int64_t>(60)};    // 2-degree bins
  Histogram radius_ratio{0, 1.0 / 3.0, std::vector<std::int64_t>(50)};  // the paper's histogram range
};

// `threads`: 0 for every core; the figures are the same for any count (parallel.hpp).
QualityReport quality_report(const TetMesh& mesh, int threads = 1);

// Per-tet minimum dihedral angle, for writers that store it as cell data; the same for any `threads`.
std::vector<double> min_dihedral_per_tet(const TetMesh& mesh, int threads = 1);

struct DistanceStats {
  double max_mm = 0;
  double mean_mm = 0;
  std::int64_t samples = 0;
};

// Distances from the boundary/interface triangles to the true surface: `distance(world point)` is the
// distance of a point to it, evaluated at every face vertex and at `samples_per_face` interior points of
// each face (barycentric, deterministic). A one-sided Hausdorff-type figure: mesh to surface.
DistanceStats boundary_distance(const TetMesh& mesh, const std::function<double(Vec3)>& distance, int samples_per_face = 3);

}  // namespace volmesh
