// Checks and format back ends shared by the image readers and writers (private to the image module).
#pragma once

#include <filesystem>
#include <string>

#include "volmesh/image/io.hpp"

namespace volmesh::detail {

// Refuses, before anything is allocated, a voxel buffer larger than `max_bytes` (0: physical memory).
void check_allocation(const ImageGeometry& geometry, ScalarType type, std::uint64_t max_bytes,
                      const std::string& source);

Volume read_inr(const std::filesystem::path& path, const ReadOptions& options);
void write_inr(const Volume& volume, const std::filesystem::path& path, bool gzip);

Volume read_itk(const std::filesystem::path& path, const ReadOptions& options);
void write_itk(const Volume& volume, const std::filesystem::path& path);

Volume read_dicom_series(const std::filesystem::path& folder, const ReadOptions& options, ReadNotes* notes);

}  // namespace volmesh::detail
