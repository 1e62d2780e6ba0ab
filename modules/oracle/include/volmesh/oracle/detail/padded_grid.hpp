// The node grid of the image oracles: the image's voxel centres plus one padding layer on each side, so the
// interpolants are continuous and every object closes inside the grid (an implementation detail of
// GreyLevelOracle and LabelOracle, public only because they hold one).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "volmesh/image/volume.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh::detail {

class PaddedGrid {
 public:
  explicit PaddedGrid(const ImageGeometry& geometry) : geometry_(geometry) {
    for (int a = 0; a < 3; ++a) {
      nodes_[a] = geometry.size[a] + 2;
      inverse_spacing_[a] = 1.0 / geometry.spacing_mm[a];
    }
  }

  const std::array<std::int64_t, 3>& nodes() const { return nodes_; }
  std::size_t node_count() const { return static_cast<std::size_t>(nodes_[0] * nodes_[1] * nodes_[2]); }
  std::size_t index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return static_cast<std::size_t>(i + nodes_[0] * (j + nodes_[1] * k));
  }
  // Grid-frame position of padded node (0, 0, 0), the image's voxel (-1, -1, -1).
  Vec3 first_node() const { return -1.0 * geometry_.spacing_mm; }
  Vec3 spacing() const { return geometry_.spacing_mm; }
  Vec3 to_world(Vec3 p) const { return geometry_.origin_mm + geometry_.direction * p; }

  // The padded nodes [lo, hi] (inclusive) around a grid-frame box, grown by one node and clipped to the
  // grid: where an object inside `box` has all its boundary cells.
  std::array<std::array<std::int64_t, 3>, 2> node_range(const Box3& box) const {
    std::array<std::array<std::int64_t, 3>, 2> r;
    for (int a = 0; a < 3; ++a) {
      r[0][a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(box.lo[a] * inverse_spacing_[a])), 0, nodes_[a] - 1);
      r[1][a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil(box.hi[a] * inverse_spacing_[a])) + 2, 0, nodes_[a] - 1);
    }
    return r;
  }

  // Padded-index coordinates of the segment a + t (b - a): ua + t du.
  void to_index(Vec3 a, Vec3 b, double ua[3], double du[3]) const {
    for (int axis = 0; axis < 3; ++axis) {
      ua[axis] = a[axis] * inverse_spacing_[axis] + 1;
      du[axis] = (b[axis] - a[axis]) * inverse_spacing_[axis];
    }
  }

  // The cell holding grid-frame point p and p's coordinates in it; false beyond the padded grid.
  bool locate(Vec3 p, std::int64_t cell[3], double u[3]) const {
    for (int a = 0; a < 3; ++a) {
      u[a] = p[a] * inverse_spacing_[a] + 1;
      if (!(u[a] >= 0 && u[a] <= static_cast<double>(nodes_[a] - 1))) return false;
      cell[a] = std::min(static_cast<std::int64_t>(u[a]), nodes_[a] - 2);
      u[a] -= static_cast<double>(cell[a]);
    }
    return true;
  }

  // Calls store(padded_index, voxel_value) for every image voxel; store returns whether the voxel belongs
  // to the object. Returns the grid-frame box of the object voxels grown by one voxel, which holds the
  // whole object: the interpolants are convex combinations of their cell's corners.
  template <class Store>
  Box3 fill(const Volume& volume, Store&& store) const {
    std::int64_t lo[3] = {nodes_[0], nodes_[1], nodes_[2]}, hi[3] = {-1, -1, -1};
    volume.visit([&](const auto& v) {
      std::size_t n = 0;
      for (std::int64_t k = 0; k < geometry_.size[2]; ++k)
        for (std::int64_t j = 0; j < geometry_.size[1]; ++j)
          for (std::int64_t i = 0; i < geometry_.size[0]; ++i, ++n) {
            if (!store(index(i + 1, j + 1, k + 1), static_cast<double>(v[n]))) continue;
            const std::int64_t at[3] = {i, j, k};
            for (int a = 0; a < 3; ++a) {
              lo[a] = std::min(lo[a], at[a]);
              hi[a] = std::max(hi[a], at[a]);
            }
          }
    });
    Box3 box;
    for (int a = 0; a < 3; ++a) {
      box.lo[a] = static_cast<double>(lo[a] - 1) * geometry_.spacing_mm[a];
      box.hi[a] = static_cast<double>(hi[a] + 1) * geometry_.spacing_mm[a];
    }
    return box;
  }

 private:
  ImageGeometry geometry_;
  std::array<std::int64_t, 3> nodes_{};
  Vec3 inverse_spacing_;
};

}  // namespace volmesh::detail
