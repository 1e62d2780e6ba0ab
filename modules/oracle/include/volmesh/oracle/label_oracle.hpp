// The multi-label oracle over a segmentation: each label has an indicator function (1 on its voxels, 0
// elsewhere), trilinearly interpolated; the label at a point is the arg-max of the indicators (ties go to
// the smaller label, background first). Inside a voxel cell only the labels of its 8 corners compete, and
// two indicators are equal where a cubic along the segment vanishes, so crossings are exact.
//
// One layer of background surrounds the image, so every labelled region is closed.
#pragma once

#include <string>
#include <vector>

#include "volmesh/image/volume.hpp"
#include "volmesh/oracle/detail/padded_grid.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh {

struct LabelOracleOptions {
  // The labels to mesh; empty = every non-zero label of the image. Other voxels count as background (0).
  std::vector<Label> labels;
};

class LabelOracle final : public Oracle {
 public:
  // Throws BadData naming `source` for an empty label map, InvalidArgument for a floating-point image or a
  // requested label the image does not contain.
  LabelOracle(const Volume& volume, const LabelOracleOptions& options, const std::string& source);

  Label subdomain_at(Vec3 p) const override;
  void crossings(Vec3 a, Vec3 b, std::vector<Crossing>& out) const override;
  Box3 bounding_box() const override { return box_; }
  std::vector<SurfaceSeed> seeds() const override;
  std::vector<Label> labels() const override { return {label_of_class_.begin() + 1, label_of_class_.end()}; }
  Vec3 grid_to_world(Vec3 p) const override;

 private:
  std::uint16_t node(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return classes_[grid_.index(i, j, k)];
  }

  detail::PaddedGrid grid_;
  std::vector<std::uint16_t> classes_;  // padded; class 0 = background, c >= 1 = label_of_class_[c]
  std::vector<Label> label_of_class_;   // increasing label values, [0] = 0
  Box3 box_;
};

}  // namespace volmesh
