// `volmesh info`: what an image holds, as a front end shows it. Read, validated, summarised.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>

#include "volmesh/image/io.hpp"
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
  std::string format;  // "NRRD", "NIfTI", "MetaImage", "INRIMAGE-4", "DICOM", "3D Slicer segmentation (NRRD)"
  std::string resampled;  // DICOM with dicom_resample: why the series was resampled (empty: read as stored)
  std::vector<Segment> segments;  // a 3D Slicer segmentation's segments, with their labels in the summary's label map
  std::int64_t overlapping_voxels = 0;  // of those segments; counted for the first one in the summary
  VolumeSummary summary;
  std::optional<double> iso;
  std::int64_t voxels_above_iso = 0;
};

// Throws Error as the readers and checks do (missing file, bad data, isovalue out of range, empty label map).
ImageReport inspect_image(const std::filesystem::path& path, const InspectOptions& options);

// `volmesh convert`: an image (or DICOM series) to another image file, by the output's extension: the
// image formats write_volume knows, .vdb (an OpenVDB sparse grid: float for grey levels, int32 labels
// with background 0), which volmesh mesh reads without ever holding the dense image, or .seg.nrrd (a 3D
// Slicer segmentation of a label map: one segment per label in the image, or per label of `tissues` that
// is in it, with the names and colours below). A segmentation read in becomes its one label map. Written
// atomically.
struct ConvertOptions {
  std::string dicom_series_uid;  // DICOM folders with several series: which one
  bool dicom_resample = false;   // DICOM: resample an irregular stack instead of refusing it (ReadOptions)
  // .seg.nrrd outputs: a tissues file (MeshOptions::tissues) whose labels become the segments, named by it
  // and coloured by its R G B columns when it has them. Without one, or for a label it gives no colour: the
  // input segmentation's segment names and colours, else "label_<value>" and segment_palette_color().
  // Refused for other outputs.
  std::filesystem::path tissues;
};

// A fixed palette of distinct colours (red green blue, 0..1) for segments without one, by label: label 1
// the first, the palette repeating after its last.
std::array<double, 3> segment_palette_color(std::int64_t label);
void convert_image(const std::filesystem::path& input, const std::filesystem::path& output, const ConvertOptions& options);

std::string to_text(const ImageReport& report);
std::string to_json(const ImageReport& report);

}  // namespace volmesh
