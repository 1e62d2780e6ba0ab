#include "volmesh/image/volume.hpp"

#include <string>

#include "volmesh/core/error.hpp"

namespace volmesh {

std::string_view to_string(ScalarType type) noexcept {
  switch (type) {
    case ScalarType::UInt8: return "uint8";
    case ScalarType::Int8: return "int8";
    case ScalarType::UInt16: return "uint16";
    case ScalarType::Int16: return "int16";
    case ScalarType::UInt32: return "uint32";
    case ScalarType::Int32: return "int32";
    case ScalarType::Float32: return "float32";
    case ScalarType::Float64: return "float64";
  }
  return "unknown";
}

std::size_t byte_size(ScalarType type) noexcept {
  switch (type) {
    case ScalarType::UInt8:
    case ScalarType::Int8: return 1;
    case ScalarType::UInt16:
    case ScalarType::Int16: return 2;
    case ScalarType::UInt32:
    case ScalarType::Int32:
    case ScalarType::Float32: return 4;
    case ScalarType::Float64: return 8;
  }
  return 0;
}

bool is_integer(ScalarType type) noexcept { return type != ScalarType::Float32 && type != ScalarType::Float64; }

namespace {

// The variant's alternatives are listed in ScalarType order, so the index is the type.
Volume::Storage make_storage(ScalarType type, std::size_t count) {
  switch (type) {
    case ScalarType::UInt8: return VoxelBuffer<std::uint8_t>(std::vector<std::uint8_t>(count));
    case ScalarType::Int8: return VoxelBuffer<std::int8_t>(std::vector<std::int8_t>(count));
    case ScalarType::UInt16: return VoxelBuffer<std::uint16_t>(std::vector<std::uint16_t>(count));
    case ScalarType::Int16: return VoxelBuffer<std::int16_t>(std::vector<std::int16_t>(count));
    case ScalarType::UInt32: return VoxelBuffer<std::uint32_t>(std::vector<std::uint32_t>(count));
    case ScalarType::Int32: return VoxelBuffer<std::int32_t>(std::vector<std::int32_t>(count));
    case ScalarType::Float32: return VoxelBuffer<float>(std::vector<float>(count));
    case ScalarType::Float64: return VoxelBuffer<double>(std::vector<double>(count));
  }
  throw Error(ErrorCode::Internal, "unknown voxel type");
}

}  // namespace

Volume::Volume(const ImageGeometry& geometry, ScalarType type)
    : geometry_(geometry), voxels_(make_storage(type, static_cast<std::size_t>(geometry.voxel_count()))) {}

void Volume::set_geometry(const ImageGeometry& geometry) {
  if (geometry.voxel_count() != geometry_.voxel_count())
    throw Error(ErrorCode::Internal, "set_geometry: voxel count changes from " +
                                         std::to_string(geometry_.voxel_count()) + " to " +
                                         std::to_string(geometry.voxel_count()));
  geometry_ = geometry;
}

ScalarType Volume::type() const { return static_cast<ScalarType>(voxels_.index()); }

double Volume::value(std::int64_t linear) const {
  return std::visit([linear](const auto& v) { return static_cast<double>(v[static_cast<std::size_t>(linear)]); },
                    voxels_);
}

const void* Volume::data() const {
  return std::visit([](const auto& v) { return static_cast<const void*>(v.data()); }, voxels_);
}

void* Volume::data() {
  return std::visit([](auto& v) { return static_cast<void*>(v.data()); }, voxels_);
}

bool Volume::borrowed() const {
  return std::visit([](const auto& v) { return v.borrowed(); }, voxels_);
}

void Volume::check_count() const {
  const auto count = std::visit([](const auto& v) { return v.size(); }, voxels_);
  if (static_cast<std::int64_t>(count) != geometry_.voxel_count())
    throw Error(ErrorCode::Internal, "volume has " + std::to_string(count) + " voxels, geometry says " +
                                         std::to_string(geometry_.voxel_count()));
}

}  // namespace volmesh
