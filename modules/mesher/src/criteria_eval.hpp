// The refinement rules as pure functions of an element's geometry: which rule an element breaks and by how
// much. No triangulation here, so each rule can be tested on hand-made elements.
#pragma once

#include <array>

#include "volmesh/core/geometry.hpp"
#include "volmesh/mesher/criteria.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh::mesher {

// The surface Delaunay ball of a restricted facet: the crossing of its dual Voronoi edge with the boundary
// that has the largest ball (Rule R2 refines with that one).
struct FacetBall {
  Vec3 center;
  double radius = 0;
  Label a = 0, b = 0;  // the labels it separates
};

// During refinement elements under RefineCriteria::min_size_mm are left alone; once it is over they are
// judged like the others, to count what the minimum size left.
enum class MinSize { Respect, Ignore };

enum class FacetRule { None, R1, R2 };
struct FacetVerdict {
  FacetRule rule = FacetRule::None;
  // R1: the ball's radius (the largest first); R2: by how much the worst bound is exceeded (value / bound - 1).
  double excess = 0;
};

// A restricted facet (corners, its surface ball; all_on_surface: its three vertices are surface points).
// Rule R1 (a vertex off the surface) comes before R2 (size, distance, angle).
FacetVerdict judge_facet(const RefineCriteria& criteria, const FacetBall& ball, const std::array<Vec3, 3>& corners, bool all_on_surface,
                         MinSize min_size);

enum class CellRule { None, R3, BoundarySliver };
struct CellVerdict {
  CellRule rule = CellRule::None;
  double excess = 0;  // value / bound - 1 of the worst bound; R3 and boundary slivers share one queue by it
};

// A cell with its circumcentre and label (0: not in D|O(P), never refined). Rule R3 (size, radius-edge)
// first; then the boundary slivers of RefineCriteria::boundary_sliver_angle_deg (all_on_surface: its four
// vertices are surface points). The circumradius is measured to corners[0].
CellVerdict judge_cell(const RefineCriteria& criteria, Label label, Vec3 circumcenter, const std::array<Vec3, 4>& corners, bool all_on_surface,
                       MinSize min_size);

double smallest_angle_deg(Vec3 a, Vec3 b, Vec3 c);
Vec3 triangle_circumcenter(Vec3 a, Vec3 b, Vec3 c);

}  // namespace volmesh::mesher
