#include "volmesh/oracle/label_oracle.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "volmesh/oracle/detail/cell_oracles.hpp"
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

Label LabelOracle::subdomain_at(Vec3 p) const {
  return label_of_class_[detail::label_class_at(grid_, [this](std::int64_t i, std::int64_t j, std::int64_t k) { return node(i, j, k); }, p)];
}

void LabelOracle::crossings(Vec3 a, Vec3 b, std::vector<Crossing>& out) const {
  detail::label_crossings(grid_, [this](std::int64_t i, std::int64_t j, std::int64_t k) { return node(i, j, k); },
                          label_of_class_, a, b, out);
}

std::vector<SurfaceSeed> LabelOracle::seeds() const {
  ImageGeometry nodes;
  nodes.size = grid_.nodes();
  std::vector<std::uint16_t> classes = classes_;
  return detail::grid_seeds(*this, Volume(nodes, std::move(classes)), grid_.first_node(), grid_.spacing());
}

}  // namespace volmesh
