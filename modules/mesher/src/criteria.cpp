// Validation of the mesher's parameter structs: each refusal names the field at fault.
#include <cmath>
#include <cstdio>
#include <string>

#include "volmesh/core/error.hpp"
#include "volmesh/mesher/criteria.hpp"
#include "volmesh/mesher/pump.hpp"

namespace volmesh {

namespace {

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

void check_size(double value, const char* parameter, const std::string& what = {}) {
  if (!std::isfinite(value) || value < 0) throw Error(ErrorCode::InvalidArgument, parameter, what + number(value) + " must be >= 0");
}

}  // namespace

void RefineCriteria::validate() const {
  check_size(facet_angle_deg, "facet_angle_deg");
  check_size(facet_size_mm, "facet_size_mm");
  check_size(facet_distance_mm, "facet_distance_mm");
  check_size(cell_size_mm, "cell_size_mm");
  check_size(radius_edge, "radius_edge");
  check_size(min_size_mm, "min_size_mm");
  check_size(junction_distance_mm, "junction_distance_mm");
  check_size(boundary_sliver_angle_deg, "boundary_sliver_angle_deg");
  // The regular tetrahedron's dihedral angle, acos(1/3): no tet has all its angles above it.
  if (boundary_sliver_angle_deg > 70.5)
    throw Error(ErrorCode::InvalidArgument, "boundary_sliver_angle_deg",
                number(boundary_sliver_angle_deg) + " deg: no tetrahedron has all its dihedral angles above 70.5");
  // The paper's termination proof (section 4) holds for facet angles up to 30 degrees.
  if (facet_angle_deg > 30)
    throw Error(ErrorCode::InvalidArgument, "facet_angle_deg", number(facet_angle_deg) + " deg: above 30 the refinement may not terminate");
  if (radius_edge > 0 && radius_edge < 1)
    throw Error(ErrorCode::InvalidArgument, "radius_edge", number(radius_edge) + " is below 1: no tetrahedron meets it");
  if (max_vertices < 9) throw Error(ErrorCode::InvalidArgument, "max_vertices", std::to_string(max_vertices) + " is too small");
  if (max_manifold_rounds < 0) throw Error(ErrorCode::InvalidArgument, "max_manifold_rounds", std::to_string(max_manifold_rounds) + " must be >= 0");
  for (const auto& [label, size] : cell_size_per_label) check_size(size, "cell_size_per_label", "label " + std::to_string(label) + ": ");
  for (const auto& [label, size] : facet_size_per_label) check_size(size, "facet_size_per_label", "label " + std::to_string(label) + ": ");
  for (const auto& [label, size] : facet_distance_per_label) check_size(size, "facet_distance_per_label", "label " + std::to_string(label) + ": ");
  if (!(volume_tolerance >= 0 && volume_tolerance < 1))
    throw Error(ErrorCode::InvalidArgument, "volume_tolerance", number(volume_tolerance) + " must be in [0, 1)");
  if (volume_rounds < 0) throw Error(ErrorCode::InvalidArgument, "volume_rounds", std::to_string(volume_rounds) + " must be >= 0");
  if (facet_size_mm == 0 && facet_distance_mm == 0 && !facet_size_field && facet_size_per_label.empty() && facet_distance_per_label.empty())
    throw Error(ErrorCode::InvalidArgument, "facet_size_mm",
                "is not set, nor a facet distance, a facet size field or per-label sizes: nothing bounds the surface sampling");
}

void PumpCriteria::validate() const {
  // The regular tetrahedron is the best: 70.53 degrees, radius ratio 1/3.
  if (!std::isfinite(target) || target <= 0 || (quality == PumpQuality::MinDihedral ? target > 70.5 : target > 1.0 / 3))
    throw Error(ErrorCode::InvalidArgument, "target", number(target) + ": must be above 0 and at most the regular tetrahedron's");
  if (!(weight_bound > 0 && weight_bound < 0.5)) throw Error(ErrorCode::InvalidArgument, "weight_bound", number(weight_bound) + " must be in (0, 0.5)");
  if (!std::isfinite(time_limit_s) || time_limit_s < 0) throw Error(ErrorCode::InvalidArgument, "time_limit_s", number(time_limit_s) + " must be >= 0");
  if (max_events < 1) throw Error(ErrorCode::InvalidArgument, "max_events", std::to_string(max_events) + " must be >= 1");
}

}  // namespace volmesh
