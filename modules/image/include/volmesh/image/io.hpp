// Reading and writing images with their full geometry.
//
// Formats, chosen by extension (case-insensitive):
//   .nrrd .nhdr            NRRD (through ITK)
//   .seg.nrrd              a 3D Slicer segmentation (read and written here; see read_volume and write_segmentation)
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

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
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

// What to do with a voxel that two selected segments of a 3D Slicer segmentation both hold (they overlap,
// which the file can store only in different layers): refuse the file (Error(BadData) naming both
// segments), or give the voxel to the segment that comes first or last in the file's segment order.
enum class OverlapRule { Refuse, First, Last };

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
  // 3D Slicer segmentations: the segments to read, by name (empty: all of them). A name no segment has is
  // Error(InvalidArgument) about `segments` that lists the file's segment names; a name several segments
  // share selects them all. Given for an image that is not a segmentation, Error(InvalidArgument).
  std::vector<std::string> segments;
  OverlapRule overlap = OverlapRule::Refuse;  // segmentations: a voxel in two selected segments
};

// One segment of a 3D Slicer segmentation (the SegmentN_ fields of its header).
struct Segment {
  std::string id;                    // SegmentN_ID, unique within the file
  std::string name;                  // SegmentN_Name (the ID when the file has no name)
  std::int64_t label = 0;            // its voxel value in the label map read_volume returns (writing: in the volume)
  int layer = 0;                     // SegmentN_Layer: which 3-D volume of a layered file holds it (0 in a 3-D file)
  std::int64_t file_label = 0;       // SegmentN_LabelValue: its voxel value within that layer, as stored
  std::array<double, 3> color_rgb{{0.5, 0.5, 0.5}};  // SegmentN_Color, red green blue in 0..1
  // SegmentN_Extent: the voxel index box i0 i1 j0 j1 k0 k1 (inclusive) of the file that holds the segment;
  // i0 > i1 (Slicer's "0 -1 0 -1 0 -1") when it is empty. Read as the file states it (Slicer clips each
  // layer to the union of its segments' extents); written as the box of the segment's voxels.
  std::array<std::int64_t, 6> extent{{0, -1, 0, -1, 0, -1}};
};

// What a reader did beyond decoding the file, for the run's report.
struct ReadNotes {
  std::string resampled;  // DICOM: why the series was resampled onto a regular grid; empty when it was not
  // 3D Slicer segmentations: the segments read (the selected ones), in the file's order, each with its label
  // in the returned label map. Empty for other images.
  std::vector<Segment> segments;
  std::int64_t overlapping_voxels = 0;  // segmentations: voxels held by two selected segments or more (resolved by the rule)
};

// A 3D Slicer segmentation (.seg.nrrd) is read into one 3-D label map: a NRRD file of integer voxels,
// 3-D (one layer) or 4-D with a leading list axis of layers (sizes L X Y Z, space directions "none" then
// three vectors), in the LPS, RAS or LAS space, raw or gzip-encoded, the data in the same file. Each
// selected segment becomes a label of its own: its LabelValue when the selected segments' label values are
// distinct, otherwise 1, 2, 3, ... in the file's segment order (both deterministic; ReadNotes::segments
// says which label each got). A segment holds the voxels of its layer whose value is its LabelValue, within
// the union of the extents of that layer's segments (as Slicer reads it); values of no segment are
// background. A voxel held by two selected segments is refused or resolved by ReadOptions::overlap. Missing
// optional fields take Slicer's defaults (name: the ID; colour 0.5 grey; LabelValue 1; Layer: the segment's
// number; extent: the whole image). A segmentation without segment fields is read as the label map it
// stores (3-D only). Refused with Error(BadData) naming the file: a field that does not parse, a layer out
// of range, two segments of one layer with one label value, a LabelValue the voxel type cannot hold, sizes
// that disagree with the space directions, data shorter than announced, a damaged gzip stream, and the
// other encodings, detached data and floating-point voxels (which Slicer does not write).
Volume read_volume(const std::filesystem::path& path, const ReadOptions& options = {}, ReadNotes* notes = nullptr);

// Whether `path` is a 3D Slicer segmentation: its name ends in .seg.nrrd (any case), or it is a .nrrd whose
// header has Segment0_ fields. Reads at most the header; false for a file it cannot read.
bool is_segmentation_file(const std::filesystem::path& path);

// Writes `labels` (integer voxels) as a 3-D 3D Slicer segmentation (gzip-encoded, LPS, the geometry exact),
// one segment per entry of `segments`: each segment's `label` is its LabelValue in layer 0, its extent the
// box of its voxels. Voxels of no segment's label are written as background (0). The file is written to a
// temporary beside `path` and renamed. Throws Error(InvalidArgument) for floating-point voxels, a label
// below 1 or beyond 2^31 - 1, two segments with one label or one ID, an empty ID, a name or ID holding a
// control byte, a path not ending in .nrrd; Error(CannotCreateOutput) when the file cannot be written.
void write_segmentation(const Volume& labels, const std::vector<Segment>& segments, const std::filesystem::path& path);

// Images larger than memory, read slab by slab (a slab: consecutive slices along k). Possible for NRRD
// (raw or gzip encoding, the data after the header or in one detached file) and MetaImage (LOCAL or one
// data file, raw or compressed) files; slab_readable says whether `path` is one (with its geometry and
// voxel type, from the header; nullopt: read it whole with read_volume) and throws for a damaged header as
// read_volume does. read_volume_slabs calls sink(k0, slab) (the slab is the sink's to keep) for consecutive slabs from k0 = 0 to the last
// slice, each a Volume of size[0] x size[1] x depth voxels (at most `max_slab_bytes`, at least one slice)
// in the file's type and its own geometry; BadData naming the file when the data ends early or a
// compressed stream is damaged (after the slabs before it were delivered). NaN voxels are the consumer's
// to refuse.
// This machine's physical memory in bytes (16 GiB if it cannot be read): the readers' bound on a voxel
// buffer by default (ReadOptions::max_bytes).
std::uint64_t physical_memory_bytes() noexcept;

struct SlabbedImage {
  ImageGeometry geometry;
  ScalarType type = ScalarType::UInt8;
};
std::optional<SlabbedImage> slab_readable(const std::filesystem::path& path);
void read_volume_slabs(const std::filesystem::path& path, std::uint64_t max_slab_bytes,
                       const std::function<void(std::int64_t k0, Volume&& slab)>& sink);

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
