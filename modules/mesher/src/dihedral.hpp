// The smallest dihedral angle of a tet, for the post-processes that move and remove vertices (perturb.cpp,
// collapse.cpp): inline, as they evaluate it millions of times.
#pragma once

#include <algorithm>
#include <cmath>

#include "volmesh/core/geometry.hpp"

namespace volmesh::mesher {

// Faces of a tet, opposite local vertex f, oriented outwards for a positive tet (tet_mesh.hpp).
inline constexpr int kOutwardFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
inline constexpr double kDegPerRad = 180 / kPi;

// Angles are compared through their cosines: cos of the smallest dihedral angle of (a, b, c, d), or
// kInvalid (worse than any angle) unless the tet is positively oriented: a move may never turn a tet
// inside out, and an inverted tet's angles would look fine.
inline constexpr double kInvalid = 2;
inline double worst_cosine(const Vec3 (&p)[4]) {
  if (dot(p[1] - p[0], cross(p[2] - p[0], p[3] - p[0])) <= 0) return kInvalid;
  Vec3 n[4];
  double length[4];
  for (int f = 0; f < 4; ++f) {
    const int* k = kOutwardFace[f];
    n[f] = cross(p[k[1]] - p[k[0]], p[k[2]] - p[k[0]]);
    length[f] = std::sqrt(dot(n[f], n[f]));
    if (length[f] == 0) return kInvalid;
  }
  // The dihedral angle at the edge of faces f and g is pi minus the angle of their outward normals: the
  // smallest angle has the largest -cos of the normals.
  double largest = -1;
  for (int f = 0; f < 4; ++f)
    for (int g = f + 1; g < 4; ++g) largest = std::max(largest, -dot(n[f], n[g]) / (length[f] * length[g]));
  return std::min(largest, 1.0);
}

// Degrees from worst_cosine; -1 for an invalid tet.
inline double to_deg(double cosine) { return cosine > 1 ? -1 : std::acos(cosine) * kDegPerRad; }
inline double min_dihedral_deg(const Vec3 (&p)[4]) { return to_deg(worst_cosine(p)); }

}  // namespace volmesh::mesher
