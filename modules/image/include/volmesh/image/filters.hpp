// Pre-processing a user may need before meshing. Every filter keeps the physical geometry consistent:
// a crop or pad moves the origin so that each kept voxel stays where it was in the world.
#pragma once

#include <array>
#include <cstdint>
#include <cstdint>
#include <map>

#include "volmesh/image/volume.hpp"

namespace volmesh {

// Voxel index box [lo, hi) along each axis.
struct IndexBox {
  std::array<std::int64_t, 3> lo{0, 0, 0};
  std::array<std::int64_t, 3> hi{0, 0, 0};
  bool empty() const { return lo[0] >= hi[0] || lo[1] >= hi[1] || lo[2] >= hi[2]; }
};

// The smallest box holding every voxel with value > threshold (above = true) or < threshold (above =
// false). Empty if there is none.
IndexBox object_box(const Volume& volume, double threshold, bool above);

// The voxels of `box` (clipped to the image). Throws InvalidArgument for an empty box.
Volume crop(const Volume& volume, const IndexBox& box);

// Adds `margin_vox` voxels of `value` on every side.
Volume pad(const Volume& volume, std::int64_t margin_vox, double value);

// Crops to object_box() grown by `margin_vox` on every side, padding with `outside_value` where the grown
// box leaves the image, so the object never touches the border (its surface must close inside the grid).
// Throws BadData if there is no object voxel.
Volume crop_to_object(const Volume& volume, double threshold, bool above, std::int64_t margin_vox,
                      double outside_value);

// Gaussian smoothing with standard deviation `sigma_mm` (physical units, so anisotropic voxels are handled),
// by ITK's recursive Gaussian filter. Returns float32 voxels.
Volume gaussian_smooth(const Volume& volume, double sigma_mm);

enum class Interpolation { Nearest, Linear };

// Resamples onto a grid of `spacing_mm` covering the same physical extent, with the same origin and
// direction, through ITK's ResampleImageFilter. Use Nearest for label maps. Keeps the voxel type.
Volume resample(const Volume& volume, Vec3 spacing_mm, Interpolation interpolation);

struct Components {
  Volume ids;                                   // uint32 component id per voxel
  std::map<std::int64_t, int> count_per_value;  // non-zero voxel value -> number of connected components
};

// Connected components of equal-valued voxels (face-connected, 6-neighbourhood, or 26 when `full`),
// numbered 1..N in scan order (x fastest) of their first voxel. Integer volumes only (InvalidArgument
// otherwise).
Components connected_components(const Volume& volume, bool full = false);

// The same counts (count_per_value) without the id volume: memory goes with the runs, not the voxels.
std::map<std::int64_t, int> component_counts(const Volume& volume, bool full = false);

// The same components as runs, without the id volume (4 bytes a voxel: 630 MB for a 512 x 512 x 600 CT):
// each row (fixed j, k) cut into runs of equal value, each run with its component's number.
struct ComponentRuns {
  struct Run {
    std::int32_t x0, x1;      // the run's voxels [x0, x1) of its row
    std::uint32_t component;  // 1..count, in scan order (x fastest) of the component's first voxel
  };
  std::vector<Run> runs;               // row by row (row = j + size_j * k), each row's runs left to right
  std::vector<std::size_t> row_begin;  // row r's runs are [row_begin[r], row_begin[r + 1])
  std::uint32_t count = 0;
};
ComponentRuns component_runs(const Volume& volume, bool full = false);

// What drop_small_components removed of one label.
struct DroppedComponents {
  int components = 0;
  std::int64_t voxels = 0;
};

// Noisy segmentations: every face-connected component of a non-zero value with fewer than `min_voxels`
// voxels takes the value most of its face neighbours outside it have (ties: the smaller value), as if the
// fragment had not been segmented. Integer volumes only. Returns per value what was dropped.
std::map<std::int64_t, DroppedComponents> drop_small_components(Volume& volume, std::int64_t min_voxels);

}  // namespace volmesh
