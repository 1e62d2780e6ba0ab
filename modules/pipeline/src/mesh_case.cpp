#include "volmesh/pipeline/mesh_case.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <fstream>
#include <functional>
#include <future>
#include <iterator>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include "image_oracle.hpp"
#include "volmesh/core/atomic_file.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/core/input_file.hpp"
#include "volmesh/core/sha256.hpp"
#include "volmesh/image/filters.hpp"
#include "volmesh/image/summary.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/mesh_io/mesh_io.hpp"
#include "volmesh/mesh_io/report.hpp"
#include "volmesh/mesher/pump.hpp"
#include "volmesh/mesher/refine.hpp"
#include "volmesh/oracle/grey_oracle.hpp"
#include "volmesh/oracle/detail/trilinear.hpp"
#include "volmesh/oracle/label_oracle.hpp"
#include "volmesh/oracle_vdb/vdb_oracle.hpp"

#ifndef VOLMESH_VERSION
#error "VOLMESH_VERSION must be defined by the build"
#endif

namespace volmesh {

namespace {

// A sizing field image: sizes in mm at voxel centres, sampled trilinearly at world points.
struct SizeImage {
  ImageGeometry geometry;
  std::vector<float> sizes;
  double at(Vec3 world) const {
    // Clamped to the outermost voxel centres: beyond them the border's size holds.
    const Vec3 u = geometry.world_to_index(world);
    std::int64_t i0[3];
    double t[3];
    for (int a = 0; a < 3; ++a) {
      const double clamped = std::clamp(u[a], 0.0, static_cast<double>(geometry.size[a] - 1));
      i0[a] = std::min<std::int64_t>(static_cast<std::int64_t>(clamped), std::max<std::int64_t>(geometry.size[a] - 2, 0));
      t[a] = geometry.size[a] > 1 ? clamped - static_cast<double>(i0[a]) : 0;
    }
    double g[8];
    for (int c = 0; c < 8; ++c) {
      std::int64_t at[3];
      for (int a = 0; a < 3; ++a) at[a] = std::min(i0[a] + ((c >> a) & 1), geometry.size[a] - 1);
      g[c] = sizes[static_cast<std::size_t>(at[0] + geometry.size[0] * (at[1] + geometry.size[1] * at[2]))];
    }
    return detail::trilinear(g, t[0], t[1], t[2]);
  }
};

// `parameter`: the option that gave it (size_field, facet_size_field), named in the refusals.
SizeImage read_size_field(const std::filesystem::path& path, bool lipschitz, const std::string& parameter) {
  const Volume v = read_volume(path);
  // A 2-D image (read as one slice) or a single slice has no extent across it: the sizes it would give
  // there are its one slice's, extruded, which is not a field of the volume.
  const auto& size = v.geometry().size;
  if (size[0] < 2 || size[1] < 2 || size[2] < 2)
    throw Error(ErrorCode::InvalidArgument, parameter,
                path.string() + " is not a 3-D image (" + std::to_string(size[0]) + "x" + std::to_string(size[1]) + "x" + std::to_string(size[2]) +
                    " voxels): a size field needs 2 voxels or more along each axis");
  SizeImage field{v.geometry(), std::vector<float>(static_cast<std::size_t>(v.voxel_count()))};
  v.visit([&](const auto& voxels) { std::transform(voxels.begin(), voxels.end(), field.sizes.begin(), [](auto x) { return static_cast<float>(x); }); });
  const auto smallest = std::min_element(field.sizes.begin(), field.sizes.end());
  if (smallest != field.sizes.end() && !(*smallest > 0))
    throw Error(ErrorCode::BadData, path.string() + ": sizing field has a size " + std::to_string(*smallest) + " mm; sizes must be positive");
  if (lipschitz) field.sizes = lipschitz_lift(field.sizes, field.geometry.size, field.geometry.spacing_mm);
  return field;
}

// A size field image as the refiner asks for it: at grid-frame points of `frame` (which must outlive it).
std::function<double(Vec3)> size_field_at(std::shared_ptr<const SizeImage> field, const Oracle& frame) {
  return [field, &frame](Vec3 p) { return field->at(frame.grid_to_world(p)); };
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024;  // Linux reports KiB
}

// A preset's default sizes: facet size, facet distance (of the smallest spacing) and cell size as factors
// of the voxel spacing, and the facet and cell sizes' floors as fractions of the object's diagonal, so a
// finely sampled large object does not get millions of tets by default (the liver at 0.6 mm voxels: 1.3M
// tets from the spacing alone, measured).
//
// A label map's boundary is known to about a voxel only (its indicator is a staircase), so its facet
// distance is a factor of the largest spacing: on the liver (0.62 x 0.62 x 1.33 mm) a facet distance of
// 0.5 x the largest spacing gave 25 non-manifold interface edges, 1 x none (measured).
struct PresetFactors {
  double facet_size, facet_distance, cell_size;
  double facet_per_diagonal, cell_per_diagonal;
  double label_facet_distance;  // of the largest spacing
  double volume_tolerance;      // MeshOptions::volume_tolerance
};
PresetFactors preset_factors(const std::string& name) {
  if (name == "coarse") return {3, 0.5, 4, 1.0 / 75, 1.0 / 20, 2, 0.02};
  if (name == "default") return {1.5, 0.25, 2, 1.0 / 150, 1.0 / 40, 1, 0.01};
  if (name == "fine") return {0.75, 0.125, 1, 1.0 / 300, 1.0 / 80, 0.75, 0.0075};
  throw Error(ErrorCode::InvalidArgument, "preset", name + ": expected coarse, default or fine");
}

// An output of the whole mesh: every output but the surface patterns.
struct MeshOutput {
  std::filesystem::path path;
  MeshFormat format;
};

// Each whole-mesh output's format: from its extension, unless a forced format has the same extension.
std::vector<MeshOutput> output_formats(const MeshOptions& options) {
  std::vector<MeshOutput> meshes;
  for (const auto& out : options.outputs)
    if (!is_surface_pattern(out)) meshes.push_back({out, mesh_format_for(out)});
  for (const std::string& name : options.formats) {
    const MeshFormat forced = parse_mesh_format(name);
    bool used = false;
    for (MeshOutput& out : meshes)
      if (extension_of(forced) == extension_of(mesh_format_for(out.path))) {
        out.format = forced;
        used = true;
      }
    if (!used) throw Error(ErrorCode::InvalidArgument, "formats", name + ": no output ends in " + std::string(extension_of(forced)));
  }
  return meshes;
}

// Each file a run writes, and what it is (for messages).
using RunFiles = std::vector<std::pair<std::filesystem::path, std::string>>;

// The files of the whole-mesh outputs (a .vtu's .faces.vtu too) and the report.
RunFiles mesh_files(const std::vector<MeshOutput>& meshes, const MeshOptions& options) {
  RunFiles written;
  for (const MeshOutput& out : meshes) {
    written.emplace_back(out.path, "output " + out.path.string());
    if (extension_of(out.format) == ".vtu")
      written.emplace_back(std::filesystem::path(out.path).replace_extension(".faces.vtu"), "the faces file of " + out.path.string());
  }
  if (!options.report.empty()) written.emplace_back(options.report, "the report");
  return written;
}

// Refuses any two files of the run that are one, or one that is the input: writing one would overwrite
// the other, the input lost with exit 0.
void check_distinct(const std::filesystem::path& input, const RunFiles& written) {
  namespace fs = std::filesystem;
  // Compared by absolute, normalised path (symbolic links resolved where they exist), and by file identity
  // against the input.
  const auto key = [](const fs::path& p) {
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(fs::absolute(p), ec);
    return ec ? fs::absolute(p).lexically_normal() : canonical;
  };
  std::error_code ec;
  const bool input_exists = fs::exists(input, ec);
  for (std::size_t i = 0; i < written.size(); ++i) {
    const auto& [path, what] = written[i];
    if (input_exists && (fs::equivalent(input, path, ec) || key(input) == key(path)))
      throw Error(ErrorCode::InvalidArgument, path.string() + ": " + what + " would overwrite the input; choose another name");
    for (std::size_t j = 0; j < i; ++j)
      if (key(written[j].first) == key(path))
        throw Error(ErrorCode::InvalidArgument, path.string() + ": " + what + " and " + written[j].second + " are the same file; choose another name");
  }
}

// Refuses unknown extensions and malformed surface patterns, any two files of the run that are one
// (check_distinct), and files that cannot be created (a missing or read-only folder, an output that is a
// folder; a pattern's folder): all before any work, so an unwritable output is not found after the
// meshing. A pattern's files are checked once the labels are known (surface_outputs). Returns the
// whole-mesh outputs with their formats.
std::vector<MeshOutput> check_outputs(const std::filesystem::path& input, const MeshOptions& options) {
  if (options.outputs.empty())
    throw Error(ErrorCode::InvalidArgument, "no output: give an output mesh file (.vtu .msh .mesh .inp .feb .stl .ply) or a surface pattern");
  for (const auto& out : options.outputs)
    if (is_surface_pattern(out)) check_surface_pattern(out);
  const std::vector<MeshOutput> meshes = output_formats(options);
  const RunFiles written = mesh_files(meshes, options);
  check_distinct(input, written);
  // Patterns first: the default report may be in a pattern's folder, and the pattern is what was given.
  for (const auto& out : options.outputs)
    if (is_surface_pattern(out)) check_can_create(out);
  for (const auto& file : written) check_can_create(file.first);
  return meshes;
}

// One file of a surface pattern: one tissue's closed surface.
struct SurfaceOutput {
  std::filesystem::path path;
  SurfaceFormat format;
  MeshLabel label;
};

// The files of the surface patterns for `labels`, label by label, checked as check_outputs checks the
// others: names that can make file names (surface_paths), no file that is the input, another output, the
// report or another tissue's, and each one creatable. Run with the oracle's labels before the meshing (the
// mesh's are among them), so that a clash costs no meshing, and with the mesh's before the writing.
std::vector<SurfaceOutput> surface_outputs(const std::filesystem::path& input, const MeshOptions& options, const std::vector<MeshOutput>& meshes,
                                           const std::vector<MeshLabel>& labels, const MeshWriteOptions& write_options) {
  struct Pattern {
    std::filesystem::path pattern;
    SurfaceFormat format;
    std::vector<std::filesystem::path> paths;  // per label
  };
  std::vector<Pattern> patterns;
  for (const auto& out : options.outputs)
    if (is_surface_pattern(out)) patterns.push_back({out, check_surface_pattern(out), surface_paths(out, labels, write_options)});
  if (patterns.empty()) return {};
  std::vector<SurfaceOutput> surfaces;
  RunFiles written = mesh_files(meshes, options);
  for (std::size_t i = 0; i < labels.size(); ++i)
    for (const Pattern& p : patterns) {
      surfaces.push_back({p.paths[i], p.format, labels[i]});
      written.emplace_back(p.paths[i], "the surface of label " + std::to_string(labels[i]) + " (" + p.pattern.string() + ")");
    }
  check_distinct(input, written);
  for (const SurfaceOutput& surface : surfaces) check_can_create(surface.path);
  return surfaces;
}

// Each tissue's closed surface to its files in `outputs` (computed once per label: `surfaces` comes label
// by label). Progress goes on from `done` of `count` files of the write stage.
void write_surfaces(const TetMesh& mesh, const std::vector<SurfaceOutput>& surfaces, const MeshWriteOptions& write_options, OutputSet& outputs,
                    Reporter& reporter, std::size_t done, std::size_t count) {
  std::optional<TissueSurface> surface;
  for (const SurfaceOutput& file : surfaces) {
    reporter.throw_if_cancelled("write");
    reporter.progress("write", static_cast<double>(done++) / static_cast<double>(count), file.path.filename().string());
    if (!surface || surface->label != file.label) surface = tissue_surface(mesh, file.label);
    write_tissue_surface(*surface, file.path, file.format, write_options, outputs);
  }
}

// The size field images, read before the input, which may be large: a bad one is refused before any work.
struct SizeFields {
  std::shared_ptr<const SizeImage> cells_and_facets, facets_only;
};
SizeFields read_size_fields(const MeshOptions& options) {
  if (!options.size_field.empty() && !options.facet_size_field.empty())
    throw Error(ErrorCode::InvalidArgument, "facet_size_field", "and a size field are both given: give one of them");
  SizeFields fields;
  if (!options.size_field.empty())
    fields.cells_and_facets = std::make_shared<const SizeImage>(read_size_field(options.size_field, options.lipschitz_size_field, "size_field"));
  if (!options.facet_size_field.empty()) fields.facets_only = std::make_shared<const SizeImage>(read_size_field(options.facet_size_field, false, "facet_size_field"));
  return fields;
}

// The corners of an image's voxel box (voxel centres +- half a spacing) in the world.
std::array<Vec3, 8> box_corners(const ImageGeometry& g) {
  std::array<Vec3, 8> corners;
  for (int c = 0; c < 8; ++c) {
    Vec3 index;
    for (int a = 0; a < 3; ++a) index[a] = (c >> a) & 1 ? static_cast<double>(g.size[static_cast<std::size_t>(a)]) - 0.5 : -0.5;
    corners[static_cast<std::size_t>(c)] = g.index_to_world(index);
  }
  return corners;
}

// "x 1.5..20 y -3..7 z 0..12 mm": the world-axis extent of an image's voxel box, for messages.
std::string world_extent(const ImageGeometry& g) {
  const std::array<Vec3, 8> corners = box_corners(g);
  std::string text;
  for (int a = 0; a < 3; ++a) {
    double lo = corners[0][a], hi = lo;
    for (const Vec3& p : corners) lo = std::min(lo, p[a]), hi = std::max(hi, p[a]);
    char range[80];
    std::snprintf(range, sizeof range, "%s%c %.4g..%.4g", a ? " " : "", "xyz"[a], lo, hi);
    text += range;
  }
  return text + " mm";
}

// Whether `inner`'s corners, in `outer`'s index frame, lie all inside `outer`'s voxel box (`all`), or
// their bounding box misses it altogether (`none`; a separating plane along one of outer's faces). 1e-3
// voxel of slack: a field on the image's own grid covers it exactly, up to rounding.
struct CornerTest {
  bool all = true, none = false;
};
CornerTest corners_in(const ImageGeometry& inner, const ImageGeometry& outer) {
  constexpr double kSlackVox = 1e-3;
  CornerTest test;
  for (int a = 0; a < 3; ++a) {
    const double lo_box = -0.5 - kSlackVox, hi_box = static_cast<double>(outer.size[static_cast<std::size_t>(a)]) - 0.5 + kSlackVox;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Vec3& p : box_corners(inner)) {
      const double u = outer.world_to_index(p)[a];
      lo = std::min(lo, u);
      hi = std::max(hi, u);
    }
    test.all = test.all && lo >= lo_box && hi <= hi_box;
    test.none = test.none || hi < lo_box || lo > hi_box;
  }
  return test;
}

// A size field must lie over the image: beyond its box its border's sizes hold (SizeImage::at), so a field
// elsewhere (another patient's frame, a wrong origin) would bound the whole mesh by its border alone.
// Refused when the boxes are apart (tested along both images' faces, which finds every separation of two
// boxes except along an edge-edge direction: those rare near-misses are only warned about); a warning when
// the field covers part of the image, with the share of the image's box it covers.
void check_size_field_covers(const SizeImage& field, const std::filesystem::path& path, const std::string& parameter, const ImageGeometry& image,
                             const std::string& input, const std::function<void(const std::string&)>& warn) {
  const CornerTest image_in_field = corners_in(image, field.geometry), field_in_image = corners_in(field.geometry, image);
  if (image_in_field.none || field_in_image.none)
    throw Error(ErrorCode::InvalidArgument, parameter,
                path.string() + " does not overlap the image " + input + ": the size field spans " + world_extent(field.geometry) + ", the image " + world_extent(image));
  if (image_in_field.all) return;
  constexpr int kSamples = 20;  // per axis: the share is given to about 5%
  int inside = 0;
  for (int k = 0; k < kSamples; ++k)
    for (int j = 0; j < kSamples; ++j)
      for (int i = 0; i < kSamples; ++i) {
        Vec3 index;
        const int ijk[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) index[a] = (ijk[a] + 0.5) / kSamples * static_cast<double>(image.size[static_cast<std::size_t>(a)]) - 0.5;
        const Vec3 u = field.geometry.world_to_index(image.index_to_world(index));
        bool in = true;
        for (int a = 0; a < 3; ++a) in = in && u[a] >= -0.5 && u[a] <= static_cast<double>(field.geometry.size[static_cast<std::size_t>(a)]) - 0.5;
        inside += in;
      }
  char share[16];
  std::snprintf(share, sizeof share, "%.0f%%", 100.0 * inside / (kSamples * kSamples * kSamples));
  warn(std::string(parameter == "size_field" ? "the size field " : "the facet size field ") + path.string() + " covers only part (about " + share + ") of the image " + input +
       "; beyond it its border's sizes hold (size field " + world_extent(field.geometry) + ", image " + world_extent(image) + ")");
}

// A per-label size for a label that is not meshed would bound nothing: a typo (7 for 17) or a label of
// another segmentation, given without a word. Checked against the labels the oracle meshes.
void check_label_sizes(const MeshOptions& options, const Oracle& oracle, const MeshRunReport& report) {
  const std::vector<Label> meshed = oracle.labels();
  for (const auto& [label, size_mm] : options.label_size_mm) {
    if (std::binary_search(meshed.begin(), meshed.end(), label)) continue;
    std::string list;
    for (const Label l : meshed) list += (list.empty() ? "" : ", ") + std::to_string(l);
    const bool in_image = report.image_components.count(label) > 0;
    char given[64];
    std::snprintf(given, sizeof given, "%d=%g", label, size_mm);
    throw Error(ErrorCode::InvalidArgument, "label_size_mm",
                std::string(given) + ": label " + std::to_string(label) + (in_image ? " is not among the selected labels (" : " is not in the image " + report.input + " (labels meshed: ") + list + ")");
  }
}

// Options the oracle of an image in memory needs beyond MeshOptions: which labels, and whether their
// volumes are kept.
struct OracleChoice {
  std::vector<Label> labels;
  bool preserve_volumes = false;
};

// The oracle of an image in memory: a label map is checked, its small fragments dropped (on a copy of a
// borrowed image: the lender's memory is never written) and its components counted; then the oracle.
// Records the geometry, which oracle and the times (the label-map checks count as reading).
std::unique_ptr<Oracle> volume_oracle(Volume volume, const MeshOptions& options, const OracleChoice& choice, MeshRunReport& report,
                                      Reporter& reporter, std::chrono::steady_clock::time_point read_start) {
  report.geometry = volume.geometry();
  if (!options.iso && is_integer(volume.type())) check_label_map(volume, report.input);
  if (options.min_component_voxels > 0) {
    if (!is_integer(volume.type())) throw Error(ErrorCode::InvalidArgument, "min_component_voxels", "applies to label maps: " + report.input + " holds floating-point values");
    for (const auto& [value, d] : drop_small_components(volume, options.min_component_voxels)) report.dropped_components[static_cast<Label>(value)] = d;
  }
  if (!options.iso && is_integer(volume.type())) {
    for (const auto& [value, count] : component_counts(volume, false)) report.image_components[static_cast<Label>(value)].face_connected = count;
    for (const auto& [value, count] : component_counts(volume, true)) report.image_components[static_cast<Label>(value)].any_connected = count;
  }
  report.read_s = seconds_since(read_start);
  reporter.progress("read", 1);
  reporter.throw_if_cancelled("read");

  const auto t = std::chrono::steady_clock::now();
  reporter.progress("oracle", 0);
  detail::ImageOracleOptions oracle_options;
  oracle_options.iso = options.iso;
  oracle_options.inside_above = options.inside_above;
  oracle_options.labels = choice.labels;
  oracle_options.smooth_sigma_mm = options.smooth_sigma_mm;
  oracle_options.preserve_volumes = choice.preserve_volumes;
  oracle_options.sparse = options.sparse == "on" ? detail::SparseMode::On : options.sparse == "off" ? detail::SparseMode::Off : detail::SparseMode::Auto;
  std::unique_ptr<Oracle> oracle = detail::make_image_oracle(std::move(volume), oracle_options, report.input, &report.sparse_oracle);
  if (const auto* labels_oracle = dynamic_cast<const LabelOracle*>(oracle.get())) {
    report.volume_offsets = labels_oracle->volume_offsets();
    report.oracle_volume_errors = labels_oracle->volume_errors();
  }
  report.oracle_s = seconds_since(t);
  reporter.progress("oracle", 1);
  reporter.throw_if_cancelled("oracle");
  return oracle;
}

// The digest of an image in memory: its voxel type, its size and its voxels' bytes (the geometry is in the
// report beside it).
std::string volume_sha256(const Volume& volume) {
  Sha256 digest;
  const auto& size = volume.geometry().size;
  digest.update(std::string(to_string(volume.type())) + " " + std::to_string(size[0]) + "x" + std::to_string(size[1]) + "x" + std::to_string(size[2]) + "\n");
  digest.update(volume.data(), static_cast<std::size_t>(volume.voxel_count()) * byte_size(volume.type()));
  return digest.hex();
}

// A slab read at a time when an image is streamed into the sparse oracle (with two waiting and one being
// built, 128 MiB of slabs at most).
constexpr std::uint64_t kSlabBytes = std::uint64_t{32} << 20;

// Reads the slabs of `input` on a thread of its own while consume(k0, slab) takes them on this one, two
// slabs at most waiting between them: the reading (and inflating) of a slab overlaps the building from
// the one before (on a 1 GiB CT each took 7 to 8 s). An error on either side stops both and is thrown here.
void read_slabs_alongside(const std::filesystem::path& input, std::uint64_t slab_bytes, const std::function<void(std::int64_t, const Volume&)>& consume) {
  constexpr std::size_t kWaiting = 2;
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<std::pair<std::int64_t, Volume>> queue;
  bool done = false, stop = false;
  std::exception_ptr failure;
  struct Stopped {};
  std::thread reader([&] {
    try {
      read_volume_slabs(input, slab_bytes, [&](std::int64_t k0, Volume&& slab) {
        std::unique_lock<std::mutex> lock(mutex);
        changed.wait(lock, [&] { return stop || queue.size() < kWaiting; });
        if (stop) throw Stopped{};
        queue.emplace_back(k0, std::move(slab));
        changed.notify_all();
      });
    } catch (const Stopped&) {
    } catch (...) {
      const std::lock_guard<std::mutex> lock(mutex);
      failure = std::current_exception();
    }
    const std::lock_guard<std::mutex> lock(mutex);
    done = true;
    changed.notify_all();
  });
  try {
    for (;;) {
      std::unique_lock<std::mutex> lock(mutex);
      changed.wait(lock, [&] { return !queue.empty() || done; });
      if (failure || queue.empty()) break;
      std::pair<std::int64_t, Volume> slab = std::move(queue.front());
      queue.pop_front();
      changed.notify_all();
      lock.unlock();
      consume(slab.first, slab.second);
    }
  } catch (...) {
    {
      const std::lock_guard<std::mutex> lock(mutex);
      stop = true;
      changed.notify_all();
    }
    reader.join();
    throw;
  }
  reader.join();
  if (failure) std::rethrow_exception(failure);
}

// The sparse oracle of an image read slab by slab (the dense image never exists): for images too big for
// memory even in their own voxel type. What needs the whole image is not available: smoothing, dropping
// small fragments, the image's own component counts.
std::unique_ptr<Oracle> streamed_oracle(const std::filesystem::path& input, const SlabbedImage& image, const MeshOptions& options, const OracleChoice& choice,
                                        MeshRunReport& report, Reporter& reporter) {
  const auto start = std::chrono::steady_clock::now();
  const std::string why = " is not available when the image is read in slabs (" + report.input + ")";
  if (options.smooth_sigma_mm > 0) throw Error(ErrorCode::InvalidArgument, "smooth_sigma_mm", why);
  if (options.min_component_voxels > 0) throw Error(ErrorCode::InvalidArgument, "min_component_voxels", why);
  if (!options.iso) check_label_type(image.type, report.input);
  report.geometry = image.geometry;
  report.sparse_oracle = report.read_in_slabs = true;
  reporter.progress("read", 0);
  double building_s = 0;
  const auto produce = [&](const SlabSink& sink) {
    read_slabs_alongside(input, kSlabBytes, [&](std::int64_t k0, const Volume& slab) {
      reporter.throw_if_cancelled("read");
      reporter.progress("read", static_cast<double>(k0) / static_cast<double>(image.geometry.size[2]));
      const auto t = std::chrono::steady_clock::now();
      sink(k0, slab);
      building_s += seconds_since(t);
    });
  };
  // The digest beside the reading, as for a whole image.
  std::future<std::string> digest = std::async(std::launch::async, [input] { return sha256_of_path(input); });
  std::unique_ptr<Oracle> oracle;
  if (options.iso) {
    GreyOracleOptions grey;
    grey.iso = *options.iso;
    grey.inside_above = options.inside_above;
    oracle = build_sparse_grey_oracle(image.geometry, produce, grey, report.input);
  } else {
    LabelOracleOptions labels;
    labels.labels = choice.labels;
    oracle = build_sparse_label_oracle(image.geometry, produce, labels, report.input);
  }
  report.input_sha256 = digest.get();
  // The building's own time; the rest (reading that did not overlap it, the digest's wait) is reading.
  report.oracle_s = building_s;
  report.read_s = seconds_since(start) - building_s;
  reporter.progress("read", 1);
  reporter.progress("oracle", 1);
  reporter.throw_if_cancelled("oracle");
  return oracle;
}

// Reads the input file (an image, a DICOM folder or a .vdb) into its oracle, recording the input's hash,
// geometry, which oracle and the times.
std::unique_ptr<Oracle> read_oracle(const std::filesystem::path& input, const MeshOptions& options, const OracleChoice& choice, MeshRunReport& report,
                                    Reporter& reporter) {
  const auto t = std::chrono::steady_clock::now();
  reporter.progress("read", 0);
  if (detail::is_vdb_file(input)) {
    // An OpenVDB file is already the sparse oracle's storage: read straight into it, no dense image.
    if (options.sparse == "off") throw Error(ErrorCode::InvalidArgument, "sparse", "off: " + report.input + " is a .vdb input, which is sparse");
    if (options.smooth_sigma_mm > 0) throw Error(ErrorCode::InvalidArgument, "smooth_sigma_mm", "is not available for .vdb inputs (" + report.input + ")");
    if (options.min_component_voxels > 0)
      throw Error(ErrorCode::InvalidArgument, "min_component_voxels", "is not available for .vdb inputs (" + report.input + ")");
    const bool grey_grid = vdb_grid_is_grey(input, "");
    if (grey_grid && !options.iso) throw Error(ErrorCode::InvalidArgument, "iso", "is needed: " + report.input + " holds a float (grey-level) grid");
    if (!grey_grid && options.iso) throw Error(ErrorCode::InvalidArgument, "iso", "does not apply: " + report.input + " holds a label grid");
    GreyOracleOptions grey;
    grey.iso = options.iso.value_or(0);
    grey.inside_above = options.inside_above;
    LabelOracleOptions label_options;
    label_options.labels = choice.labels;
    std::unique_ptr<Oracle> oracle = read_vdb_oracle(input, "", grey, label_options, &report.geometry);
    report.input_sha256 = sha256_of_path(input);
    report.sparse_oracle = true;
    report.read_s = seconds_since(t);
    reporter.progress("read", 1);
    reporter.throw_if_cancelled("read");
    reporter.progress("oracle", 1);
    reporter.throw_if_cancelled("oracle");
    return oracle;
  }
  // Read in slabs into the sparse oracle when asked (--sparse stream), or when the image would take more
  // than half of this machine's memory and can be (NRRD, MetaImage).
  if (options.sparse != "off") {
    const std::optional<SlabbedImage> slabbed = slab_readable(input);
    const double bytes = slabbed ? static_cast<double>(slabbed->geometry.voxel_count()) * static_cast<double>(byte_size(slabbed->type)) : 0;
    if (slabbed && (options.sparse == "stream" || (options.sparse == "auto" && bytes > static_cast<double>(physical_memory_bytes()) / 2)))
      return streamed_oracle(input, *slabbed, options, choice, report, reporter);
    if (options.sparse == "stream")
      throw Error(ErrorCode::InvalidArgument, "sparse", "stream: " + report.input + " cannot be read in slabs (NRRD and MetaImage files with their voxels in one file can)");
  }
  ReadOptions read;
  read.dicom_series_uid = options.dicom_series_uid;
  read.dicom_resample = options.dicom_resample;
  read.segments = options.segments;
  read.overlap = overlap_rule(options.overlap);
  ReadNotes notes;
  // The digest on a thread of its own, beside the reading and the oracle (a 300 MiB CT: 0.7 s that were
  // the run's). sha256_of_path refuses a FIFO before opening it, so the thread cannot block on one.
  std::future<std::string> digest = std::async(std::launch::async, [input] { return sha256_of_path(input); });
  Volume volume = read_volume(input, read, &notes);
  report.input_resampled = notes.resampled;
  report.segments = notes.segments;
  report.overlapping_voxels = notes.overlapping_voxels;
  if (notes.overlapping_voxels > 0)
    reporter.log(LogLevel::Info, report.input + ": " + std::to_string(notes.overlapping_voxels) + " voxels lie in two segments or more: each went to the " +
                                     options.overlap + " of them in the file's order");
  if (!notes.resampled.empty()) reporter.log(LogLevel::Info, report.input + ": resampled onto a regular grid: " + notes.resampled);
  // Moved in: the image is dropped once the oracle holds what it needs (on a large scan it is as big as
  // the oracle).
  std::unique_ptr<Oracle> oracle = volume_oracle(std::move(volume), options, choice, report, reporter, t);
  report.input_sha256 = digest.get();
  return oracle;
}

// Voxels a thousand times longer along one axis than another come from no scanner (thick-slice MR reaches
// about 30): such spacings are a damaged header, and meshing them runs away, since an object a thousandth of
// a voxel thick needs elements that thin (a 10^4 ratio ran past 360,000 vertices in 100 s).
void check_anisotropy(Vec3 spacing, const std::string& input) {
  constexpr double kMaxAnisotropy = 1000;
  const double largest = std::max({spacing.x, spacing.y, spacing.z}), smallest = std::min({spacing.x, spacing.y, spacing.z});
  if (largest > kMaxAnisotropy * smallest) {
    char text[160];
    std::snprintf(text, sizeof text, ": voxel spacing %g x %g x %g mm: one axis %.3g times another (more than %g), a damaged header?",
                  spacing.x, spacing.y, spacing.z, largest / smallest, kMaxAnisotropy);
    throw Error(ErrorCode::BadData, input + text);
  }
}

// The refinement criteria: the options as given, unset sizes derived from the spacing and the object's size.
RefineCriteria refine_criteria(const MeshOptions& options, const PresetFactors& preset, Vec3 spacing, const Oracle& oracle, const SizeFields& fields) {
  const double largest = std::max({spacing.x, spacing.y, spacing.z}), smallest = std::min({spacing.x, spacing.y, spacing.z});
  const Box3 object = oracle.bounding_box();
  const double diagonal = norm(object.hi - object.lo);
  const double default_facet_size = std::max(preset.facet_size * largest, preset.facet_per_diagonal * diagonal);
  const double default_cell_size = std::max(preset.cell_size * largest, preset.cell_per_diagonal * diagonal);
  RefineCriteria criteria;
  criteria.facet_angle_deg = options.facet_angle_deg;
  criteria.facet_size_mm = options.facet_size_mm > 0 ? options.facet_size_mm : options.facet_size_field.empty() ? default_facet_size : 0;
  const double default_facet_distance = options.iso ? preset.facet_distance * smallest : preset.label_facet_distance * largest;
  criteria.facet_distance_mm = options.no_facet_distance ? 0 : options.facet_distance_mm > 0 ? options.facet_distance_mm : default_facet_distance;
  criteria.cell_size_mm = options.no_cell_size ? 0 : options.cell_size_mm > 0 ? options.cell_size_mm : default_cell_size;
  criteria.radius_edge = options.radius_edge;
  // Below a tenth of a voxel the image says nothing about the surface, and its trilinear interpolant can
  // have singular points there (a saddle of the interpolant at the isovalue makes a double cone; three
  // labels meet along a crease) where no triangle meets the angle criterion: refinement would never stop.
  criteria.min_size_mm = options.min_size_mm > 0 ? options.min_size_mm : 0.1 * smallest;
  criteria.junction_distance_mm = options.junction_distance_mm;
  criteria.max_vertices = options.max_vertices;
  criteria.boundary_sliver_angle_deg = options.boundary_sliver_angle_deg;
  // A grey level's voxels above the isovalue are not a volume the surface should match (partial volume).
  criteria.volume_tolerance = options.iso ? 0 : options.volume_tolerance.value_or(preset.volume_tolerance);
  for (const auto& [label, size] : options.label_size_mm) {
    criteria.cell_size_per_label[label] = size;
    criteria.facet_size_per_label[label] = size;
  }
  if (fields.cells_and_facets) criteria.cell_size_field = criteria.facet_size_field = size_field_at(fields.cells_and_facets, oracle);
  if (fields.facets_only) criteria.facet_size_field = size_field_at(fields.facets_only, oracle);
  return criteria;
}

// The mesher's parameter names are its own fields; a MeshOptions user knows the options'.
std::string option_name(const std::string& parameter) {
  if (parameter == "cell_size_per_label" || parameter == "facet_size_per_label") return "label_size_mm";
  if (parameter == "target") return "pump_target_angle_deg";
  if (parameter == "time_limit_s") return "pump_time_limit_s";
  return parameter;
}

void validate(const RefineCriteria& criteria, const PumpCriteria& pump, bool pumping) {
  try {
    criteria.validate();
    if (pumping) pump.validate();
  } catch (const Error& e) {
    throw e.renamed(option_name(e.parameter()));
  }
}

void record_criteria(const RefineCriteria& criteria, const MeshOptions& options, MeshRunReport& report) {
  report.facet_angle_deg = criteria.facet_angle_deg;
  report.facet_size_mm = criteria.facet_size_mm;
  report.facet_distance_mm = criteria.facet_distance_mm;
  report.cell_size_mm = criteria.cell_size_mm;
  report.radius_edge = criteria.radius_edge;
  report.min_size_mm = criteria.min_size_mm;
  report.junction_distance_mm = criteria.junction_distance_mm;
  report.boundary_sliver_angle_deg = criteria.boundary_sliver_angle_deg;
  report.volume_tolerance = criteria.volume_tolerance;
  report.size_field = options.size_field.string();
  report.facet_size_field = options.facet_size_field.string();
}

void record_refinement(const RefineStats& stats, const Oracle& oracle, MeshRunReport& report) {
  report.insertions_r1 = stats.insertions_r1;
  report.insertions_r2 = stats.insertions_r2;
  report.insertions_r31 = stats.insertions_r31;
  report.insertions_r32 = stats.insertions_r32;
  report.insertions_boundary_sliver = stats.insertions_boundary_sliver;
  report.insertions_manifold = stats.insertions_manifold;
  report.manifold_rounds = stats.manifold_rounds;
  report.hit_manifold_round_limit = stats.hit_manifold_round_limit;
  report.hit_max_vertices = stats.hit_max_vertices;
  report.components_checked = stats.components_checked;
  report.components_restored = stats.components_restored;
  report.components_missing = stats.components_missing;
  report.components_below_min_size = stats.components_below_min_size;
  report.components_split = stats.components_split;
  report.components_split_left = stats.components_split_left;
  report.components_split_below_min_size = stats.components_split_below_min_size;
  report.insertions_split = stats.insertions_split;
  report.junction_edges = stats.junction_edges;
  report.junction_edges_far_before = stats.junction_edges_far_before;
  report.junction_edges_far = stats.junction_edges_far;
  report.junction_edges_unlocated = stats.junction_edges_unlocated;
  report.insertions_junction = stats.insertions_junction;
  report.volume_labels_refined = stats.volume_labels_refined;
  report.volume_labels_off = stats.volume_labels_off;
  report.insertions_volume = stats.insertions_volume;
  report.skipped_min_size = stats.skipped_min_size;
  for (const MinSizeSpot& spot : stats.min_size_spots) report.min_size_spots.push_back({oracle.grid_to_world(spot.point), spot.elements});
}

// Refinement and the stages after it on one complex; the complex (the triangulation, larger than the mesh)
// is gone when this returns, before the mesh is checked and written.
TetMesh make_mesh(const Oracle& oracle, const RefineCriteria& criteria, const PumpCriteria& pump_criteria, const MeshOptions& options,
                  MeshRunReport& report, Reporter& reporter) {
  auto t = std::chrono::steady_clock::now();
  Refinement refined = refine(oracle, criteria, reporter, options.threads);
  record_refinement(refined.stats, oracle, report);
  if (options.manifold_fix) {
    ManifoldFixCriteria fix;
    fix.threads = options.threads;
    report.manifold_fix = fix_manifold(refined.complex, fix, reporter);
  }
  report.refine_s = seconds_since(t);
  if (options.pump) {
    report.pump = pump(refined.complex, pump_criteria, reporter, {}, options.threads);
    report.pump_s = report.pump->seconds;
  }
  t = std::chrono::steady_clock::now();
  TetMesh mesh = refined.complex.to_mesh();
  report.refine_s += seconds_since(t);
  if (options.perturb) {
    PerturbCriteria perturb_criteria;
    perturb_criteria.target_deg = pump_criteria.target;
    perturb_criteria.facet_distance_mm = criteria.facet_distance_mm;
    report.perturb = perturb(mesh, oracle, perturb_criteria, reporter, options.threads);
    report.perturb_s = report.perturb->seconds;
  }
  if (options.order == 2) {
    report.order2 = make_order2(mesh, oracle, {}, reporter);
    report.order2_s = report.order2->seconds;
  }
  return mesh;
}

}  // namespace

