// `volmesh info`: what an image holds, as a front end shows it. Read, validated, summarised.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "volmesh/image/summary.hpp"

namespace volmesh {

struct InspectOptions {
  std::string dicom_series_uid;               // DICOM folders with several series: which one
  bool dicom_resample = false;                // DICOM: resample an irregular stack instead of refusing it (ReadOptions)
  VoxelMeaning meaning = VoxelMeaning::Auto;  // how to read the voxel values
  std::optional<double> iso;                  // grey level: check the isovalue and count voxels above it
};

struct ImageReport {
  std::string path;
  std::string format;  // "NRRD", "NIfTI", "MetaImage", "INRIMAGE-4", "DICOM"
  std::string resampled;  // DICOM with dicom_resample: why the series was resampled (empty: read as stored)
  VolumeSummary summary;
  std::optional<double> iso;
  std::int64_t voxels_above_iso = 0;
};

// Throws Error as the readers and checks do (missing file, bad data, isovalue out of range, empty label map).
ImageReport inspect_image(const std::filesystem::path& path, const InspectOptions& options);

// `volmesh convert`: an image (or DICOM series) to another image file, by the output's extension: the
// image formats write_volume knows, or .vdb (an OpenVDB sparse grid: float for grey levels, int32 labels
// with background 0), which volmesh mesh reads without ever holding the dense image. Written atomically.
struct ConvertOptions {
  std::string dicom_series_uid;  // DICOM folders with several series: which one
  bool dicom_resample = false;   // DICOM: resample an irregular stack instead of refusing it (ReadOptions)
};
void convert_image(const std::filesystem::path& input, const std::filesystem::path& output, const ConvertOptions& options);

std::string to_text(const ImageReport& report);
std::string to_json(const ImageReport& report);

}  // namespace volmesh
