#include "criteria_eval.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "volmesh/mesh/quality.hpp"

namespace volmesh::mesher {

namespace {

// Size bounds combine by the smallest one that is set (0: none is).
void tighten(double& size, double bound) {
  if (bound > 0 && (size == 0 || bound < size)) size = bound;
}

// The facet size at a surface ball's centre: the constant, the field and the two labels' values.
double facet_size_at(const RefineCriteria& criteria, const FacetBall& ball) {
  double size = criteria.facet_size_mm;
  if (criteria.facet_size_field) tighten(size, criteria.facet_size_field(ball.center));
  for (const Label l : {ball.a, ball.b}) {
    const auto it = criteria.facet_size_per_label.find(l);
    if (it != criteria.facet_size_per_label.end()) tighten(size, it->second);
  }
  return size;
}

// The facet distance of a surface ball: the constant and the two labels' values.
double facet_distance_at(const RefineCriteria& criteria, const FacetBall& ball) {
  double distance = criteria.facet_distance_mm;
  for (const Label l : {ball.a, ball.b}) {
    const auto it = criteria.facet_distance_per_label.find(l);
    if (it != criteria.facet_distance_per_label.end()) tighten(distance, it->second);
  }
  return distance;
}

// The cell size at a cell's circumcentre: the constant, the field and the cell's label's value.
double cell_size_at(const RefineCriteria& criteria, Label label, Vec3 circumcenter) {
  double size = criteria.cell_size_mm;
  if (criteria.cell_size_field) tighten(size, criteria.cell_size_field(circumcenter));
  const auto it = criteria.cell_size_per_label.find(label);
  if (it != criteria.cell_size_per_label.end()) tighten(size, it->second);
  return size;
}

bool under_min_size(const RefineCriteria& criteria, double radius, MinSize min_size) {
  return min_size == MinSize::Respect && criteria.min_size_mm > 0 && radius < criteria.min_size_mm;
}

// Bounds within this relative margin count as met: a ratio computed as exactly 1 can round a hair above.
constexpr double kMetMargin = 1e-12;

}  // namespace

double smallest_angle_deg(Vec3 a, Vec3 b, Vec3 c) {
  const auto angle = [](Vec3 p, Vec3 q, Vec3 r) {
    const Vec3 u = q - p, v = r - p;
    return std::atan2(norm(cross(u, v)), dot(u, v)) * 180 / kPi;
  };
  return std::min({angle(a, b, c), angle(b, c, a), angle(c, a, b)});
}

Vec3 triangle_circumcenter(Vec3 a, Vec3 b, Vec3 c) {
  const Vec3 u = b - a, v = c - a, n = cross(u, v);
  return a + (1 / (2 * dot(n, n))) * (dot(u, u) * cross(v, n) + dot(v, v) * cross(n, u));
}

FacetVerdict judge_facet(const RefineCriteria& criteria, const FacetBall& ball, const std::array<Vec3, 3>& corners, bool all_on_surface,
                         MinSize min_size) {
  if (under_min_size(criteria, ball.radius, min_size)) return {};
  // Rule R1: a restricted facet with a vertex that is not a surface point; its ball centre is one.
  if (!all_on_surface) return {FacetRule::R1, ball.radius};
  // Rule R2: the ball too large for the size, its centre too far from the facet, or the facet too thin.
  double worst = 0;
  const double size = facet_size_at(criteria, ball);
  if (size > 0) worst = std::max(worst, ball.radius / size - 1);
  const double distance = facet_distance_at(criteria, ball);
  if (distance > 0) worst = std::max(worst, norm(ball.center - triangle_circumcenter(corners[0], corners[1], corners[2])) / distance - 1);
  if (criteria.facet_angle_deg > 0)
    worst = std::max(worst, criteria.facet_angle_deg / std::max(smallest_angle_deg(corners[0], corners[1], corners[2]), 1e-9) - 1);
  if (worst > kMetMargin) return {FacetRule::R2, worst};
  return {};
}

CellVerdict judge_cell(const RefineCriteria& criteria, Label label, Vec3 circumcenter, const std::array<Vec3, 4>& corners, bool all_on_surface,
                       MinSize min_size) {
  if (label == 0) return {};
  const double radius = norm(circumcenter - corners[0]);
  if (under_min_size(criteria, radius, min_size)) return {};
  // Rule R3: a restricted cell too large for the size, or with too large a radius-edge ratio.
  double worst = 0;
  const double size = cell_size_at(criteria, label, circumcenter);
  if (size > 0) worst = std::max(worst, radius / size - 1);
  if (criteria.radius_edge > 0) {
    double shortest = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) shortest = std::min(shortest, norm(corners[a] - corners[b]));
    worst = std::max(worst, radius / shortest / criteria.radius_edge - 1);
  }
  if (worst > kMetMargin) return {CellRule::R3, worst};
  // A boundary sliver, refined because pumping cannot remove it (RefineCriteria::boundary_sliver_angle_deg).
  const double bound = criteria.boundary_sliver_angle_deg;
  if (bound <= 0 || !all_on_surface) return {};
  const double angle = min_dihedral_deg(corners[0], corners[1], corners[2], corners[3]);
  if (angle < bound) return {CellRule::BoundarySliver, bound / std::max(angle, 1e-3) - 1};
  return {};
}

}  // namespace volmesh::mesher