std::map<Label, Tissue> read_tissue_table(const std::filesystem::path& path) {
  check_input_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::NoInput, path.string() + ": cannot read the tissues file");
  std::map<Label, Tissue> table;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string where = path.string() + ":" + std::to_string(number) + ": ";
    // A binary file given by mistake: its bytes would reach the terminal in a message, and its names the
    // outputs; only an escaped excerpt around the first control byte is shown.
    const auto control = std::find_if(line.begin(), line.end(), [](unsigned char c) { return (c < 0x20 && c != '\t' && c != '\r') || c == 0x7f; });
    if (control != line.end()) {
      const auto column = static_cast<std::size_t>(control - line.begin());
      const std::size_t from = column > 20 ? column - 20 : 0;
      char byte[8];
      std::snprintf(byte, sizeof byte, "0x%02x", static_cast<unsigned char>(*control));
      throw Error(ErrorCode::BadData, where + "not a text table of LABEL NAME lines: control byte " + byte + " at column " + std::to_string(column + 1) +
                                          " (\"" + (from > 0 ? "..." : "") + printable_excerpt(std::string_view(line).substr(from), 40) + "\")");
    }
    line = line.substr(0, line.find('#'));
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    long long label = 0;
    std::string name;
    if (!(fields >> label)) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      throw Error(ErrorCode::BadData, where + "expected LABEL NAME, got \"" + printable_excerpt(line, 60) + "\"");
    }
    if (!(fields >> name) || label < 0 || label > 65535)
      throw Error(ErrorCode::BadData, where + "expected a label in 1..65535 and a name");
    if (label == 0) continue;  // a Slicer colour table's background, which is no tissue
    Tissue tissue{name, std::nullopt};
    // A Slicer colour table's R G B (then A) columns: three numbers 0..255 when the first is there.
    std::string red;
    if (fields >> red && std::isdigit(static_cast<unsigned char>(red[0]))) {
      std::array<double, 3> rgb{};
      std::istringstream numbers(red + " " + std::string(std::istreambuf_iterator<char>(fields), {}));
      numbers.imbue(std::locale::classic());
      for (double& c : rgb)
        if (!(numbers >> c) || !(c >= 0 && c <= 255)) throw Error(ErrorCode::BadData, where + "expected a colour of three numbers 0..255 (R G B) after the name");
      for (double& c : rgb) c /= 255;
      tissue.color_rgb = rgb;
    }
    if (!table.emplace(static_cast<Label>(label), tissue).second)
      throw Error(ErrorCode::BadData, where + "label " + std::to_string(label) + " listed twice");
  }
  if (table.empty()) throw Error(ErrorCode::BadData, path.string() + ": no tissue listed");
  return table;
}

