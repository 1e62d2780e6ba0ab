// The grey-level and label oracles over OpenVDB sparse grids, for large images that are mostly background.
// They run the same cell algorithms as the dense oracles (oracle/detail/cell_oracles.hpp) on values read
// through OpenVDB accessors, so they give the same answers on the same data; memory grows with the
// non-background part of the image, not with its box.
//
// Grid conventions: grey levels in a FloatGrid whose background is the outside value; labels in an
// Int32Grid of label values with background 0. A grid's index->world transform gives spacing, origin and
// direction (LPS, mm); voxel (i, j, k) of the volmesh image is OpenVDB coordinate (i, j, k) + offset.
//
// Thread safety: const calls may run concurrently (each call uses its own accessor).
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "volmesh/image/summary.hpp"
#include "volmesh/image/volume.hpp"
#include "volmesh/oracle/grey_oracle.hpp"
#include "volmesh/oracle/label_oracle.hpp"

namespace volmesh {

// Dense image -> sparse oracle. Same errors as the dense oracles' constructors; label smoothing
// (LabelOracleOptions::smooth_sigma_mm) is not available here yet and is refused (InvalidArgument).
//
// Grey levels keep exact values only in a narrow band of `narrow_band_vox` voxels around the cells that the
// isovalue crosses; farther inside, voxels take one constant value on the object's side (so interiors
// collapse into tiles), farther outside they are background. Labels and crossings are unchanged by this
// (every cell with a crossing has all its corners in the band), only f's value away from the surface.
// 0 keeps every voxel that differs from the outside value.
std::unique_ptr<Oracle> make_sparse_grey_oracle(const Volume& volume, const GreyOracleOptions& options,
                                                const std::string& source, int narrow_band_vox = 2);
std::unique_ptr<Oracle> make_sparse_label_oracle(const Volume& volume, const LabelOracleOptions& options,
                                                 const std::string& source);

// A label map delivered slab by slab, so that the dense volume never exists in memory. `produce(emit)`
// must call emit(k0, slab) for consecutive slabs covering k = 0 .. size[2]-1, slab being a Volume of
// size[0] x size[1] x depth integer voxels (its own geometry is ignored; `geometry` is the whole image's).
using SlabSink = std::function<void(std::int64_t k0, const Volume& slab)>;
std::unique_ptr<Oracle> build_sparse_label_oracle(const ImageGeometry& geometry,
                                                  const std::function<void(const SlabSink&)>& produce,
                                                  const LabelOracleOptions& options, const std::string& source);
// The same for a grey-level image (slabs of any voxel type): the grid make_sparse_grey_oracle builds, with
// only 2 narrow_band_vox + 2 slices of the image in memory beyond the slab being delivered. The errors
// about the image's values (NaN, the isovalue outside the range) come once every slab has arrived.
std::unique_ptr<Oracle> build_sparse_grey_oracle(const ImageGeometry& geometry,
                                                 const std::function<void(const SlabSink&)>& produce,
                                                 const GreyOracleOptions& options, const std::string& source,
                                                 int narrow_band_vox = 2);

// .vdb files. Reading picks the grid named `grid_name` (empty: the first grid): a float grid becomes a grey
// oracle with `grey` (iso etc.), an integer grid a label oracle with `labels`. Throws NoInput for a missing
// file, BadData for an unreadable file, a missing grid or an unsupported grid type.
// `geometry`, when given, receives the grid's geometry (the box of its active voxels).
std::unique_ptr<Oracle> read_vdb_oracle(const std::filesystem::path& path, const std::string& grid_name,
                                        const GreyOracleOptions& grey, const LabelOracleOptions& labels,
                                        ImageGeometry* geometry = nullptr);

// What `volmesh info` shows of a .vdb file's grid (the one read_vdb_oracle would pick): the geometry of
// its active voxels' box, float32 (grey level) or int32 (labels), the value range (the background
// included), and for labels the voxel count per value over that box (0: the background). Components are
// not computed (-1): labelling them is what a sparse grid avoids. Same errors as read_vdb_oracle.
VolumeSummary summarize_vdb(const std::filesystem::path& path, const std::string& grid_name);

// Whether the grid read_vdb_oracle would pick is a float (grey-level) grid, from the file's metadata only.
// Same errors as read_vdb_oracle for a missing or unreadable file or grid.
bool vdb_grid_is_grey(const std::filesystem::path& path, const std::string& grid_name);

// Writes a dense image as a sparse grid named `grid_name` (atomically): float images as a FloatGrid whose
// background is the image's minimum, integer images as an Int32Grid with background 0.
void write_vdb(const Volume& volume, const std::filesystem::path& path, const std::string& grid_name);

}  // namespace volmesh
