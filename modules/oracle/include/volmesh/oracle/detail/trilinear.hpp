// The trilinear interpolant inside one cell of a grid of values: the grey-level oracles' f, and the
// sizing-field images' sizes, computed the one same way.
#pragma once

namespace volmesh::detail {

// g: the cell's 8 corner values, x fastest (g[bx + 2 by + 4 bz]); (x, y, z) in [0, 1]^3 the point's
// coordinates in the cell.
inline double trilinear(const double g[8], double x, double y, double z) {
  const double c00 = g[0] * (1 - x) + g[1] * x;
  const double c10 = g[2] * (1 - x) + g[3] * x;
  const double c01 = g[4] * (1 - x) + g[5] * x;
  const double c11 = g[6] * (1 - x) + g[7] * x;
  return (c00 * (1 - y) + c10 * y) * (1 - z) + (c01 * (1 - y) + c11 * y) * z;
}

}  // namespace volmesh::detail