std::map<Label, std::string> read_tissues(const std::filesystem::path& path) {
  std::map<Label, std::string> names;
  for (const auto& [label, tissue] : read_tissue_table(path)) names.emplace(label, tissue.name);
  return names;
}

OverlapRule overlap_rule(const std::string& name) {
  if (name == "refuse") return OverlapRule::Refuse;
  if (name == "first") return OverlapRule::First;
  if (name == "last") return OverlapRule::Last;
  throw Error(ErrorCode::InvalidArgument, "overlap", name + ": expected refuse, first or last");
}

std::string_view volmesh_version() noexcept { return VOLMESH_VERSION; }

std::filesystem::path default_report_path(const MeshOptions& options) {
  if (options.outputs.empty()) return {};
  // A pattern's stem is no file's: beside the first output that is a file, or in the first pattern's folder.
  for (std::filesystem::path p : options.outputs)
    if (!is_surface_pattern(p)) return p.replace_extension().string() + ".report.json";
  return options.outputs.front().parent_path() / "report.json";
}

namespace {

// What a run settles before reading the image: the options checked, the tissue names, the labels to mesh,
// the size fields read. `segmentation_input`: the image is a 3D Slicer segmentation, whose segments are
// the labels to mesh (a tissues table then selects none).
struct RunSetup {
  PresetFactors preset;
  MeshWriteOptions write_options;
  std::vector<Label> labels;
  SizeFields size_fields;
};

RunSetup run_setup(const MeshOptions& options, bool segmentation_input) {
  RunSetup setup{preset_factors(options.preset), {}, options.labels, {}};
  if (options.sparse != "auto" && options.sparse != "on" && options.sparse != "off" && options.sparse != "stream")
    throw Error(ErrorCode::InvalidArgument, "sparse", options.sparse + ": expected auto, on, off or stream");
  if (options.order != 1 && options.order != 2) throw Error(ErrorCode::InvalidArgument, "order", std::to_string(options.order) + ": expected 1 (linear tets) or 2 (10-node tets)");
  if (options.threads < 0) throw Error(ErrorCode::InvalidArgument, "threads", std::to_string(options.threads) + " must be >= 0");
  // Sizes: 0 is the preset's value; a negative or NaN one was silently replaced by it.
  for (const auto& [value, parameter] : {std::pair{options.facet_size_mm, "facet_size_mm"}, std::pair{options.facet_distance_mm, "facet_distance_mm"},
                                          std::pair{options.cell_size_mm, "cell_size_mm"}, std::pair{options.min_size_mm, "min_size_mm"}})
    if (!(std::isfinite(value) && value >= 0)) {
      char text[64];
      std::snprintf(text, sizeof text, "%g must be > 0 mm (0: the preset's value)", value);
      throw Error(ErrorCode::InvalidArgument, parameter, text);
    }
  if (options.min_component_voxels < 0)
    throw Error(ErrorCode::InvalidArgument, "min_component_voxels", std::to_string(options.min_component_voxels) + " must be >= 0");
  if (options.min_component_voxels > 0 && options.iso)
    throw Error(ErrorCode::InvalidArgument, "min_component_voxels", "applies to label maps, not with an isovalue");
  overlap_rule(options.overlap);
  if (!options.tissues.empty() && !options.tissue_names.empty())
    throw Error(ErrorCode::InvalidArgument, "tissue_names", "and a tissues file are both given: give one of them");
  const std::map<Label, std::string> tissues = options.tissues.empty() ? options.tissue_names : read_tissues(options.tissues);
  for (const auto& [label, name] : tissues) {
    if (label <= 0 || label > 65535) throw Error(ErrorCode::InvalidArgument, "tissue_names", std::to_string(label) + ": expected a label in 1..65535");
    // Names reach file names (surface patterns) and quoted fields: no control bytes, as read_tissues
    // refuses them in a file (a segmentation's names may have spaces, and so may these).
    if (name.empty() || std::any_of(name.begin(), name.end(), [](unsigned char c) { return c < 0x20 || c == 0x7f; }))
      throw Error(ErrorCode::InvalidArgument, "tissue_names", "label " + std::to_string(label) + ": \"" + printable_excerpt(name, 60) + "\" is not a name (empty, or a control character)");
    setup.write_options.label_names[label] = name;
    // A segmentation's segments are its tissues: a tissues table only renames them.
    if (options.labels.empty() && !segmentation_input) setup.labels.push_back(label);
  }
  setup.size_fields = read_size_fields(options);
  return setup;
}

// Meshes the image that `read` makes into an oracle, from the criteria to the check: everything of a run
// but the writing. `before_meshing` sees the oracle first (run_mesh checks the surface patterns' files
// against its labels there, so that a clash costs no meshing).
MeshResult mesh_oracle(const std::string& source, const MeshOptions& options, const RunSetup& setup, Reporter& reporter,
                       const std::function<std::unique_ptr<Oracle>(const OracleChoice&, MeshRunReport&)>& read,
                       const std::function<void(const Oracle&, const MeshRunReport&)>& before_meshing) {
  MeshResult result;
  MeshRunReport& report = result.report;
  report.input = source;
  report.options = options;
  report.tissue_names = setup.write_options.label_names;
  const auto warn = [&](const std::string& message) {
    report.warnings.push_back(message);
    reporter.log(LogLevel::Warning, message);
  };

  // A label map meshed to a volume tolerance gets an oracle whose labels have their voxels' volumes.
  const OracleChoice choice{setup.labels, !options.iso && options.volume_tolerance.value_or(setup.preset.volume_tolerance) > 0};
  const std::unique_ptr<Oracle> oracle = read(choice, report);
  // A segmentation's segments name its labels; the tissues' names, where given, override them.
  for (const Segment& segment : report.segments) report.tissue_names.emplace(static_cast<Label>(segment.label), segment.name);
  if (before_meshing) before_meshing(*oracle, report);
  check_anisotropy(report.geometry.spacing_mm, report.input);
  const SizeFields& size_fields = setup.size_fields;
  if (size_fields.cells_and_facets) check_size_field_covers(*size_fields.cells_and_facets, options.size_field, "size_field", report.geometry, report.input, warn);
  if (size_fields.facets_only) check_size_field_covers(*size_fields.facets_only, options.facet_size_field, "facet_size_field", report.geometry, report.input, warn);
  check_label_sizes(options, *oracle, report);
  const RefineCriteria criteria = refine_criteria(options, setup.preset, report.geometry.spacing_mm, *oracle, size_fields);
  PumpCriteria pump_criteria;
  pump_criteria.target = options.pump_target_angle_deg;
  pump_criteria.time_limit_s = options.pump_time_limit_s;
  validate(criteria, pump_criteria, options.pump);
  record_criteria(criteria, options, report);
  report.pump_target_angle_deg = pump_criteria.target;

  result.mesh = make_mesh(*oracle, criteria, pump_criteria, options, report, reporter);
  const TetMesh& mesh = result.mesh;
  report.vertices = static_cast<std::int64_t>(mesh.points.size());
  report.tets = static_cast<std::int64_t>(mesh.tets.size());
  report.faces = static_cast<std::int64_t>(mesh.faces.size());
  if (report.skipped_min_size > 0)
    reporter.log(LogLevel::Info, std::to_string(report.skipped_min_size) + " elements left unrefined below the minimum size of " + std::to_string(criteria.min_size_mm) + " mm");
  if (report.hit_max_vertices) warn("refinement stopped at the limit of " + std::to_string(criteria.max_vertices) + " vertices: the criteria are not met everywhere");
  if (report.hit_manifold_round_limit)
    warn("the manifold repair stopped after " + std::to_string(report.manifold_rounds) + " rounds: a label's surface may be left pinched");
  if (report.manifold_fix && report.manifold_fix->tets_relabelled > 0)
    reporter.log(LogLevel::Info, std::to_string(report.manifold_fix->tets_relabelled) + " tets relabelled where a label's surface was pinched");
  if (report.manifold_fix && report.manifold_fix->hit_round_limit)
    warn("the manifold fix stopped after " + std::to_string(report.manifold_fix->rounds) + " rounds with defects left");
  if (report.pump && report.pump->stopped_by == PumpStop::TimeLimit) warn("pumping stopped at its time limit; slivers may remain");
  const auto check_start = std::chrono::steady_clock::now();
  report.check = check_mesh(mesh, reporter, options.threads);
  report.check_s = seconds_since(check_start);
  const auto quality_start = std::chrono::steady_clock::now();
  report.quality = quality_report(mesh, options.threads);
  report.quality_s = seconds_since(quality_start);
  if (!report.check.ok()) warn("the mesh has defects: " + report.check.findings.front());
  // Every label meshed (the selected ones, or all of the image's) must be in the mesh.
  const std::vector<Label> meshed = oracle->labels();
  for (const Label label : meshed) {
    if (report.check.labels.count(label)) continue;
    const auto image = report.image_components.find(label);
    warn("label " + std::to_string(label) + " has no tetrahedron in the mesh" +
         (image == report.image_components.end() ? "" : " (" + std::to_string(image->second.face_connected) + " components in the image)"));
  }
  if (!report.dropped_components.empty()) {
    std::int64_t components = 0, voxels = 0;
    for (const auto& [label, d] : report.dropped_components) {
      components += d.components;
      voxels += d.voxels;
    }
    reporter.log(LogLevel::Info, std::to_string(components) + " fragments (" + std::to_string(voxels) + " voxels) under " +
                                     std::to_string(options.min_component_voxels) + " voxels took their neighbours' labels");
  }
  if (report.components_split_left > 0)
    warn(std::to_string(report.components_split_left) + " components of the image are split into pieces in the mesh (a neck thinner than the sampling)");
  if (report.components_split_below_min_size > 0)
    reporter.log(LogLevel::Info, std::to_string(report.components_split_below_min_size) + " components of the image are in pieces at necks thinner than the minimum size of " +
                                     std::to_string(criteria.min_size_mm) + " mm");
  if (report.components_missing > 0) warn(std::to_string(report.components_missing) + " small components of the image are not in the mesh");
  if (report.components_below_min_size > 0)
    reporter.log(LogLevel::Info, std::to_string(report.components_below_min_size) + " components smaller than the minimum size of " +
                                     std::to_string(criteria.min_size_mm) + " mm are not meshed");
  for (const auto& [label, image] : report.image_components) {
    const auto it = report.check.labels.find(label);
    if (it == report.check.labels.end()) continue;  // an unselected label, or one warned about above
    const int mesh_components = it->second.components;
    if (mesh_components < image.any_connected || mesh_components > image.face_connected)
      warn("label " + std::to_string(label) + ": " + std::to_string(mesh_components) + " components in the mesh, " + std::to_string(image.face_connected) +
           " face-connected and " + std::to_string(image.any_connected) + " corner-connected ones in the image");
  }

  report.peak_rss_mib = peak_rss_mib();
  return result;
}

// Writes the mesh to every output (and the report, if `report` is given), each to its temporary, then all
// renamed together (or, on an error or a cancel, none): a run leaves all its outputs and its report, or
// nothing. `input` (empty: none) is never overwritten.
void write_outputs(const std::filesystem::path& input, const TetMesh& mesh, const MeshOptions& options, const std::vector<MeshOutput>& meshes,
                   const MeshWriteOptions& write_options, MeshRunReport* report, Reporter& reporter) {
  OutputSet files;
  const auto t = std::chrono::steady_clock::now();
  const std::vector<SurfaceOutput> surfaces = surface_outputs(input, options, meshes, tet_labels(mesh), write_options);
  const std::size_t file_count = meshes.size() + surfaces.size();
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    reporter.throw_if_cancelled("write");
    reporter.progress("write", static_cast<double>(k) / static_cast<double>(file_count), meshes[k].path.filename().string());
    write_mesh(mesh, meshes[k].path, meshes[k].format, write_options, files);
  }
  write_surfaces(mesh, surfaces, write_options, files, reporter, meshes.size(), file_count);
  if (report) {
    report->write_s = seconds_since(t);
    report->peak_rss_mib = peak_rss_mib();
    if (!options.report.empty()) write_report(*report, options.report, files);
  }
  files.commit(reporter);
  reporter.progress("write", 1);
}

