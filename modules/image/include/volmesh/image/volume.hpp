// Volume: a 3-D image in memory with its physical geometry, in the voxel type of the file it came from.
//
// Voxels are stored x-fastest: index(i, j, k) = i + size_i * (j + size_j * k). Keeping the file's type (not
// converting everything to float) keeps a uint8 label map at one byte a voxel and keeps label values exact.
// A volume either owns its voxels or borrows them from memory its caller keeps alive (a numpy array handed
// to the Python module): borrowing is read-only, and the first write through a borrowed buffer copies it.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string_view>
#include <variant>
#include <vector>

#include "volmesh/core/geometry.hpp"

namespace volmesh {

enum class ScalarType { UInt8, Int8, UInt16, Int16, UInt32, Int32, Float32, Float64 };

std::string_view to_string(ScalarType type) noexcept;  // "uint8", "int16", "float32", ...
std::size_t byte_size(ScalarType type) noexcept;
bool is_integer(ScalarType type) noexcept;

// The voxels of one type: an owned vector, or a read-only view of memory kept alive by `keep_alive`. Reads
// look the same either way (a contiguous range: data, size, begin/end, []); the non-const accessors first
// copy a borrowed buffer into an owned one (copy on write), so code that edits voxels never writes into
// the lender's memory.
template <class T>
class VoxelBuffer {
 public:
  using value_type = T;
  VoxelBuffer() = default;
  VoxelBuffer(std::vector<T> owned) : owned_(std::move(owned)) {}  // NOLINT: a vector is a buffer
  VoxelBuffer(const T* data, std::size_t size, std::shared_ptr<const void> keep_alive)
      : view_(data), size_(size), keep_alive_(std::move(keep_alive)) {}

  bool borrowed() const { return view_ != nullptr; }
  std::size_t size() const { return borrowed() ? size_ : owned_.size(); }
  bool empty() const { return size() == 0; }
  const T* data() const { return borrowed() ? view_ : owned_.data(); }
  const T* begin() const { return data(); }
  const T* end() const { return data() + size(); }
  const T& operator[](std::size_t i) const { return data()[i]; }
  T* data() { return own().data(); }
  T* begin() { return data(); }
  T* end() { return data() + size(); }
  T& operator[](std::size_t i) { return data()[i]; }
  friend bool operator==(const VoxelBuffer& a, const VoxelBuffer& b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin());
  }
  // The voxels as a vector: moved out of an owned buffer, copied from a borrowed one.
  std::vector<T> to_vector() && {
    own();
    return std::move(owned_);
  }

 private:
  std::vector<T>& own() {
    if (borrowed()) {
      owned_.assign(view_, view_ + size_);
      view_ = nullptr;
      size_ = 0;
      keep_alive_.reset();
    }
    return owned_;
  }

  std::vector<T> owned_;
  const T* view_ = nullptr;
  std::size_t size_ = 0;
  std::shared_ptr<const void> keep_alive_;
};

class Volume {
 public:
  using Storage = std::variant<VoxelBuffer<std::uint8_t>, VoxelBuffer<std::int8_t>, VoxelBuffer<std::uint16_t>,
                               VoxelBuffer<std::int16_t>, VoxelBuffer<std::uint32_t>, VoxelBuffer<std::int32_t>,
                               VoxelBuffer<float>, VoxelBuffer<double>>;

  Volume() = default;
  // Zero-filled voxels of `type` for `geometry` (which must be valid).
  Volume(const ImageGeometry& geometry, ScalarType type);
  // Takes ownership of `voxels`; throws Error(Internal) if their count differs from geometry.voxel_count().
  template <class T>
  Volume(const ImageGeometry& geometry, std::vector<T> voxels) : geometry_(geometry), voxels_(VoxelBuffer<T>(std::move(voxels))) {
    check_count();
  }
  // Borrows `geometry.voxel_count()` voxels at `voxels` (x-fastest), kept alive by `keep_alive`: no copy.
  template <class T>
  static Volume borrow(const ImageGeometry& geometry, const T* voxels, std::shared_ptr<const void> keep_alive) {
    Volume v;
    v.geometry_ = geometry;
    v.voxels_ = VoxelBuffer<T>(voxels, static_cast<std::size_t>(geometry.voxel_count()), std::move(keep_alive));
    return v;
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

  // Whether the voxels are borrowed (Volume::borrow) rather than owned.
  bool borrowed() const;

  // Calls f(const VoxelBuffer<T>&) with the typed voxels.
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
