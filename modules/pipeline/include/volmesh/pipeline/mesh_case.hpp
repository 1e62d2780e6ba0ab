// `volmesh mesh`: one image in, tetrahedral meshes and a report out. Read, build the oracle, refine, write.
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "volmesh/core/atomic_file.hpp"
#include "volmesh/core/geometry.hpp"
#include "volmesh/core/reporter.hpp"
#include "volmesh/image/filters.hpp"
#include "volmesh/image/volume.hpp"
#include "volmesh/mesh/tet_mesh.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/mesh/check.hpp"
#include "volmesh/mesh/quality.hpp"
#include "volmesh/mesher/manifold.hpp"
#include "volmesh/mesher/order2.hpp"
#include "volmesh/mesher/perturb.hpp"
#include "volmesh/mesher/pump.hpp"
#include "volmesh/mesher/refine.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh {

// The version of volmesh, as the build sets it (CMake's project version).
std::string_view volmesh_version() noexcept;

struct MeshOptions {
  std::string dicom_series_uid;       // DICOM folders with several series
  bool dicom_resample = false;        // DICOM: resample an irregular stack (tilt, uneven or missing slices) instead of refusing it
  std::optional<double> iso;          // grey level: mesh {value > iso} (or < with inside_above = false)
  bool inside_above = true;
  std::vector<Label> labels;          // label maps: which labels (empty: all non-zero, or the tissues file's)
  // A label -> tissue table: lines "LABEL NAME" or "LABEL,NAME" (a 3D Slicer colour table's "LABEL NAME R G
  // B A" too, its label 0, the background, skipped; '#' starts a comment). Selects those labels unless
  // `labels` is given, and names them in the outputs (physical groups, element sets, surfaces). A file with
  // control bytes (a binary file) is refused. With a 3D Slicer segmentation it only renames the labels it
  // lists: the segments are the tissues.
  std::filesystem::path tissues;
  // The same table in memory (library and Python callers); giving both is refused. Names are not empty
  // and hold no control character.
  std::map<Label, std::string> tissue_names;
  // 3D Slicer segmentations (.seg.nrrd): the segments to mesh, by name (empty: all); their names name the
  // labels in the outputs. ReadOptions::segments.
  std::vector<std::string> segments;
  // Segmentations: a voxel in two selected segments is "refuse"d (the default: the run stops naming both),
  // or goes to the segment "first" or "last" in the file's order (ReadOptions::overlap).
  std::string overlap = "refuse";
  double smooth_sigma_mm = 0;         // label maps: Gaussian smoothing of the indicators (0: none)
  // Label maps: fragments (face-connected components) of fewer voxels than this take their neighbours'
  // label before meshing, as noisy automatic segmentations need (0: keep every component).
  std::int64_t min_component_voxels = 0;
  // The oracle's storage: "on" an OpenVDB sparse grid (memory follows the object, answers are the same),
  // "off" the dense image, "auto" sparse for images of 2^26 voxels or more that are under a tenth object;
  // "stream" the sparse grid built from the file read slab by slab, so the dense image never exists (NRRD
  // and MetaImage; no smoothing or fragment dropping then), which "auto" does for an image larger than half
  // of this machine's memory.
  std::string sparse = "auto";
  // Refinement criteria (0 = unset); unset sizes are derived from the voxel spacing and the object's size:
  // facet size 1.5 x the largest spacing but at least 1/150 of the object's diagonal, facet distance 0.25 x
  // the smallest spacing for grey levels and 1 x the largest for label maps, cell size 2 x the largest
  // spacing but at least 1/40 of the diagonal (preset "default"; "coarse" doubles these, "fine" halves them
  // except the label maps' facet distance, 0.75 x). (CGAL's skull example
  // uses 1.5 / 0.5 / 2 x for its 4 mm voxels; at 0.5 x volmesh's skull surface had 7 pinched edges where
  // the bone is thin, at 0.25 x it is a closed manifold, measured.)
  std::string preset = "default";  // coarse | default | fine
  double facet_angle_deg = 30, facet_size_mm = 0, facet_distance_mm = 0, cell_size_mm = 0, radius_edge = 2;
  double min_size_mm = 0;  // 0: a tenth of the smallest spacing
  double junction_distance_mm = 0;  // RefineCriteria::junction_distance_mm (0: off)
  // Refine tets with four surface vertices below this smallest dihedral angle (0: off); see
  // RefineCriteria::boundary_sliver_angle_deg. 10 deg: skull-S min dihedral after pumping 5.4 -> 8.8 deg,
  // liver 3.5 -> 7.2 deg, for 0.6% and 1.3% more vertices (measured).
  double boundary_sliver_angle_deg = 10;
  // Label maps: labels whose mesh volume is off the image's interpolated labels by more than this fraction
  // (and more than one voxel per component) are refined with a smaller facet distance, up to 3 times
  // (RefineCriteria::volume_tolerance; 0: off). Unset: from the preset, 0.01 at the default, scaled like its
  // facet distance (coarse 0.02, fine 0.0075): the chords' volume error goes with the facet distance.
  std::optional<double> volume_tolerance;
  std::int64_t max_vertices = 5'000'000;
  // Sizing (section 6.1), bounding both facet and cell sizes where smaller than the constants: per label
  // (mm), and an image of sizes in mm in the patient frame (trilinear, clamped at its border), optionally
  // replaced by its 1-Lipschitz lift so the mesh grades smoothly. A label not meshed is refused, and so is
  // a size field that is not 3-D (2 voxels or more per axis) or does not overlap the input; one that covers
  // part of it is warned about.
  std::map<Label, double> label_size_mm;
  std::filesystem::path size_field;
  bool lipschitz_size_field = false;
  // An image of facet sizes only (the paper's figure 2: sigma on the boundary, none inside); with it the
  // facet size is not derived from the spacing.
  std::filesystem::path facet_size_field;
  // Drop a bound altogether instead of deriving it: no facet distance (the paper has none), no cell size
  // (section 6.1's variant: tets refined by radius-edge ratio only, grading as fast as B allows).
  bool no_facet_distance = false, no_cell_size = false;
  // After refinement, relabel the fewest tets where a label's surface is still pinched (manifold.hpp):
  // on unless `manifold_fix` is false.
  bool manifold_fix = true;
  // Sliver pumping after refinement (section 6.2): on unless `pump` is false.
  bool pump = true;
  double pump_target_angle_deg = 15, pump_time_limit_s = 0;
  // Vertex perturbation after pumping (perturb.hpp): vertices of tets still below the pump's target angle
  // move, surface vertices along the true surface; on unless `perturb` is false.
  bool perturb = true;
  // Element order: 1, linear tets (the default); 2, 10-node tets with the nodes of boundary and interface
  // edges on the true surface (order2.hpp), written with each format's quadratic element.
  int order = 1;
  // 0: the cores the process may use (its CPU affinity). Refinement, pumping, the check and the quality
  // figures use them, with the same mesh and figures for any count (refiner.cpp, parallel.hpp).
  int threads = 0;
  // Format from each extension. A path with a brace is a surface pattern (mesh_io.hpp: {label}, {name}
  // in the file name, then .stl .ply .obj or .vtp): one closed surface per tissue label of the mesh, named
  // as label_name() names it (the tissues file's names). The pattern is checked before any work, its files
  // (names fit for files, no clash with another file of the run) once the input's labels are read, and
  // again for the mesh's labels before the writing; they are written with the run's other files.
  std::vector<std::filesystem::path> outputs;
  // Where run_mesh writes the JSON report (to_json), with the outputs and only if every one is written
  // (empty: no report; the command line's default is default_report_path). Refused before any work if it
  // is the input or one of the files the outputs make.
  std::filesystem::path report;
  // Forced formats (parse_mesh_format names: msh22, msh41-binary, ...), each applied to the outputs with
  // its extension; one that matches no output is refused.
  std::vector<std::string> formats;
};

