// The oracle of an image, built the same way for `volmesh mesh` and `volmesh stats --image` (private to
// the pipeline module).
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "volmesh/image/volume.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh::detail {

enum class SparseMode { Auto, On, Off };

struct ImageOracleOptions {
  std::optional<double> iso;  // grey level at this isovalue; unset: a label map
  bool inside_above = true;
  std::vector<Label> labels;  // label maps: which labels (empty: all non-zero)
  double smooth_sigma_mm = 0;
  bool preserve_volumes = false;  // label maps: LabelOracleOptions::preserve_volumes (the dense oracle only)
  // On: the OpenVDB oracle (memory follows the object, not the box; the same answers); Off: the dense
  // one; Auto: sparse for images of 2^26 voxels or more of which under a tenth is object, unless smoothing
  // is asked for (the sparse label oracle has none).
  SparseMode sparse = SparseMode::Off;
};

// Whether `path` names an OpenVDB file (.vdb, any case): read with oracle_vdb, never as a dense image.
bool is_vdb_file(const std::filesystem::path& path);

// `chose_sparse`, when given, tells which oracle was built. Takes the image: the dense grey-level oracle
// keeps it as it is (move it in); the others build their own storage from it.
std::unique_ptr<Oracle> make_image_oracle(Volume volume, const ImageOracleOptions& options, const std::string& source,
                                          bool* chose_sparse = nullptr);

// The distance from world point `p` to the oracle's boundary (any label change), searched along 13 lines
// through p: the 3 axes, 6 face diagonals and 4 body diagonals of the image grid, out to `radius_mm` each
// way. The nearest change on any line: never below the true distance, above it by a few percent where the
// surface normal falls between the lines; `radius_mm` where no line meets the boundary.
double surface_distance(const Oracle& oracle, const ImageGeometry& geometry, Vec3 p, double radius_mm);

}  // namespace volmesh::detail
