// Volume: a 3-D image in memory with its physical geometry, in the voxel type of the file it came from.
//
// Voxels are stored x-fastest: index(i, j, k) = i + size_i * (j + size_j * k). Keeping the file's type (not
// converting everything to float) keeps a uint8 label map at one byte a voxel and keeps label values exact.
#pragma once

#include <cstdint>
#include <string_view>
#include <variant>
#include <vector>

#include "volmesh/core/geometry.hpp"

namespace volmesh {

enum class ScalarType { UInt8, Int8, UInt16, Int16, UInt32, Int32, Float32, Float64 };

std::string_view to_string(ScalarType type) noexcept;  // "uint8", "int16", "float32", ...
std::size_t byte_size(ScalarType type) noexcept;
bool is_integer(ScalarType type) noexcept;

class Volume {
 public:
  using Storage = std::variant<std::vector<std::uint8_t>, std::vector<std::int8_t>, std::vector<std::uint16_t>,
                               std::vector<std::int16_t>, std::vector<std::uint32_t>, std::vector<std::int32_t>,
                               std::vector<float>, std::vector<double>>;

  Volume() = default;
  // Zero-filled voxels of `type` for `geometry` (which must be valid).
  Volume(const ImageGeometry& geometry, ScalarType type);
  // Takes ownership of `voxels`; throws Error(Internal) if their count differs from geometry.voxel_count().
  template <class T>
  Volume(const ImageGeometry& geometry, std::vector<T> voxels) : geometry_(geometry), voxels_(std::move(voxels)) {
    check_count();
  }

  const ImageGeometry& geometry() const { return geometry_; }
  void set_geometry(const ImageGeometry& geometry);  // same voxel count required
  ScalarType type() const;
  std::int64_t voxel_count() const { return geometry_.voxel_count(); }
  std::int64_t linear_index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return i + geometry_.size[0] * (j + geometry_.size[1] * k);
  }

  // Any voxel as double (exact for every stored type but the widest integers beyond 2^53).
  double value(std::int64_t linear) const;

  const Storage& storage() const { return voxels_; }
  Storage& storage() { return voxels_; }
  const void* data() const;
  void* data();

  // Calls f(const std::vector<T>&) with the typed voxels.
  template <class F>
  decltype(auto) visit(F&& f) const {
    return std::visit(std::forward<F>(f), voxels_);
  }

 private:
  void check_count() const;

  ImageGeometry geometry_;
  Storage voxels_;
};

}  // namespace volmesh
