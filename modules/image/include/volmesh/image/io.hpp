// Reading and writing images with their full geometry.
//
// Formats, chosen by extension (case-insensitive):
//   .nrrd .nhdr            NRRD (through ITK)
//   .nii .nii.gz           NIfTI-1 (through ITK; RAS on disk, LPS in memory)
//   .mha .mhd              MetaImage (through ITK)
//   .inr .inr.gz           INRIMAGE-4, CGAL's format (read and written here; ITK has no reader for it)
//   a folder               a DICOM series (through ITK/GDCM); CT comes out in Hounsfield units
// Every reader refuses, with Error naming the path: a missing path or a missing data file its header names
// (NoInput), an unknown extension, a header it cannot parse, a size that could not fit in this machine's
// memory or that the stored data cannot hold (both checked before allocating), a file shorter than its
// header says, a compressed stream cut short or damaged, zero or negative spacing, a non-orthonormal
// direction, and non-finite voxels (all BadData). Nothing reaches stderr: what ITK's libraries print there
// while reading becomes the error. Every writer writes a temporary file (or folder) beside the target and renames it, so a
// failed write leaves nothing behind (CannotCreateOutput).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "volmesh/image/volume.hpp"

namespace volmesh {

enum class ImageFormat { Nrrd, Nifti, MetaImage, Inr, DicomSeries };

// "NRRD", "NIfTI", "MetaImage", "INRIMAGE-4", "DICOM".
std::string_view format_name(ImageFormat format) noexcept;

// The format of `path` from its extension, or DicomSeries for an existing folder.
// Throws Error(BadData) for an extension no reader knows.
ImageFormat image_format(const std::filesystem::path& path);

struct ReadOptions {
  // DICOM: the SeriesInstanceUID to read from a folder holding several series. Empty: the folder must hold
  // exactly one series (volmesh refuses to guess, and the error lists the series found).
  std::string dicom_series_uid;
  // Largest voxel buffer, in bytes, a reader may allocate; 0 means this machine's physical memory.
  std::uint64_t max_bytes = 0;
  // DICOM: a series whose slices are not a regular grid (a missing slice, uneven spacing, a gantry tilt) is
  // refused, naming the first offending file. When set, it is instead resampled (linear interpolation, float32
  // voxels) onto an orthogonal grid along its slice normal that covers every slice, the way 3D Slicer's
  // acquisition-geometry regularisation does. Duplicate positions, changing orientations and damaged tags are
  // refused either way.
  bool dicom_resample = false;
};

// What a reader did beyond decoding the file, for the run's report.
struct ReadNotes {
  std::string resampled;  // DICOM: why the series was resampled onto a regular grid; empty when it was not
};

Volume read_volume(const std::filesystem::path& path, const ReadOptions& options = {}, ReadNotes* notes = nullptr);

// Writes `volume` in the format of `path`'s extension (.nrrd, .nii, .nii.gz, .mha, .inr, .inr.gz). The
// two-file forms .nhdr and .mhd are refused: their header names the data file, which an atomic rename breaks.
void write_volume(const Volume& volume, const std::filesystem::path& path);

struct DicomSeriesInfo {
  std::string uid;          // SeriesInstanceUID (0020,000E)
  std::string description;  // SeriesDescription (0008,103E), may be empty
  std::string modality;     // Modality (0008,0060): CT, MR, ...
  int slice_count = 0;      // number of files of this series in the folder
};

// The series in a DICOM folder, sorted by UID. Throws NoInput if the folder is missing, BadData if it holds
// no DICOM file.
std::vector<DicomSeriesInfo> list_dicom_series(const std::filesystem::path& folder);

struct DicomWriteOptions {
  std::string modality = "CT";             // written as is
  double rescale_intercept = 0;            // CT: stored value = HU - intercept (slope 1), as scanners store it
  std::string series_description = "volmesh";
  std::string series_uid;                  // empty: a fresh UID
  std::string study_uid;                   // empty: a fresh UID
};

// Writes a right-handed (det(direction) = +1: DICOM derives the slice axis as a cross product) volume of
// int16 or uint16 voxels as one file per slice into `folder`, which must not exist yet.
void write_dicom_series(const Volume& volume, const std::filesystem::path& folder,
                        const DicomWriteOptions& options = {});

}  // namespace volmesh
