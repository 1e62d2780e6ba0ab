// The grey-level oracle: the object is where the trilinear interpolant f of the voxel values is above (or
// below) an isovalue. Crossings are the exact roots of f - iso along a segment: inside each voxel cell the
// restriction of f to a line is a cubic polynomial, solved on the cell's piece of the segment.
//
// The image is surrounded by one layer of voxels of `outside_value`, so f is continuous everywhere and the
// surface closes even where the object touches the image border; beyond that layer f = outside_value.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "volmesh/image/volume.hpp"
#include "volmesh/oracle/detail/padded_grid.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh {

struct GreyOracleOptions {
  double iso = 0;                       // isovalue, in the image's units (HU for CT)
  bool inside_above = true;             // object = {f > iso} (true) or {f < iso} (false)
  std::optional<double> outside_value;  // value beyond the image; default: the image's min (max if below)
  Label label = 1;                      // label of the object's tets
};

// Checks `options` against an image whose values span [min, max] and returns the outside value to use:
// throws InvalidArgument naming `source` if iso is not strictly inside the range, the label is 0, or the
// outside value lies on the object's side of iso. Shared by the dense and sparse grey-level oracles.
double resolve_outside_value(double min, double max, const GreyOracleOptions& options, const std::string& source);

class GreyLevelOracle final : public Oracle {
 public:
  // Throws InvalidArgument naming `source` if iso is outside the image's value range or the outside value
  // is on the object's side of iso.
  GreyLevelOracle(const Volume& volume, const GreyOracleOptions& options, const std::string& source);

  Label subdomain_at(Vec3 p) const override;
  void crossings(Vec3 a, Vec3 b, std::vector<Crossing>& out) const override;
  Box3 bounding_box() const override { return box_; }
  std::vector<SurfaceSeed> seeds() const override;
  ComponentCensus component_census(const KeepComponent& keep, int volume_samples = 0) const override;
  std::vector<Label> labels() const override { return {label_}; }
  Vec3 grid_to_world(Vec3 p) const override;

  // The interpolant f at a grid-frame point.
  double value_at(Vec3 p) const;
  double iso() const { return iso_; }

 private:
  // The node classes (1 inside) over the object's box grown by one node, and the grid point of its first
  // node.
  std::pair<Volume, Vec3> node_classes() const;
  // g = (f - iso) on the object side, positive inside; at padded node (i, j, k).
  double node(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return sign_ * (static_cast<double>(values_[grid_.index(i, j, k)]) - iso_);
  }
  double g_at(Vec3 p) const;
  // Cell (i, j, k) (corners (i..i+1, j..j+1, k..k+1)): +1 all corners inside, -1 all outside, 0 neither.
  int uniform(std::int64_t i, std::int64_t j, std::int64_t k) const {
    const std::size_t bit = static_cast<std::size_t>(i) + 64 * (row_words_ * static_cast<std::size_t>(j + grid_.nodes()[1] * k));
    const std::uint64_t mask = std::uint64_t{1} << (bit % 64);
    if (mixed_[bit / 64] & mask) return 0;
    return inside_[bit / 64] & mask ? 1 : -1;
  }
  void classify_cells();

  detail::PaddedGrid grid_;
  std::vector<float> values_;  // padded voxel values, x fastest
  // Bitmaps by padded node, each (j, k) row padded to whole words: the node is inside (g > 0); the cell
  // whose lowest corner it is has corners on both sides. A segment's walk reads one bit for most cells
  // instead of their 8 corners (the crossings were 8% of a skull-S run, perf).
  std::size_t row_words_ = 0;
  std::vector<std::uint64_t> inside_, mixed_;
  double iso_ = 0, sign_ = 1, outside_value_ = 0;
  Label label_ = 1;
  Box3 box_;
};

}  // namespace volmesh
