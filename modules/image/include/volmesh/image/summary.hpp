// What an image holds, and the checks that decide whether it can be meshed.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "volmesh/image/volume.hpp"

namespace volmesh {

// How to read the voxel values: grey levels meshed at an isovalue, or a label map (one tissue per value).
enum class VoxelMeaning { Auto, Grey, Labels };

// Auto's rule: an integer image with at most this many distinct values is a label map. CT and MR have
// thousands of distinct values; segmentations rarely more than a few hundred.
constexpr int kMaxAutoLabels = 256;

struct LabelInfo {
  std::int64_t value = 0;   // the image's own label value
  std::int64_t voxels = 0;  // how many voxels carry it
  int components = 0;       // face-connected components (0 for the background value 0; -1: not computed, .vdb files)
};

struct VolumeSummary {
  ImageGeometry geometry;
  ScalarType type = ScalarType::UInt8;
  double min = 0, max = 0;
  bool is_label_map = false;
  std::vector<LabelInfo> labels;  // label maps only, by increasing value, including 0 if present
};

// Voxel count per value of an integer image (no connected components: cheap).
std::map<std::int64_t, std::int64_t> label_voxel_counts(const Volume& volume);

// Throws InvalidArgument when `meaning` is Labels for a floating-point image.
VolumeSummary summarize(const Volume& volume, VoxelMeaning meaning);

// Throws BadData naming `source`, how many voxels and the first one's index, if any voxel is NaN or infinite.
void check_finite(const Volume& volume, const std::string& source);

// Throws InvalidArgument naming `source` unless min < iso < max: an isovalue outside the range gives an
// empty or full object and no surface.
void check_isovalue(const Volume& volume, double iso, const std::string& source);
// The same check for an image known by its value range (a sparse grid, say).
void check_isovalue(double min, double max, double iso, const std::string& source);

// Throws BadData naming `source` for a label map whose voxels are all 0 (nothing to mesh), InvalidArgument for
// a floating-point image.
void check_label_map(const Volume& volume, const std::string& source);
// Its first check alone, on the voxel type (an image read in slabs): InvalidArgument for floating point.
void check_label_type(ScalarType type, const std::string& source);

}  // namespace volmesh
