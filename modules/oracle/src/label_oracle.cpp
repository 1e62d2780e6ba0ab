#include "volmesh/oracle/label_oracle.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "dda.hpp"
#include "roots.hpp"
#include "seeds.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/image/summary.hpp"

namespace volmesh {

LabelOracle::LabelOracle(const Volume& volume, const LabelOracleOptions& options, const std::string& source)
    : grid_(volume.geometry()) {
  check_label_map(volume, source);
  const VolumeSummary summary = summarize(volume, VoxelMeaning::Labels);
  std::vector<Label> chosen = options.labels;
  if (chosen.empty())
    for (const LabelInfo& l : summary.labels)
      if (l.value != 0) chosen.push_back(static_cast<Label>(l.value));
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  for (Label l : chosen) {
    const bool present = std::any_of(summary.labels.begin(), summary.labels.end(), [l](const LabelInfo& i) { return i.value == l; });
    if (l == 0 || !present)
      throw Error(ErrorCode::InvalidArgument, source + ": label " + std::to_string(l) + (l == 0 ? " is the background" : " does not occur in the image"));
  }
  if (chosen.size() >= 65535) throw Error(ErrorCode::InvalidArgument, source + ": more than 65534 labels");
  label_of_class_.push_back(0);
  label_of_class_.insert(label_of_class_.end(), chosen.begin(), chosen.end());
  std::map<std::int64_t, std::uint16_t> class_of;
  for (std::size_t c = 1; c < label_of_class_.size(); ++c) class_of[label_of_class_[c]] = static_cast<std::uint16_t>(c);

  classes_.assign(grid_.node_count(), 0);
  box_ = grid_.fill(volume, [&](std::size_t n, double value) {
    const auto it = value == 0 ? class_of.end() : class_of.find(static_cast<std::int64_t>(value));
    if (it == class_of.end()) return false;
    classes_[n] = it->second;
    return true;
  });
}

Vec3 LabelOracle::grid_to_world(Vec3 p) const { return grid_.to_world(p); }

std::uint16_t LabelOracle::argmax(const std::uint16_t corners[8], double x, double y, double z) {
  double w[8];
  detail::trilinear_weights(x, y, z, w);
  std::uint16_t best = corners[0];
  double best_weight = -1;
  for (int c = 0; c < 8; ++c) {
    double weight = 0;
    for (int d = 0; d < 8; ++d) weight += corners[d] == corners[c] ? w[d] : 0;
    if (weight > best_weight || (weight == best_weight && corners[c] < best)) {
      best = corners[c];
      best_weight = weight;
    }
  }
  return best;
}

Label LabelOracle::subdomain_at(Vec3 p) const {
  double u[3];
  std::int64_t cell[3];
  if (!grid_.locate(p, cell, u)) return 0;
  const std::int64_t i = cell[0], j = cell[1], k = cell[2];
  const std::uint16_t corners[8] = {node(i, j, k),     node(i + 1, j, k),     node(i, j + 1, k),     node(i + 1, j + 1, k),
                                    node(i, j, k + 1), node(i + 1, j, k + 1), node(i, j + 1, k + 1), node(i + 1, j + 1, k + 1)};
  return label_of_class_[argmax(corners, u[0], u[1], u[2])];
}

void LabelOracle::crossings(Vec3 a, Vec3 b, std::vector<Crossing>& out) const {
  const std::size_t first = out.size();
  double ua[3], du[3];
  grid_.to_index(a, b, ua, du);
  const double t_tolerance = 1e-9;
  std::uint16_t current = 0;
  bool started = false;
  const auto add = [&](double t, std::uint16_t from, std::uint16_t to) {
    detail::append_crossing(out, first, {t, a + t * (b - a), label_of_class_[from], label_of_class_[to]}, t_tolerance);
  };
  detail::walk_cells(ua, du, grid_.nodes().data(), [&](std::int64_t i, std::int64_t j, std::int64_t k, double t_enter, double t_exit) {
    const std::uint16_t corners[8] = {node(i, j, k),     node(i + 1, j, k),     node(i, j + 1, k),     node(i + 1, j + 1, k),
                                      node(i, j, k + 1), node(i + 1, j, k + 1), node(i, j + 1, k + 1), node(i + 1, j + 1, k + 1)};
    const double X0 = ua[0] + t_enter * du[0] - static_cast<double>(i), Y0 = ua[1] + t_enter * du[1] - static_cast<double>(j),
                 Z0 = ua[2] + t_enter * du[2] - static_cast<double>(k);
    std::uint16_t here = argmax(corners, std::clamp(X0, 0.0, 1.0), std::clamp(Y0, 0.0, 1.0), std::clamp(Z0, 0.0, 1.0));
    if (!started) {
      current = here;
      started = true;
    } else if (here != current) {
      add(t_enter, current, here);  // rounding at a face shared with the previous cell
      current = here;
    }
    if (std::all_of(corners, corners + 8, [&](std::uint16_t c) { return c == corners[0]; }) || !(t_exit > t_enter)) return;

    // From the current arg-max, the next change is the earliest point where another corner label's
    // indicator overtakes the current one's: a sign transition of the cubic I_other - I_current.
    double s = 0;
    const double length = t_exit - t_enter;
    for (int guard = 0; guard < 16; ++guard) {
      double best_s = length;
      std::uint16_t best = current;
      for (int c = 0; c < 8; ++c) {
        const std::uint16_t other = corners[c];
        if (other == current || std::find(corners, corners + c, other) != corners + c) continue;
        double g[8], poly[4], roots[3];
        for (int d = 0; d < 8; ++d) g[d] = (corners[d] == other) - (corners[d] == current);
        detail::trilinear_cubic(g, X0, du[0], Y0, du[1], Z0, du[2], poly);
        // Only changes after s, the point reached so far in this cell.
        const int n = detail::sign_transitions(poly, 3, s, length, roots);
        for (int r = 0; r < n; ++r) {
          // A transition upward (other overtakes): the polynomial is positive just after the root.
          const double after = std::min(roots[r] + 1e-9 * length, length);
          if (detail::evaluate(poly, 3, after) > 0 && roots[r] < best_s) {
            best_s = roots[r];
            best = other;
          }
        }
      }
      if (best == current) break;
      // Several labels may overtake at once: the arg-max just after the point decides.
      const double probe = std::min(best_s + 1e-9 * length, length);
      const std::uint16_t next = argmax(corners, std::clamp(X0 + probe * du[0], 0.0, 1.0), std::clamp(Y0 + probe * du[1], 0.0, 1.0),
                                        std::clamp(Z0 + probe * du[2], 0.0, 1.0));
      add(t_enter + best_s, current, next == current ? best : next);
      current = next == current ? best : next;
      s = best_s + 1e-12 * length;
    }
  });
}

std::vector<SurfaceSeed> LabelOracle::seeds() const {
  ImageGeometry nodes;
  nodes.size = grid_.nodes();
  std::vector<std::uint16_t> classes = classes_;
  return detail::grid_seeds(*this, Volume(nodes, std::move(classes)), grid_.first_node(), grid_.spacing());
}

}  // namespace volmesh