// One line of a tissues file: its name, and its colour when the line has a Slicer colour table's R G B
// columns (0..255, given here in 0..1).
struct Tissue {
  std::string name;
  std::optional<std::array<double, 3>> color_rgb;
};

// The label -> tissue table of a tissues file (the format of MeshOptions::tissues). Throws NoInput for a
// missing or unreadable file, BadData naming the file and line for a malformed one (a colour column that is
// not three numbers 0..255 included).
std::map<Label, Tissue> read_tissue_table(const std::filesystem::path& path);
// The same table's names only.
std::map<Label, std::string> read_tissues(const std::filesystem::path& path);

// MeshOptions::overlap as the readers take it; Error(InvalidArgument) about `overlap` for another word.
OverlapRule overlap_rule(const std::string& name);

// Where the report goes when no --report is given: beside the first output that is not a surface pattern,
// "<stem>.report.json"; with only patterns, "report.json" in the first one's folder.
std::filesystem::path default_report_path(const MeshOptions& options);

struct MeshRunReport {
  std::string input;
  std::string input_sha256;  // of the file, or of every file of a DICOM folder (sha256_of_path)
  std::string input_resampled;  // DICOM with dicom_resample: why the series was resampled (empty: read as stored)
  std::vector<Segment> segments;  // a 3D Slicer segmentation's segments meshed, with their labels (ReadNotes)
  std::int64_t overlapping_voxels = 0;  // of those segments, resolved by MeshOptions::overlap
  ImageGeometry geometry;
  bool sparse_oracle = false;  // which oracle --sparse chose
  bool read_in_slabs = false;  // the image was streamed into the sparse oracle (--sparse stream)
  MeshOptions options;       // as given (the criteria below are as used)
  std::map<Label, std::string> tissue_names;  // the tissues' names as used (a segmentation's segments', then tissues or tissue_names over them)
  // The criteria as used (0: no bound), the size field images, and how many elements the minimum size
  // left unrefined.
  double facet_angle_deg = 0, facet_size_mm = 0, facet_distance_mm = 0, cell_size_mm = 0, radius_edge = 0, min_size_mm = 0;
  double junction_distance_mm = 0;
  double boundary_sliver_angle_deg = 0;
  std::string size_field, facet_size_field;
  std::int64_t skipped_min_size = 0;
  std::vector<MinSizeSpot> min_size_spots;  // where (world, mm): RefineStats::min_size_spots
  std::int64_t vertices = 0, tets = 0, faces = 0;
  std::int64_t insertions_r1 = 0, insertions_r2 = 0, insertions_r31 = 0, insertions_r32 = 0, insertions_manifold = 0, insertions_boundary_sliver = 0;
  // Small components checked to be in the mesh, restored into it, still missing, smaller than the minimum
  // size (RefineStats).
  std::int64_t components_checked = 0, components_restored = 0, components_missing = 0, components_below_min_size = 0;
  // Components found split in two mesh pieces or more after refinement, still split at the end (at a neck
  // the sampling could resolve, or only at necks thinner than the minimum size), and the surface points
  // inserted at their necks (RefineStats).
  std::int64_t components_split = 0, components_split_left = 0, components_split_below_min_size = 0, insertions_split = 0;
  // The junction guard (RefineStats): edges where three labels or more meet, those farther than the
  // junction distance from the true curve before the guard and at the end, those with no curve point found
  // near them, points inserted.
  std::int64_t junction_edges = 0, junction_edges_far_before = 0, junction_edges_far = 0, junction_edges_unlocated = 0, insertions_junction = 0;
  // The volume guard (RefineStats): labels refined for their volume, still off at the end, vertices added.
  double volume_tolerance = 0;
  std::int64_t volume_labels_refined = 0, volume_labels_off = 0, insertions_volume = 0;
  // Label maps with a volume tolerance: each label's offset in the oracle's arg-max and how far the
  // oracle's volume of it is then from its voxels' volume, relative (LabelOracle::volume_offsets). Empty
  // otherwise (and for .vdb inputs, whose oracle has no offsets).
  std::map<Label, double> volume_offsets, oracle_volume_errors;
  // Label maps: each label's connected components in the image, face-connected and face-, edge- or
  // corner-connected (voxels touching at an edge or corner may join or not in the mesh: its count should
  // lie between the two). Empty for grey levels and .vdb inputs.
  struct ImageComponents {
    int face_connected = 0, any_connected = 0;
  };
  std::map<Label, ImageComponents> image_components;
  // What --min-component-voxels dropped, per label: components and voxels.
  std::map<Label, DroppedComponents> dropped_components;
  int manifold_rounds = 0;
  bool hit_manifold_round_limit = false, hit_max_vertices = false;
  // refine_s: refinement, the manifold fix and reading the tets off the triangulation; pump_s: pumping,
  // perturb_s: perturbation, order2_s: the quadratic nodes (0 without), check_s: check_mesh, quality_s: the
  // quality figures, write_s: every output and the report.
  double read_s = 0, oracle_s = 0, refine_s = 0, pump_s = 0, perturb_s = 0, order2_s = 0, check_s = 0, quality_s = 0, write_s = 0;
  double pump_target_angle_deg = 0;
  std::optional<ManifoldFixResult> manifold_fix;  // none: not asked for
  std::optional<PumpResult> pump;  // none: not pumped
  std::optional<PerturbResult> perturb;  // none: not asked for
  std::optional<Order2Result> order2;    // none: linear (order 1)
  MeshCheck check;
  QualityReport quality;
  double peak_rss_mib = 0;            // the process's peak resident memory at the end of the run
  std::vector<std::string> warnings;  // also logged through the Reporter
};

