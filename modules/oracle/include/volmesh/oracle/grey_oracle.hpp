// The grey-level oracle: the object is where the trilinear interpolant f of the voxel values is above (or
// below) an isovalue. Crossings are the exact roots of f - iso along a segment: inside each voxel cell the
// restriction of f to a line is a cubic polynomial, solved on the cell's piece of the segment.
//
// The image is surrounded by one layer of voxels of `outside_value`, so f is continuous everywhere and the
// surface closes even where the object touches the image border; beyond that layer f = outside_value.
//
// The oracle keeps the image it is given in the image's own voxel type (an int16 CT stays 2 bytes a voxel;
// a float copy would triple the memory of a 300 MiB scan) and reads the padding layer as the outside value
// without storing it; beside the image it holds two bits per node.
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
  // Takes the image (move it in: no copy; a borrowed image stays borrowed). Throws InvalidArgument naming
  // `source` if iso is outside the image's value range or the outside value is on the object's side of iso,
  // BadData if a voxel is NaN or infinite.
  GreyLevelOracle(Volume volume, const GreyOracleOptions& options, const std::string& source);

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
  // Calls f(node) with node(i, j, k) = g = sign (f - iso), positive inside, at padded node (i, j, k): the
  // voxel's value, or the outside value in the padding layer; typed once per call, not per node.
  template <class F>
  decltype(auto) with_nodes(F&& f) const {
    return volume_.visit([&](const auto& voxels) {
      const auto* v = voxels.data();
      const auto& size = volume_.geometry().size;
      const std::int64_t nx = size[0], ny = size[1], nz = size[2];
      const double g_outside = sign_ * (outside_value_ - iso_), sign = sign_, iso = iso_;
      return f([v, nx, ny, nz, g_outside, sign, iso](std::int64_t i, std::int64_t j, std::int64_t k) {
        const std::int64_t x = i - 1, y = j - 1, z = k - 1;
        if (static_cast<std::uint64_t>(x) >= static_cast<std::uint64_t>(nx) || static_cast<std::uint64_t>(y) >= static_cast<std::uint64_t>(ny) ||
            static_cast<std::uint64_t>(z) >= static_cast<std::uint64_t>(nz))
          return g_outside;
        return sign * (static_cast<double>(v[x + nx * (y + ny * z)]) - iso);
      });
    });
  }
  // Whether padded node (i, j, k) is inside (g > 0), from the bitmap.
  bool inside_node(std::int64_t i, std::int64_t j, std::int64_t k) const {
    const std::size_t bit = static_cast<std::size_t>(i) + 64 * (row_words_ * static_cast<std::size_t>(j + grid_.nodes()[1] * k));
    return (inside_[bit / 64] >> (bit % 64)) & 1;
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
  Volume volume_;  // the image, in its file's voxel type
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
