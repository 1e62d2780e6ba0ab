// The cell-by-cell algorithms of the image oracles, written once for any node storage: a dense array
// (GreyLevelOracle, LabelOracle) or an OpenVDB tree (the oracle_vdb module), so both answer identically.
// `Nodes` is a callable node(i, j, k) -> value at padded node (i, j, k) of `grid`.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "volmesh/oracle/detail/dda.hpp"
#include "volmesh/oracle/detail/padded_grid.hpp"
#include "volmesh/oracle/detail/roots.hpp"
#include "volmesh/oracle/detail/trilinear.hpp"

namespace volmesh::detail {

// Grey level. node(i, j, k) is the signed value sign * (f - iso) at the node, > 0 inside; g_outside the value
// beyond the padded grid.

template <class Nodes>
double grey_g_at(const PaddedGrid& grid, const Nodes& node, double g_outside, Vec3 p) {
  double u[3];
  std::int64_t cell[3];
  if (!grid.locate(p, cell, u)) return g_outside;
  const std::int64_t i = cell[0], j = cell[1], k = cell[2];
  const double g[8] = {node(i, j, k),     node(i + 1, j, k),     node(i, j + 1, k),     node(i + 1, j + 1, k),
                       node(i, j, k + 1), node(i + 1, j, k + 1), node(i, j + 1, k + 1), node(i + 1, j + 1, k + 1)};
  return trilinear(g, u[0], u[1], u[2]);
}

// A cell's corners all inside (+1), all outside (-1), or neither (0), as far as a storage knows without
// reading them: this one knows nothing.
struct UnknownCells {
  int operator()(std::int64_t, std::int64_t, std::int64_t) const { return 0; }
};

// Appends the label changes (0 <-> label) along [a, b]: the exact roots of the cubic restriction of the
// interpolant to each cell's piece of the segment. `uniform(i, j, k)` (UnknownCells) may tell a cell whose
// corners are all on one side without their 8 values: most cells a segment walks through are.
template <class Nodes, class Uniform = UnknownCells>
void grey_crossings(const PaddedGrid& grid, const Nodes& node, double g_outside, Label label, Vec3 a, Vec3 b,
                    std::vector<Crossing>& out, const Uniform& uniform = {}) {
  const std::size_t first = out.size();
  double ua[3], du[3];
  grid.to_index(a, b, ua, du);
  // Crossings this close in t are one point (a touch split by rounding, or a root on a cell face).
  const double t_tolerance = 1e-9;
  bool inside = false;
  bool started = false;
  walk_cells(ua, du, grid.nodes().data(), [&](std::int64_t i, std::int64_t j, std::int64_t k, double t_enter, double t_exit) {
    if (!started) {
      inside = grey_g_at(grid, node, g_outside, a + t_enter * (b - a)) > 0;
      started = true;
    }
    if (const int side = uniform(i, j, k); side != 0) {
      // As below for a cell found all on one side from its corners.
      if (inside != (side > 0)) {
        append_crossing(out, first, {t_enter, a + t_enter * (b - a), inside ? label : 0, side > 0 ? label : 0}, t_tolerance);
        inside = side > 0;
      }
      return;
    }
    const double g[8] = {node(i, j, k),     node(i + 1, j, k),     node(i, j + 1, k),     node(i + 1, j + 1, k),
                         node(i, j, k + 1), node(i + 1, j, k + 1), node(i, j + 1, k + 1), node(i + 1, j + 1, k + 1)};
    const bool all_in = std::all_of(g, g + 8, [](double v) { return v > 0; });
    const bool all_out = std::all_of(g, g + 8, [](double v) { return v <= 0; });
    // The interpolant is a convex combination of the corners: all on one side means no root in the cell.
    if (all_in || all_out) {
      if (inside != all_in) {
        // Only reachable through rounding at a face shared with the previous cell.
        append_crossing(out, first, {t_enter, a + t_enter * (b - a), inside ? label : 0, all_in ? label : 0}, t_tolerance);
        inside = all_in;
      }
      return;
    }
    if (!(t_exit > t_enter)) return;
    double c[4];
    trilinear_cubic(g, ua[0] + t_enter * du[0] - static_cast<double>(i), du[0], ua[1] + t_enter * du[1] - static_cast<double>(j),
                            du[1], ua[2] + t_enter * du[2] - static_cast<double>(k), du[2], c);
    const bool start_inside = c[0] > 0;
    if (start_inside != inside) {
      append_crossing(out, first, {t_enter, a + t_enter * (b - a), inside ? label : 0, start_inside ? label : 0}, t_tolerance);
      inside = start_inside;
    }
    double roots[3];
    const int n = sign_transitions(c, 3, 0, t_exit - t_enter, roots);
    for (int r = 0; r < n; ++r) {
      const double t = t_enter + roots[r];
      append_crossing(out, first, {t, a + t * (b - a), inside ? label : 0, inside ? 0 : label}, t_tolerance);
      inside = !inside;
    }
  });
}

// Label maps. node(i, j, k) is the class at the node (0 = background), the arg-max of the class indicators
// there; the label at a point is the arg-max of the trilinearly interpolated indicators of the classes at
// its cell's corners, ties to the smaller class. `indicators(c, i, j, k, corners, out)` gives class c's
// indicator at the 8 corners of cell (i, j, k) (corner order of trilinear_cubic).

// The unsmoothed indicators: 1 where the corner's class is c, else 0.
struct CornerIndicators {
  void operator()(std::uint16_t c, std::int64_t, std::int64_t, std::int64_t, const std::uint16_t corners[8], double out[8]) const {
    for (int d = 0; d < 8; ++d) out[d] = corners[d] == c;
  }
};

template <class Indicators>
std::uint16_t cell_argmax(const std::uint16_t corners[8], const Indicators& indicators, std::int64_t i, std::int64_t j,
                          std::int64_t k, double x, double y, double z) {
  // Most cells are uniform: no weights needed.
  if (std::all_of(corners + 1, corners + 8, [&](std::uint16_t c) { return c == corners[0]; })) return corners[0];
  double w[8], values[8];
  trilinear_weights(x, y, z, w);
  std::uint16_t best = corners[0];
  double best_weight = -1;
  for (int c = 0; c < 8; ++c) {
    if (std::find(corners, corners + c, corners[c]) != corners + c) continue;
    indicators(corners[c], i, j, k, corners, values);
    double weight = 0;
    for (int d = 0; d < 8; ++d) weight += w[d] * values[d];
    if (weight > best_weight || (weight == best_weight && corners[c] < best)) {
      best = corners[c];
      best_weight = weight;
    }
  }
  return best;
}

template <class Nodes, class Indicators = CornerIndicators>
std::uint16_t label_class_at(const PaddedGrid& grid, const Nodes& node, Vec3 p, const Indicators& indicators = {}) {
  double u[3];
  std::int64_t cell[3];
  if (!grid.locate(p, cell, u)) return 0;
  const std::int64_t i = cell[0], j = cell[1], k = cell[2];
  const std::uint16_t corners[8] = {node(i, j, k),     node(i + 1, j, k),     node(i, j + 1, k),     node(i + 1, j + 1, k),
                                    node(i, j, k + 1), node(i + 1, j, k + 1), node(i, j + 1, k + 1), node(i + 1, j + 1, k + 1)};
  return cell_argmax(corners, indicators, i, j, k, u[0], u[1], u[2]);
}

// Appends the label changes along [a, b]: in each cell, from the current arg-max, the earliest upward
// sign transition of the cubic I_other - I_current over the other corner classes.
template <class Nodes, class Indicators = CornerIndicators>
void label_crossings(const PaddedGrid& grid, const Nodes& node, const std::vector<Label>& label_of_class, Vec3 a, Vec3 b,
                     std::vector<Crossing>& out, const Indicators& indicators = {}) {
  const std::size_t first = out.size();
  double ua[3], du[3];
  grid.to_index(a, b, ua, du);
  const double t_tolerance = 1e-9;
  std::uint16_t current = 0;
  bool started = false;
  const auto add = [&](double t, std::uint16_t from, std::uint16_t to) {
    append_crossing(out, first, {t, a + t * (b - a), label_of_class[from], label_of_class[to]}, t_tolerance);
  };
  walk_cells(ua, du, grid.nodes().data(), [&](std::int64_t i, std::int64_t j, std::int64_t k, double t_enter, double t_exit) {
    const std::uint16_t corners[8] = {node(i, j, k),     node(i + 1, j, k),     node(i, j + 1, k),     node(i + 1, j + 1, k),
                                      node(i, j, k + 1), node(i + 1, j, k + 1), node(i, j + 1, k + 1), node(i + 1, j + 1, k + 1)};
    const double X0 = ua[0] + t_enter * du[0] - static_cast<double>(i), Y0 = ua[1] + t_enter * du[1] - static_cast<double>(j),
                 Z0 = ua[2] + t_enter * du[2] - static_cast<double>(k);
    const auto argmax_at = [&](double s) {
      return cell_argmax(corners, indicators, i, j, k, std::clamp(X0 + s * du[0], 0.0, 1.0), std::clamp(Y0 + s * du[1], 0.0, 1.0),
                         std::clamp(Z0 + s * du[2], 0.0, 1.0));
    };
    const bool uniform = std::all_of(corners + 1, corners + 8, [&](std::uint16_t c) { return c == corners[0]; });
    const std::uint16_t here = uniform ? corners[0] : argmax_at(0);
    if (!started) {
      current = here;
      started = true;
    } else if (here != current) {
      add(t_enter, current, here);  // rounding at a face shared with the previous cell
      current = here;
    }
    if (uniform || !(t_exit > t_enter)) return;

    // The corner classes' indicators, once per cell.
    std::uint16_t classes[8];
    double values[8][8];
    int n_classes = 0;
    for (int c = 0; c < 8; ++c)
      if (std::find(classes, classes + n_classes, corners[c]) == classes + n_classes) {
        classes[n_classes] = corners[c];
        indicators(corners[c], i, j, k, corners, values[n_classes]);
        ++n_classes;
      }
    const auto values_of = [&](std::uint16_t c) { return values[std::find(classes, classes + n_classes, c) - classes]; };

    // From the current arg-max, the next change is the earliest point where another corner class's
    // indicator overtakes the current one's: a sign transition of the cubic I_other - I_current.
    double s = 0;
    const double length = t_exit - t_enter;
    for (int guard = 0; guard < 16; ++guard) {
      double best_s = length;
      std::uint16_t best = current;
      const double* mine = values_of(current);
      for (int c = 0; c < n_classes; ++c) {
        const std::uint16_t other = classes[c];
        if (other == current) continue;
        double g[8], poly[4], roots[3];
        for (int d = 0; d < 8; ++d) g[d] = values[c][d] - mine[d];
        trilinear_cubic(g, X0, du[0], Y0, du[1], Z0, du[2], poly);
        // Only changes after s, the point reached so far in this cell.
        const int n = sign_transitions(poly, 3, s, length, roots);
        for (int r = 0; r < n; ++r) {
          // A transition upward (other overtakes): the polynomial is positive just after the root.
          const double after = std::min(roots[r] + 1e-9 * length, length);
          if (evaluate(poly, 3, after) > 0 && roots[r] < best_s) {
            best_s = roots[r];
            best = other;
          }
        }
      }
      if (best == current) break;
      // Several classes may overtake at once: the arg-max just after the point decides.
      const std::uint16_t next = argmax_at(std::min(best_s + 1e-9 * length, length));
      add(t_enter + best_s, current, next == current ? best : next);
      current = next == current ? best : next;
      s = best_s + 1e-12 * length;
    }
  });
}

}  // namespace volmesh::detail