// mesh_image writes nothing: an output given to it would be silently dropped.
void check_no_outputs(const MeshOptions& options) {
  if (!options.outputs.empty() || !options.report.empty() || !options.formats.empty())
    throw Error(ErrorCode::InvalidArgument, "outputs", "mesh_image writes no file: write the result with write_mesh_outputs (or use run_mesh)");
}

}  // namespace

MeshResult mesh_image(Volume volume, const std::string& source, const MeshOptions& options, Reporter& reporter) {
  check_no_outputs(options);
  if (!options.segments.empty())
    throw Error(ErrorCode::InvalidArgument, "segments", "applies to 3D Slicer segmentation files (.seg.nrrd); the image in memory " + source + " is not one");
  if (options.sparse == "stream")
    throw Error(ErrorCode::InvalidArgument, "sparse", "stream reads a file slab by slab; the image in memory " + source + " is whole already (use on)");
  const RunSetup setup = run_setup(options, false);
  return mesh_oracle(source, options, setup, reporter, [&](const OracleChoice& choice, MeshRunReport& report) {
    const auto t = std::chrono::steady_clock::now();
    reporter.progress("read", 0);
    report.input_sha256 = volume_sha256(volume);
    return volume_oracle(std::move(volume), options, choice, report, reporter, t);
  }, {});
}

