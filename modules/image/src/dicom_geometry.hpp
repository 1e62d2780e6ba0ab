// Where the slices of a DICOM series lie, checked before any voxel is read (private to the image module).
// A series is a stack of 2-D images, each placed in the patient by its own ImagePositionPatient (IPP) and
// ImageOrientationPatient (IOP) (DICOM PS3.3 C.7.6.2, Image Plane Module). Readers that turn it into a
// volume assume that the stack is a regular grid: one orientation, positions evenly spaced along the slice
// normal. A missing slice, a duplicate, uneven spacing or a gantry tilt breaks that, and the volume then
// puts the anatomy where it is not. These checks find out, without ITK or GDCM types.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "volmesh/core/geometry.hpp"

namespace volmesh {
class Volume;
}

namespace volmesh::detail {

// The placement tags of one slice, as stored (backslash-separated decimal strings).
struct DicomSliceTags {
  std::string file;
  std::string position;       // IPP (0020,0032): x\y\z of the first pixel's centre, mm, LPS
  std::string orientation;    // IOP (0020,0037): row direction then column direction, 6 cosines
  std::string pixel_spacing;  // PixelSpacing (0028,0030): between rows \ between columns, mm
};

struct DicomStack {
  std::vector<std::size_t> order;  // the slices sorted along the slice normal (indices into the input)
  std::vector<Vec3> positions_mm;  // their IPPs, in that order
  Vec3 row, column, normal;        // the in-plane axes (IOP) and row x column
  double column_step_mm = 1;       // distance between the centres of adjacent columns (along `row`)
  double row_step_mm = 1;          // distance between the centres of adjacent rows (along `column`)
  std::int64_t columns = 0, rows = 0;
  // Empty when the stack is a regular grid; otherwise what is wrong with it in one line, naming the first
  // offending file (a missing slice, uneven spacing, a gantry tilt): resampling can repair these.
  std::string irregular;
  // The regular grid the series is read onto: the stack itself, or for an irregular one, an orthogonal grid
  // (axes row, column, normal; in-plane steps kept, the median slice distance across) covering every slice.
  ImageGeometry grid;
};

// Sorts and checks the slices of one series, each `columns` x `rows` pixels. Throws Error(BadData) naming
// the file at fault where no volume can be made: a missing or malformed tag, an orientation that is not
// orthonormal or changes within the series, pixel spacings that are not positive or change, two slices at one
// position. Uneven spacing, missing slices and tilt are returned in `irregular`.
DicomStack dicom_stack(const std::vector<DicomSliceTags>& slices, std::int64_t columns, std::int64_t rows, const std::string& source);

// The slices of `stack` (a volume whose k-th slice holds the pixels of stack.order[k], its own geometry
// ignored), interpolated onto stack.grid: bilinearly in each slice, linearly between the two slices around a
// grid point. Grid points outside every slice get the series' lowest value (air in CT).
Volume resample_stack(const DicomStack& stack, const Volume& slices);

}  // namespace volmesh::detail