// Throws Error as the readers, oracles and writers do. Outputs all or nothing: before any work, every
// output's (and the report's) folder is checked to take a new file; at the end every file is written to a
// temporary and all are renamed only when all were written and no cancel was asked for (OutputSet): an
// error or a cancellation leaves no output and no temporary, and files already at the outputs' paths as
// they were. An error about an option names it by its MeshOptions field (Error::parameter(), e.g.
// "facet_size_mm"), for the front end to name its own way.
MeshRunReport run_mesh(const std::filesystem::path& input, const MeshOptions& options, Reporter& reporter = null_reporter());

// A mesh made in memory: what mesh_image returns and write_mesh_outputs writes.
struct MeshResult {
  TetMesh mesh;
  MeshRunReport report;  // write_s is 0: nothing is written; tissue_names names the labels in the outputs
};

// Meshes an image in memory, or the image, DICOM folder or .vdb at `input`, as run_mesh does, with the same
// checks and errors, but writes nothing: options.outputs, report and formats must be empty
// (InvalidArgument "outputs"). `volume` is taken by value: move it in, or pass a borrowed one
// (Volume::borrow; copying it copies no voxel). `source` names the image in messages and the report; the
// report's input_sha256 is then the digest of the voxel type, size and bytes.
MeshResult mesh_image(Volume volume, const std::string& source, const MeshOptions& options, Reporter& reporter = null_reporter());
MeshResult mesh_image(const std::filesystem::path& input, const MeshOptions& options, Reporter& reporter = null_reporter());

// Writes `result.mesh` to `outputs` (each format from its extension or `formats`, surface patterns too, as
// MeshOptions::outputs and formats), all files or none, with the result's tissue names. Checks and errors
// as run_mesh's outputs.
void write_mesh_outputs(const MeshResult& result, const std::vector<std::filesystem::path>& outputs, const std::vector<std::string>& formats = {},
                        Reporter& reporter = null_reporter());

std::string to_text(const MeshRunReport& report);
std::string to_json(const MeshRunReport& report);

// The JSON report, written to a temporary of `outputs`: at `path` once the caller commits the set.
void write_report(const MeshRunReport& report, const std::filesystem::path& path, OutputSet& outputs);

}  // namespace volmesh