MeshResult mesh_image(const std::filesystem::path& input, const MeshOptions& options, Reporter& reporter) {
  check_no_outputs(options);
  const RunSetup setup = run_setup(options, is_segmentation_file(input));
  return mesh_oracle(input.string(), options, setup, reporter,
                     [&](const OracleChoice& choice, MeshRunReport& report) { return read_oracle(input, options, choice, report, reporter); }, {});
}

void write_mesh_outputs(const MeshResult& result, const std::vector<std::filesystem::path>& outputs, const std::vector<std::string>& formats,
                        Reporter& reporter) {
  MeshOptions options;
  options.outputs = outputs;
  options.formats = formats;
  const std::vector<MeshOutput> meshes = check_outputs({}, options);
  MeshWriteOptions write_options;
  write_options.label_names = result.report.tissue_names;
  write_options.threads = options.threads;
  write_outputs({}, result.mesh, options, meshes, write_options, nullptr, reporter);
}

MeshRunReport run_mesh(const std::filesystem::path& input, const MeshOptions& options, Reporter& reporter) {
  const std::vector<MeshOutput> meshes = check_outputs(input, options);
  const RunSetup setup = run_setup(options, is_segmentation_file(input));
  // The outputs name the labels as the report does: a segmentation's names are known once it is read.
  MeshWriteOptions write_options;
  write_options.threads = options.threads;
  MeshResult result = mesh_oracle(
      input.string(), options, setup, reporter,
      [&](const OracleChoice& choice, MeshRunReport& report) { return read_oracle(input, options, choice, report, reporter); },
      [&](const Oracle& oracle, const MeshRunReport& report) {
        write_options.label_names = report.tissue_names;
        surface_outputs(input, options, meshes, oracle.labels(), write_options);
      });
  write_outputs(input, result.mesh, options, meshes, write_options, &result.report, reporter);
  return std::move(result.report);
}

}  // namespace volmesh
