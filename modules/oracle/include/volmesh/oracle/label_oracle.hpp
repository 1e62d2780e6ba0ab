// The multi-label oracle over a segmentation: each label has an indicator function (1 on its voxels, 0
// elsewhere; optionally Gaussian-smoothed), trilinearly interpolated; the label at a point is the arg-max
// of the indicators (ties go to the smaller label, background first). Inside a voxel cell only the labels
// that win at its 8 corners compete, and two indicators are equal where a cubic along the segment
// vanishes, so crossings are exact for this interpolant.
//
// One layer of background surrounds the image, so every labelled region is closed.
#pragma once

#include <array>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "volmesh/image/volume.hpp"
#include "volmesh/oracle/detail/padded_grid.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh {

struct LabelOracleOptions {
  // The labels to mesh; empty = every non-zero label of the image. Other voxels count as background (0).
  std::vector<Label> labels;
  // Gaussian smoothing of the indicators, standard deviation in mm; 0 = none (the voxels' own labels).
  // Smoothing turns voxel staircases into smooth interfaces; a structure thinner than about sigma may
  // vanish. Each label's smoothed indicator is stored only over its box grown by 3 sigma.
  double smooth_sigma_mm = 0;
  // Each label's volume the volume of its voxels: the arg-max takes a constant offset per label (the
  // background's 0), found by damped Newton steps on the labels' volumes. The interpolant rounds off convex
  // edges and corners and fills concave ones; a thin structure, all edges, loses volume (JHU's thinnest
  // tracts 2.2%; smoothing takes more). Offsets stay within +-kMaxVolumeOffset, so no interface moves by
  // more than an eighth of a voxel and, without smoothing, no node changes label (with it, nodes whose
  // smoothed indicators nearly tie follow the arg-max); a label too small to be restored within that
  // keeps the bound.
  bool preserve_volumes = false;
};

// The largest volume offset: a planar interface moves by half the offset difference of its two labels, in
// voxels.
inline constexpr double kMaxVolumeOffset = 0.125;

// The labels to mesh, in class order: [0] = background, then the chosen labels increasing. `present` are
// the non-zero label values the image holds. Throws BadData naming `source` if nothing is left to mesh,
// InvalidArgument for a requested label that is 0 or absent, or for more than 65534 labels. Shared by the
// dense and sparse label oracles so both number classes (and so break ties) the same way.
std::vector<Label> label_classes(const std::vector<Label>& present, const LabelOracleOptions& options, const std::string& source);

class LabelOracle final : public Oracle {
 public:
  // Throws BadData naming `source` for an empty label map, InvalidArgument for a floating-point image or a
  // requested label the image does not contain.
  LabelOracle(const Volume& volume, const LabelOracleOptions& options, const std::string& source);

  Label subdomain_at(Vec3 p) const override;
  void crossings(Vec3 a, Vec3 b, std::vector<Crossing>& out) const override;
  Box3 bounding_box() const override { return box_; }
  std::vector<SurfaceSeed> seeds() const override;
  ComponentCensus component_census(const KeepComponent& keep, int volume_samples = 0) const override;
  std::vector<Label> labels() const override { return {label_of_class_.begin() + 1, label_of_class_.end()}; }
  Vec3 grid_to_world(Vec3 p) const override;

  // Smoothed indicator values kept in memory (0 without smoothing): the memory cost of smoothing.
  std::size_t stored_indicator_values() const;
  // The volume offset of each label (preserve_volumes), empty without; and how far each label's volume
  // (by 64 lattice points in each cell it shares) is from its voxels' volume after them, relative.
  const std::map<Label, double>& volume_offsets() const { return volume_offsets_; }
  const std::map<Label, double>& volume_errors() const { return volume_errors_; }

 private:
  // The node classes over the labels' box grown by one node, and the grid point of its first node.
  std::pair<Volume, Vec3> node_classes() const;
  std::uint16_t node(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return classes_[grid_.index(i, j, k)];
  }

  // A smoothed indicator over a box of padded nodes; `outside` beyond it.
  struct Crop {
    std::array<std::int64_t, 3> lo{}, size{};
    std::vector<float> values;
    float outside = 0;
    double at(std::int64_t i, std::int64_t j, std::int64_t k) const {
      i -= lo[0], j -= lo[1], k -= lo[2];
      if (i < 0 || j < 0 || k < 0 || i >= size[0] || j >= size[1] || k >= size[2]) return outside;
      return values[static_cast<std::size_t>(i + size[0] * (j + size[1] * k))];
    }
  };
  void smooth(double sigma_mm);
  // f(index in crop, index in the background's crop, padded node index) for every node of a smoothed crop.
  template <class F>
  void for_each_node_of(const Crop& crop, F&& f) const;
  void classify_nodes(const std::vector<double>& offsets);
  void preserve_volumes(const std::vector<double>& target_mm3);
  // The cells of the labels' box: the volume of those whose 8 nodes have one class, per class, and the
  // first node of the others (`mixed`), which the volumes sample.
  struct CellSplit {
    std::vector<double> uniform_mm3;
    std::vector<std::size_t> mixed;
  };
  CellSplit split_cells() const;
  // Adds `sign` times each class's volume in the mixed cell at node n (mm3), for the indicators (smoothed
  // or not) plus `offsets`, by the `points` points of the cell's shifted lattice (detail::lattice_point:
  // a regular grid of samples would not see a planar interface that an offset moves by less than its
  // spacing). With `gain`, also adds sign times the volume each class would win were its offset alone kSlopeOffset
  // higher, per unit offset: the diagonal of the volumes' Jacobian.
  void add_cell_volume(std::size_t n, int points, const std::vector<double>& offsets, double sign, std::vector<double>& volume,
                       std::vector<double>* gain = nullptr) const;
  // Class c's indicator at the 8 corners of cell (i, j, k), for the cell templates: smoothed or not, plus
  // the class's volume offset.
  auto indicators(const std::vector<double>& offsets) const {
    return [this, &offsets](std::uint16_t c, std::int64_t i, std::int64_t j, std::int64_t k, const std::uint16_t* corners, double out[8]) {
      if (smoothed_.empty()) {
        for (int d = 0; d < 8; ++d) out[d] = corners[d] == c;
      } else {
        const Crop& crop = smoothed_[c];
        for (int d = 0; d < 8; ++d) out[d] = crop.at(i + (d & 1), j + ((d >> 1) & 1), k + (d >> 2));
      }
      if (!offsets.empty())
        for (int d = 0; d < 8; ++d) out[d] += offsets[c];
    };
  }

  detail::PaddedGrid grid_;
  std::vector<std::uint16_t> classes_;  // padded; class 0 = background, c >= 1 = label_of_class_[c]
  std::vector<Crop> smoothed_;          // per class (background first); empty without smoothing
  std::vector<double> offsets_;         // per class (background 0); empty without preserve_volumes
  std::vector<Label> label_of_class_;   // increasing label values, [0] = 0
  std::map<Label, double> volume_offsets_, volume_errors_;
  Box3 box_;
};

}  // namespace volmesh
