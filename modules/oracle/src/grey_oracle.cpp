#include "volmesh/oracle/grey_oracle.hpp"

#include <algorithm>
#include <cmath>

#include "dda.hpp"
#include "roots.hpp"
#include "seeds.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/image/summary.hpp"

namespace volmesh {

GreyLevelOracle::GreyLevelOracle(const Volume& volume, const GreyOracleOptions& options, const std::string& source)
    : grid_(volume.geometry()), iso_(options.iso), sign_(options.inside_above ? 1.0 : -1.0), label_(options.label) {
  // NaN voxels would make the interpolant undefined in eight cells each.
  volume.visit([&](const auto& v) {
    const auto bad = std::count_if(v.begin(), v.end(), [](auto x) { return !std::isfinite(static_cast<double>(x)); });
    if (bad) throw Error(ErrorCode::BadData, source + ": " + std::to_string(bad) + " voxels are NaN or infinite");
  });
  check_isovalue(volume, options.iso, source);
  if (options.label == 0) throw Error(ErrorCode::InvalidArgument, source + ": the object's label must not be 0 (0 is outside)");
  const VolumeSummary summary = summarize(volume, VoxelMeaning::Grey);
  outside_value_ = options.outside_value.value_or(options.inside_above ? summary.min : summary.max);
  if (sign_ * (outside_value_ - iso_) > 0)
    throw Error(ErrorCode::InvalidArgument, source + ": outside value " + std::to_string(outside_value_) +
                                                " is inside the object (" + (options.inside_above ? "above" : "below") +
                                                " isovalue " + std::to_string(iso_) + ")");
  values_.assign(grid_.node_count(), static_cast<float>(outside_value_));
  box_ = grid_.fill(volume, [&](std::size_t n, double value) {
    values_[n] = static_cast<float>(value);
    return sign_ * (value - iso_) > 0;
  });
}

Vec3 GreyLevelOracle::grid_to_world(Vec3 p) const { return grid_.to_world(p); }

double GreyLevelOracle::g_at(Vec3 p) const {
  double u[3];
  std::int64_t cell[3];
  if (!grid_.locate(p, cell, u)) return sign_ * (outside_value_ - iso_);
  const std::int64_t i = cell[0], j = cell[1], k = cell[2];
  const double x = u[0], y = u[1], z = u[2];
  const double c00 = node(i, j, k) * (1 - x) + node(i + 1, j, k) * x;
  const double c10 = node(i, j + 1, k) * (1 - x) + node(i + 1, j + 1, k) * x;
  const double c01 = node(i, j, k + 1) * (1 - x) + node(i + 1, j, k + 1) * x;
  const double c11 = node(i, j + 1, k + 1) * (1 - x) + node(i + 1, j + 1, k + 1) * x;
  return (c00 * (1 - y) + c10 * y) * (1 - z) + (c01 * (1 - y) + c11 * y) * z;
}

double GreyLevelOracle::value_at(Vec3 p) const { return iso_ + sign_ * g_at(p); }

Label GreyLevelOracle::subdomain_at(Vec3 p) const { return g_at(p) > 0 ? label_ : 0; }

void GreyLevelOracle::crossings(Vec3 a, Vec3 b, std::vector<Crossing>& out) const {
  const std::size_t first = out.size();
  double ua[3], du[3];
  grid_.to_index(a, b, ua, du);
  // Crossings this close in t are one point (a touch split by rounding, or a root on a cell face).
  const double t_tolerance = 1e-9;
  bool inside = false;
  bool started = false;
  detail::walk_cells(ua, du, grid_.nodes().data(), [&](std::int64_t i, std::int64_t j, std::int64_t k, double t_enter, double t_exit) {
    if (!started) {
      inside = g_at(a + t_enter * (b - a)) > 0;
      started = true;
    }
    const double g[8] = {node(i, j, k),     node(i + 1, j, k),     node(i, j + 1, k),     node(i + 1, j + 1, k),
                         node(i, j, k + 1), node(i + 1, j, k + 1), node(i, j + 1, k + 1), node(i + 1, j + 1, k + 1)};
    const bool all_in = std::all_of(g, g + 8, [](double v) { return v > 0; });
    const bool all_out = std::all_of(g, g + 8, [](double v) { return v <= 0; });
    // The interpolant is a convex combination of the corners: all on one side means no root in the cell.
    if (all_in || all_out) {
      if (inside != all_in) {
        // Only reachable through rounding at a face shared with the previous cell.
        detail::append_crossing(out, first, {t_enter, a + t_enter * (b - a), inside ? label_ : 0, all_in ? label_ : 0}, t_tolerance);
        inside = all_in;
      }
      return;
    }
    if (!(t_exit > t_enter)) return;
    double c[4];
    detail::trilinear_cubic(g, ua[0] + t_enter * du[0] - static_cast<double>(i), du[0], ua[1] + t_enter * du[1] - static_cast<double>(j),
                            du[1], ua[2] + t_enter * du[2] - static_cast<double>(k), du[2], c);
    const bool start_inside = c[0] > 0;
    if (start_inside != inside) {
      detail::append_crossing(out, first, {t_enter, a + t_enter * (b - a), inside ? label_ : 0, start_inside ? label_ : 0}, t_tolerance);
      inside = start_inside;
    }
    double roots[3];
    const int n = detail::sign_transitions(c, 3, 0, t_exit - t_enter, roots);
    for (int r = 0; r < n; ++r) {
      const double t = t_enter + roots[r];
      detail::append_crossing(out, first, {t, a + t * (b - a), inside ? label_ : 0, inside ? 0 : label_}, t_tolerance);
      inside = !inside;
    }
  });
}

std::vector<SurfaceSeed> GreyLevelOracle::seeds() const {
  // Node classes on the padded grid: 1 inside, 0 outside (the padding layer is outside).
  ImageGeometry nodes;
  nodes.size = grid_.nodes();
  Volume classes(nodes, ScalarType::UInt8);
  auto& c = std::get<std::vector<std::uint8_t>>(classes.storage());
  for (std::size_t n = 0; n < c.size(); ++n) c[n] = sign_ * (static_cast<double>(values_[n]) - iso_) > 0;
  return detail::grid_seeds(*this, classes, grid_.first_node(), grid_.spacing());
}

}  // namespace volmesh
