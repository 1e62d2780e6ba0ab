// Checks and format back ends shared by the image readers and writers (private to the image module).
#pragma once

#include <zlib.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "volmesh/image/io.hpp"

namespace volmesh::detail {

// Refuses, before anything is allocated, a voxel buffer larger than `max_bytes` (0: physical memory).
void check_allocation(const ImageGeometry& geometry, ScalarType type, std::uint64_t max_bytes,
                      const std::string& source);

// How a file stores its voxel bytes, for check_stored_bytes.
enum class StoredAs {
  Raw,      // byte for byte
  Deflate,  // gzip or zlib: deflate expands at most 1032:1 (a 258-byte match in 2 bits), so a stream holds
            // at most 1032 bytes per stored byte
  Hex,      // two hex digits per byte
  Text,     // numbers separated by white space: at least two characters per voxel but the last
};

// Refuses, before anything is allocated, a header that announces more voxel bytes (`claimed_bytes`, voxels
// of `voxel_width` bytes) than the `stored_bytes` its data file holds can be: a header claiming 2000^3 voxels
// over 8 KB of data made the readers touch 7.9 GB before they found the file short.
void check_stored_bytes(std::uint64_t claimed_bytes, std::uint64_t stored_bytes, StoredAs stored_as,
                        std::size_t voxel_width, const std::string& source);

// The last `size` bytes of a file's data read through zlib into `buffer`, which holds size + 1: gzread is
// asked for one byte more, so that it reads on to the end of a gzip stream and checks it. A read that ends
// exactly on the data's last byte never looks there again (zlib 1.2.13: the next gzread and gzclose say
// all is well), so a .gz cut in its last 8 bytes (the checksum) or with a wrong checksum was read in
// silence. Returns the bytes of data read (at most `size`); throws Error(BadData) if the stream was cut
// short or is damaged. Plain files pass.
std::size_t gzread_final(gzFile file, unsigned char* buffer, std::size_t size, const std::string& source);

Volume read_inr(const std::filesystem::path& path, const ReadOptions& options);
void write_inr(const Volume& volume, const std::filesystem::path& path, bool gzip);

Volume read_itk(const std::filesystem::path& path, const ReadOptions& options);

// Where the voxels of a file read in slabs are: one run of bytes of one file (raw or deflated).
struct SlabPlan {
  ImageGeometry geometry;
  ScalarType type = ScalarType::UInt8;
  std::filesystem::path file;    // the data file (the header's own for attached data)
  std::uint64_t offset = 0;      // where its data starts, after the header
  std::int64_t line_skip = 0;    // then lines to skip (NRRD)
  std::uint64_t raw_skip = 0;    // then bytes to skip (NRRD byte skip, raw data)
  std::uint64_t inflated_skip = 0;  // or inflated bytes to skip (NRRD byte skip, gzip data)
  bool deflated = false;         // zlib or gzip stream
  bool swap = false;             // voxel bytes in the other byte order
};
// The plan for a NRRD or MetaImage file whose voxels are one run in one file; nullopt for other formats,
// several data files, text or hex data, 3D Slicer segmentations. Header errors as read_itk's.
std::optional<SlabPlan> slab_plan(const std::filesystem::path& path);
void read_slabs(const SlabPlan& plan, std::uint64_t max_slab_bytes, const std::string& source,
                const std::function<void(std::int64_t k0, Volume&& slab)>& sink);
void write_itk(const Volume& volume, const std::filesystem::path& path);

// 3D Slicer segmentations (seg_nrrd.cpp): io.hpp's read_volume, is_segmentation_file and write_segmentation.
bool is_segmentation(const std::filesystem::path& path);
Volume read_segmentation(const std::filesystem::path& path, const ReadOptions& options, ReadNotes* notes);
void write_segmentation(const Volume& labels, const std::vector<Segment>& segments, const std::filesystem::path& path);

Volume read_dicom_series(const std::filesystem::path& folder, const ReadOptions& options, ReadNotes* notes);

}  // namespace volmesh::detail
