// Walking the voxel cells a segment passes through (an implementation detail of the
// oracles, shared with the OpenVDB backend).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace volmesh::detail {

// Calls visit(i, j, k, t_enter, t_exit) for each cell [i, i+1] x [j, j+1] x [k, k+1] of a grid of
// `nodes` nodes per axis met by the segment u(t) = ua + t du (index coordinates, nodes at integers),
// t in [0, 1], in increasing t (3-D DDA of Amanatides and Woo). Pieces outside the grid are skipped: the
// oracles give them the outside label. Returns false if the segment misses the grid, or has a non-finite
// end: a NaN there (the circumcentre of an exactly flat cell) made every step comparison false and the
// walk never ended.
template <class Visit>
bool walk_cells(const double ua[3], const double du[3], const std::int64_t nodes[3], Visit&& visit) {
  for (int axis = 0; axis < 3; ++axis)
    if (!std::isfinite(ua[axis]) || !std::isfinite(du[axis])) return false;
  double t0 = 0, t1 = 1;
  for (int axis = 0; axis < 3; ++axis) {
    const double hi = static_cast<double>(nodes[axis] - 1);
    if (du[axis] == 0) {
      if (ua[axis] < 0 || ua[axis] > hi) return false;
      continue;
    }
    double ta = (0 - ua[axis]) / du[axis], tb = (hi - ua[axis]) / du[axis];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (!(t0 <= t1)) return false;

  std::int64_t cell[3], step[3];
  double t_next[3], t_delta[3];
  const double t_mid = 0.5 * (t0 + t1);
  for (int axis = 0; axis < 3; ++axis) {
    // The start cell from a point slightly inside the clipped piece, so that a start exactly on a cell
    // face picks the cell the segment goes into.
    const double u_start = ua[axis] + t0 * du[axis];
    const double u_probe = ua[axis] + std::min(t0 + 1e-9 * (t1 - t0), t_mid) * du[axis];
    cell[axis] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(u_probe)), 0, nodes[axis] - 2);
    if (du[axis] > 0) {
      step[axis] = 1;
      t_next[axis] = t0 + (static_cast<double>(cell[axis] + 1) - u_start) / du[axis];
      t_delta[axis] = 1 / du[axis];
    } else if (du[axis] < 0) {
      step[axis] = -1;
      t_next[axis] = t0 + (static_cast<double>(cell[axis]) - u_start) / du[axis];
      t_delta[axis] = -1 / du[axis];
    } else {
      step[axis] = 0;
      t_next[axis] = std::numeric_limits<double>::infinity();
      t_delta[axis] = 0;
    }
  }
  double t_enter = t0;
  while (true) {
    const double t_exit = std::min({t_next[0], t_next[1], t_next[2], t1});
    visit(cell[0], cell[1], cell[2], t_enter, std::max(t_exit, t_enter));
    if (t_exit >= t1) break;
    const int axis = t_next[0] <= t_next[1] ? (t_next[0] <= t_next[2] ? 0 : 2) : (t_next[1] <= t_next[2] ? 1 : 2);
    cell[axis] += step[axis];
    if (cell[axis] < 0 || cell[axis] > nodes[axis] - 2) break;
    t_next[axis] += t_delta[axis];
    t_enter = t_exit;
  }
  return true;
}

// The cubic in s = t - t_enter of a trilinear function with corner values g[0..7] (x fastest: g[1] is
// (1,0,0), g[2] is (0,1,0), g[4] is (0,0,1)) along x = X0 + X1 s, y = Y0 + Y1 s, z = Z0 + Z1 s.
inline void trilinear_cubic(const double g[8], double X0, double X1, double Y0, double Y1, double Z0, double Z1, double c[4]) {
  // f = a0 + a1 x + a2 y + a3 z + a4 xy + a5 xz + a6 yz + a7 xyz
  const double a0 = g[0], a1 = g[1] - g[0], a2 = g[2] - g[0], a3 = g[4] - g[0];
  const double a4 = g[3] - g[2] - g[1] + g[0], a5 = g[5] - g[4] - g[1] + g[0], a6 = g[6] - g[4] - g[2] + g[0];
  const double a7 = g[7] - g[6] - g[5] - g[3] + g[4] + g[2] + g[1] - g[0];
  c[0] = a0 + a1 * X0 + a2 * Y0 + a3 * Z0 + a4 * X0 * Y0 + a5 * X0 * Z0 + a6 * Y0 * Z0 + a7 * X0 * Y0 * Z0;
  c[1] = a1 * X1 + a2 * Y1 + a3 * Z1 + a4 * (X0 * Y1 + X1 * Y0) + a5 * (X0 * Z1 + X1 * Z0) + a6 * (Y0 * Z1 + Y1 * Z0) +
         a7 * (X1 * Y0 * Z0 + X0 * Y1 * Z0 + X0 * Y0 * Z1);
  c[2] = a4 * X1 * Y1 + a5 * X1 * Z1 + a6 * Y1 * Z1 + a7 * (X1 * Y1 * Z0 + X1 * Y0 * Z1 + X0 * Y1 * Z1);
  c[3] = a7 * X1 * Y1 * Z1;
}

// Trilinear weights of the 8 corners at cell coordinates (x, y, z), in the corner order above.
inline void trilinear_weights(double x, double y, double z, double w[8]) {
  const double wx[2] = {1 - x, x}, wy[2] = {1 - y, y}, wz[2] = {1 - z, z};
  for (int c = 0; c < 8; ++c) w[c] = wx[c & 1] * wy[(c >> 1) & 1] * wz[c >> 2];
}

}  // namespace volmesh::detail
