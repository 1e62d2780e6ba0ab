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
    : geometry_(volume.geometry()), iso_(options.iso), sign_(options.inside_above ? 1.0 : -1.0), label_(options.label) {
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
  for (int a = 0; a < 3; ++a) {
    nodes_[a] = geometry_.size[a] + 2;
    inverse_spacing_[a] = 1.0 / geometry_.spacing_mm[a];
  }
  values_.assign(static_cast<std::size_t>(nodes_[0] * nodes_[1] * nodes_[2]), static_cast<float>(outside_value_));
  std::int64_t lo[3] = {nodes_[0], nodes_[1], nodes_[2]}, hi[3] = {-1, -1, -1};
  volume.visit([&](const auto& v) {
    std::size_t n = 0;
    for (std::int64_t k = 0; k < geometry_.size[2]; ++k)
      for (std::int64_t j = 0; j < geometry_.size[1]; ++j)
        for (std::int64_t i = 0; i < geometry_.size[0]; ++i, ++n) {
          const double value = static_cast<double>(v[n]);
          values_[static_cast<std::size_t>(i + 1 + nodes_[0] * (j + 1 + nodes_[1] * (k + 1)))] = static_cast<float>(value);
          if (sign_ * (value - iso_) > 0) {
            const std::int64_t index[3] = {i, j, k};
            for (int a = 0; a < 3; ++a) {
              lo[a] = std::min(lo[a], index[a]);
              hi[a] = std::max(hi[a], index[a]);
            }
          }
        }
  });
  // The object lies within one voxel of its inside voxels (the interpolant is a convex combination).
  for (int a = 0; a < 3; ++a) {
    box_.lo[a] = static_cast<double>(lo[a] - 1) * geometry_.spacing_mm[a];
    box_.hi[a] = static_cast<double>(hi[a] + 1) * geometry_.spacing_mm[a];
  }
}

Vec3 GreyLevelOracle::grid_to_world(Vec3 p) const { return geometry_.origin_mm + geometry_.direction * p; }

double GreyLevelOracle::g_at(Vec3 p) const {
  // Shifted index: padded node 0 is the image's index -1.
  double u[3];
  std::int64_t cell[3];
  for (int a = 0; a < 3; ++a) {
    u[a] = p[a] * inverse_spacing_[a] + 1;
    if (!(u[a] >= 0 && u[a] <= static_cast<double>(nodes_[a] - 1))) return sign_ * (outside_value_ - iso_);
    cell[a] = std::min(static_cast<std::int64_t>(u[a]), nodes_[a] - 2);
    u[a] -= static_cast<double>(cell[a]);
  }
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
  for (int axis = 0; axis < 3; ++axis) {
    ua[axis] = a[axis] * inverse_spacing_[axis] + 1;
    du[axis] = (b[axis] - a[axis]) * inverse_spacing_[axis];
  }
  // Crossings this close in t are one point (a touch split by rounding, or a root on a cell face).
  const double t_tolerance = 1e-9;
  bool inside = false;
  bool started = false;
  detail::walk_cells(ua, du, nodes_.data(), [&](std::int64_t i, std::int64_t j, std::int64_t k, double t_enter, double t_exit) {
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
  nodes.size = nodes_;
  Volume classes(nodes, ScalarType::UInt8);
  auto& c = std::get<std::vector<std::uint8_t>>(classes.storage());
  for (std::size_t n = 0; n < c.size(); ++n) c[n] = sign_ * (static_cast<double>(values_[n]) - iso_) > 0;
  return detail::grid_seeds(*this, classes, -1.0 * geometry_.spacing_mm, geometry_.spacing_mm);
}

}  // namespace volmesh
