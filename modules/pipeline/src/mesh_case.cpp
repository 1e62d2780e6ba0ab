#include "volmesh/pipeline/mesh_case.hpp"

#include <nlohmann/json.hpp>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>

#include "image_oracle.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/core/sha256.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/mesh_io/mesh_io.hpp"
#include "volmesh/mesh_io/report.hpp"
#include "volmesh/mesher/refine.hpp"
#include "volmesh/oracle/grey_oracle.hpp"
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
    const Vec3 u = geometry.world_to_index(world);
    std::int64_t i0[3];
    double t[3];
    for (int a = 0; a < 3; ++a) {
      const double clamped = std::clamp(u[a], 0.0, static_cast<double>(geometry.size[a] - 1));
      i0[a] = std::min<std::int64_t>(static_cast<std::int64_t>(clamped), std::max<std::int64_t>(geometry.size[a] - 2, 0));
      t[a] = geometry.size[a] > 1 ? clamped - static_cast<double>(i0[a]) : 0;
    }
    double value = 0;
    for (int c = 0; c < 8; ++c) {
      std::int64_t at[3];
      double w = 1;
      for (int a = 0; a < 3; ++a) {
        const int bit = (c >> a) & 1;
        at[a] = std::min(i0[a] + bit, geometry.size[a] - 1);
        w *= bit ? t[a] : 1 - t[a];
      }
      value += w * sizes[static_cast<std::size_t>(at[0] + geometry.size[0] * (at[1] + geometry.size[1] * at[2]))];
    }
    return value;
  }
};

SizeImage read_size_field(const std::filesystem::path& path, bool lipschitz) {
  const Volume v = read_volume(path);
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

std::map<Label, std::string> read_tissues(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorCode::NoInput, path.string() + ": cannot read the tissues file");
  std::map<Label, std::string> names;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    line = line.substr(0, line.find('#'));
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    long long label = 0;
    std::string name;
    if (!(fields >> label)) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      throw Error(ErrorCode::BadData, path.string() + ":" + std::to_string(number) + ": expected LABEL NAME, got \"" + line + "\"");
    }
    if (!(fields >> name) || label <= 0 || label > 65535)
      throw Error(ErrorCode::BadData, path.string() + ":" + std::to_string(number) + ": expected a label in 1..65535 and a name");
    if (!names.emplace(static_cast<Label>(label), name).second)
      throw Error(ErrorCode::BadData, path.string() + ":" + std::to_string(number) + ": label " + std::to_string(label) + " listed twice");
  }
  if (names.empty()) throw Error(ErrorCode::BadData, path.string() + ": no tissue listed");
  return names;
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
};
PresetFactors preset_factors(const std::string& name) {
  if (name == "coarse") return {3, 0.5, 4, 1.0 / 75, 1.0 / 20, 2};
  if (name == "default") return {1.5, 0.25, 2, 1.0 / 150, 1.0 / 40, 1};
  if (name == "fine") return {0.75, 0.125, 1, 1.0 / 300, 1.0 / 80, 0.75};
  throw Error(ErrorCode::InvalidArgument, "--preset " + name + ": expected coarse, default or fine");
}

// Each output's format: from its extension, unless a forced format has the same extension.
std::vector<MeshFormat> output_formats(const MeshOptions& options) {
  std::vector<MeshFormat> formats;
  for (const auto& out : options.outputs) formats.push_back(mesh_format_for(out));
  for (const std::string& name : options.formats) {
    const MeshFormat forced = parse_mesh_format(name);
    bool used = false;
    for (std::size_t k = 0; k < formats.size(); ++k)
      if (extension_of(forced) == extension_of(mesh_format_for(options.outputs[k]))) {
        formats[k] = forced;
        used = true;
      }
    if (!used) throw Error(ErrorCode::InvalidArgument, "--format " + name + ": no output ends in " + std::string(extension_of(forced)));
  }
  return formats;
}

}  // namespace

std::string_view volmesh_version() noexcept { return VOLMESH_VERSION; }

std::filesystem::path default_report_path(const MeshOptions& options) {
  if (options.outputs.empty()) return {};
  std::filesystem::path p = options.outputs.front();
  return p.replace_extension().string() + ".report.json";
}

MeshRunReport run_mesh(const std::filesystem::path& input, const MeshOptions& options, Reporter& reporter) {
  if (options.outputs.empty()) throw Error(ErrorCode::InvalidArgument, "no output: give -o FILE (.vtu .msh .mesh .inp .stl .ply)");
  // Refuse unknown extensions and missing folders before any work.
  for (const auto& out : options.outputs) {
    mesh_format_for(out);
    const std::filesystem::path folder = out.parent_path().empty() ? "." : out.parent_path();
    std::error_code ec;
    if (!std::filesystem::is_directory(folder, ec))
      throw Error(ErrorCode::CannotCreateOutput, out.string() + ": cannot write, folder " + folder.string() + " does not exist");
  }
  const std::vector<MeshFormat> formats = output_formats(options);
  const PresetFactors preset = preset_factors(options.preset);
  if (options.sparse != "auto" && options.sparse != "on" && options.sparse != "off")
    throw Error(ErrorCode::InvalidArgument, "--sparse " + options.sparse + ": expected auto, on or off");
  if (options.threads < 0) throw Error(ErrorCode::InvalidArgument, "--threads " + std::to_string(options.threads) + " must be >= 0");
  MeshWriteOptions write_options;
  std::vector<Label> labels = options.labels;
  if (!options.tissues.empty()) {
    for (const auto& [label, name] : read_tissues(options.tissues)) {
      write_options.label_names[label] = name;
      if (options.labels.empty()) labels.push_back(label);
    }
  }
  // Option files before the input, which may be large: a bad one is refused before any work.
  if (!options.size_field.empty() && !options.facet_size_field.empty())
    throw Error(ErrorCode::InvalidArgument, "--facet-size-field and --size-field: give one of them");
  std::shared_ptr<const SizeImage> size_field, facet_size_field;
  if (!options.size_field.empty()) size_field = std::make_shared<const SizeImage>(read_size_field(options.size_field, options.lipschitz_size_field));
  if (!options.facet_size_field.empty()) facet_size_field = std::make_shared<const SizeImage>(read_size_field(options.facet_size_field, false));
  MeshRunReport report;
  report.input = input.string();
  report.options = options;
  const auto warn = [&](const std::string& message) {
    report.warnings.push_back(message);
    reporter.log(LogLevel::Warning, message);
  };

  auto t = std::chrono::steady_clock::now();
  reporter.progress("read", 0);
  std::unique_ptr<Oracle> oracle;
  if (detail::is_vdb_file(input)) {
    // An OpenVDB file is already the sparse oracle's storage: read straight into it, no dense image.
    if (options.sparse == "off") throw Error(ErrorCode::InvalidArgument, report.input + ": a .vdb input is sparse; --sparse off does not apply");
    if (options.smooth_sigma_mm > 0) throw Error(ErrorCode::InvalidArgument, report.input + ": --smooth is not available for .vdb inputs");
    const bool grey_grid = vdb_grid_is_grey(input, "");
    if (grey_grid && !options.iso) throw Error(ErrorCode::InvalidArgument, report.input + ": holds a float (grey-level) grid: give --iso");
    if (!grey_grid && options.iso) throw Error(ErrorCode::InvalidArgument, report.input + ": holds a label grid: --iso does not apply");
    GreyOracleOptions grey;
    grey.iso = options.iso.value_or(0);
    grey.inside_above = options.inside_above;
    LabelOracleOptions label_options;
    label_options.labels = labels;
    oracle = read_vdb_oracle(input, "", grey, label_options, &report.geometry);
    report.input_sha256 = sha256_of_path(input);
    report.sparse_oracle = true;
    report.read_s = seconds_since(t);
    reporter.progress("read", 1);
    reporter.throw_if_cancelled("read");
  } else {
    ReadOptions read;
    read.dicom_series_uid = options.dicom_series_uid;
    // The image is dropped once the oracle holds what it needs: on a large scan it is as big as the oracle.
    auto volume = std::make_unique<const Volume>(read_volume(input, read));
    report.input_sha256 = sha256_of_path(input);
    report.geometry = volume->geometry();
    report.read_s = seconds_since(t);
    reporter.progress("read", 1);
    reporter.throw_if_cancelled("read");

    t = std::chrono::steady_clock::now();
    reporter.progress("oracle", 0);
    detail::ImageOracleOptions oracle_options;
    oracle_options.iso = options.iso;
    oracle_options.inside_above = options.inside_above;
    oracle_options.labels = labels;
    oracle_options.smooth_sigma_mm = options.smooth_sigma_mm;
    oracle_options.sparse = options.sparse == "on" ? detail::SparseMode::On : options.sparse == "off" ? detail::SparseMode::Off : detail::SparseMode::Auto;
    oracle = detail::make_image_oracle(*volume, oracle_options, report.input, &report.sparse_oracle);
    volume.reset();
    report.oracle_s = seconds_since(t);
  }
  reporter.progress("oracle", 1);
  reporter.throw_if_cancelled("oracle");
  const Vec3 spacing = report.geometry.spacing_mm;

  const double largest = std::max({spacing.x, spacing.y, spacing.z}), smallest = std::min({spacing.x, spacing.y, spacing.z});
  const Box3 object = oracle->bounding_box();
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
  criteria.max_vertices = options.max_vertices;
  criteria.boundary_sliver_angle_deg = options.boundary_sliver_angle_deg;
  for (const auto& [label, size] : options.label_size_mm) {
    criteria.cell_size_per_label[label] = size;
    criteria.facet_size_per_label[label] = size;
  }
  if (size_field) criteria.cell_size_field = criteria.facet_size_field = size_field_at(size_field, *oracle);
  if (facet_size_field) criteria.facet_size_field = size_field_at(facet_size_field, *oracle);
  criteria.pump.enabled = options.pump;
  criteria.pump.target = options.pump_target_angle_deg;
  criteria.pump.time_limit_s = options.pump_time_limit_s;
  report.facet_angle_deg = criteria.facet_angle_deg;
  report.facet_size_mm = criteria.facet_size_mm;
  report.facet_distance_mm = criteria.facet_distance_mm;
  report.cell_size_mm = criteria.cell_size_mm;
  report.radius_edge = criteria.radius_edge;
  report.min_size_mm = criteria.min_size_mm;
  report.boundary_sliver_angle_deg = criteria.boundary_sliver_angle_deg;
  report.size_field = options.size_field.string();
  report.facet_size_field = options.facet_size_field.string();

  t = std::chrono::steady_clock::now();
  const RefineResult refined = refine(*oracle, criteria, reporter);
  report.pump = refined.pump;
  report.pump_target_angle_deg = criteria.pump.target;
  report.pump_s = refined.pump.seconds;
  report.refine_s = seconds_since(t) - report.pump_s;
  report.vertices = static_cast<std::int64_t>(refined.mesh.points.size());
  report.tets = static_cast<std::int64_t>(refined.mesh.tets.size());
  report.faces = static_cast<std::int64_t>(refined.mesh.faces.size());
  report.insertions_r1 = refined.insertions_r1;
  report.insertions_r2 = refined.insertions_r2;
  report.insertions_r31 = refined.insertions_r31;
  report.insertions_r32 = refined.insertions_r32;
  report.insertions_boundary_sliver = refined.insertions_boundary_sliver;
  report.insertions_manifold = refined.insertions_manifold;
  report.hit_max_vertices = refined.hit_max_vertices;
  report.skipped_min_size = refined.skipped_min_size;
  if (refined.skipped_min_size > 0)
    reporter.log(LogLevel::Info, std::to_string(refined.skipped_min_size) + " elements left unrefined below --min-size " + std::to_string(criteria.min_size_mm) + " mm");
  if (refined.hit_max_vertices) warn("refinement stopped at --max-vertices " + std::to_string(criteria.max_vertices) + ": the criteria are not met everywhere");
  if (refined.pump.ran && refined.pump.stopped_by == "time limit") warn("pumping stopped at --pump-time-limit; slivers may remain");
  report.check = check_mesh(refined.mesh);
  report.quality = quality_report(refined.mesh);
  if (!report.check.ok()) warn("the mesh has defects: " + report.check.findings.front());
  for (const Label label : labels)
    if (!report.check.labels.count(label)) warn("label " + std::to_string(label) + " has no tetrahedron in the mesh");

  reporter.throw_if_cancelled("write");
  t = std::chrono::steady_clock::now();
  reporter.progress("write", 0);
  for (std::size_t k = 0; k < options.outputs.size(); ++k) write_mesh(refined.mesh, options.outputs[k], formats[k], write_options);
  report.write_s = seconds_since(t);
  reporter.progress("write", 1);
  report.peak_rss_mib = peak_rss_mib();
  return report;
}

namespace {

// "2 mm", "none", or the field image (and the constant bound, if any, that also applies).
std::string bound_text(double mm, const std::string& field) {
  char text[64];
  std::snprintf(text, sizeof text, "%.3g mm", mm);
  if (field.empty()) return mm > 0 ? text : "none";
  return mm > 0 ? field + " and " + text : field;
}

nlohmann::ordered_json bound_json(double mm) { return mm > 0 ? nlohmann::ordered_json(mm) : nlohmann::ordered_json(nullptr); }

}  // namespace

std::string to_text(const MeshRunReport& r) {
  char line[1024];
  const std::string facet_field = r.facet_size_field.empty() ? r.size_field : r.facet_size_field;
  std::snprintf(line, sizeof line,
                "criteria: facet angle %.3g deg, facet size %s, facet distance %s, cell size %s, radius-edge %.3g, min size %.3g mm, "
                "boundary slivers below %.3g deg\n",
                r.facet_angle_deg, bound_text(r.facet_size_mm, facet_field).c_str(), bound_text(r.facet_distance_mm, "").c_str(),
                bound_text(r.cell_size_mm, r.size_field).c_str(), r.radius_edge, r.min_size_mm, r.boundary_sliver_angle_deg);
  const std::string criteria = line;
  std::snprintf(line, sizeof line,
                "%s: %lld vertices, %lld tets, %lld boundary/interface triangles\n"
                "%s"
                "insertions: R1 %lld, R2 %lld, R3.1 %lld, R3.2 %lld, manifold repair %lld, boundary slivers %lld%s\n"
                "dihedral: min %.2f deg, max %.2f deg; %lld tets under 10 deg\n"
                "time: read %.2f s, oracle %.2f s, refine %.2f s, pump %.2f s, write %.2f s\n",
                r.input.c_str(), static_cast<long long>(r.vertices), static_cast<long long>(r.tets), static_cast<long long>(r.faces),
                criteria.c_str(), static_cast<long long>(r.insertions_r1),
                static_cast<long long>(r.insertions_r2), static_cast<long long>(r.insertions_r31), static_cast<long long>(r.insertions_r32),
                static_cast<long long>(r.insertions_manifold), static_cast<long long>(r.insertions_boundary_sliver), r.hit_max_vertices ? " (stopped at --max-vertices)" : "", r.quality.min_dihedral_deg, r.quality.max_dihedral_deg,
                static_cast<long long>(r.quality.tets_below_10_deg), r.read_s, r.oracle_s, r.refine_s, r.pump_s, r.write_s);
  std::string text = line;
  if (r.skipped_min_size > 0) text += "min size: " + std::to_string(r.skipped_min_size) + " elements left unrefined below it\n";
  if (r.pump.ran) {
    std::snprintf(line, sizeof line, "pump: %lld weights changed; tets under %.3g deg %lld -> %lld, min dihedral %.2f -> %.2f deg (stopped by %s)\n",
                  static_cast<long long>(r.pump.pumped), r.pump_target_angle_deg, static_cast<long long>(r.pump.slivers_before),
                  static_cast<long long>(r.pump.slivers_after), r.pump.min_quality_before, r.pump.min_quality_after, r.pump.stopped_by.c_str());
    text += line;
  }
  for (const auto& [label, t] : r.check.labels) {
    std::snprintf(line, sizeof line, "label %d: %lld tets, %d components, boundary Euler characteristic %lld, volume %.1f mm3\n", label,
                  static_cast<long long>(t.tets), t.components, static_cast<long long>(t.euler_characteristic), t.volume_mm3);
    text += line;
  }
  text += r.check.ok() ? "valid: yes\n" : "valid: no\n";
  for (const std::string& w : r.warnings) text += "warning: " + w + "\n";
  for (const std::string& f : r.check.findings) text += "finding: " + f + "\n";
  return text;
}

std::string to_json(const MeshRunReport& r) {
  nlohmann::ordered_json j;
  j["volmesh_version"] = std::string(volmesh_version());
  j["input"] = r.input;
  j["input_sha256"] = r.input_sha256;
  const ImageGeometry& g = r.geometry;
  nlohmann::ordered_json direction = nlohmann::ordered_json::array();
  for (const auto& row : g.direction.m) direction.push_back({row[0], row[1], row[2]});
  j["input_geometry"] = {{"size", {g.size[0], g.size[1], g.size[2]}},
                         {"spacing_mm", {g.spacing_mm.x, g.spacing_mm.y, g.spacing_mm.z}},
                         {"origin_mm", {g.origin_mm.x, g.origin_mm.y, g.origin_mm.z}},
                         {"direction", direction},
                         {"frame", "LPS"}};
  const MeshOptions& o = r.options;
  nlohmann::ordered_json outputs = nlohmann::ordered_json::array(), label_sizes = nlohmann::ordered_json::object();
  for (const auto& out : o.outputs) outputs.push_back(out.string());
  for (const auto& [label, size] : o.label_size_mm) label_sizes[std::to_string(label)] = size;
  const auto path_or_null = [](const std::filesystem::path& p) { return p.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(p.string()); };
  j["parameters"] = {{"kind", o.iso ? "grey" : "labels"},
                     {"iso", o.iso ? nlohmann::ordered_json(*o.iso) : nlohmann::ordered_json(nullptr)},
                     {"inside", o.inside_above ? "above" : "below"},
                     {"labels", o.labels},
                     {"tissues", path_or_null(o.tissues)},
                     {"series", o.dicom_series_uid},
                     {"smooth_sigma_mm", o.smooth_sigma_mm},
                     {"sparse", o.sparse},
                     {"preset", o.preset},
                     {"facet_angle_deg", o.facet_angle_deg},
                     {"facet_size_mm", o.facet_size_mm},
                     {"facet_distance_mm", o.facet_distance_mm},
                     {"cell_size_mm", o.cell_size_mm},
                     {"radius_edge", o.radius_edge},
                     {"min_size_mm", o.min_size_mm},
                     {"boundary_sliver_angle_deg", o.boundary_sliver_angle_deg},
                     {"max_vertices", o.max_vertices},
                     {"label_size_mm", label_sizes},
                     {"size_field", path_or_null(o.size_field)},
                     {"lipschitz", o.lipschitz_size_field},
                     {"facet_size_field", path_or_null(o.facet_size_field)},
                     {"no_facet_distance", o.no_facet_distance},
                     {"no_cell_size", o.no_cell_size},
                     {"pump", o.pump},
                     {"pump_target_angle_deg", o.pump_target_angle_deg},
                     {"pump_time_limit_s", o.pump_time_limit_s},
                     {"threads", o.threads},
                     {"outputs", outputs},
                     {"formats", o.formats}};
  j["oracle"] = r.sparse_oracle ? "sparse (OpenVDB)" : "dense";
  j["criteria"] = {{"facet_angle_deg", r.facet_angle_deg},
                   {"facet_size_mm", bound_json(r.facet_size_mm)},
                   {"facet_distance_mm", bound_json(r.facet_distance_mm)},
                   {"cell_size_mm", bound_json(r.cell_size_mm)},
                   {"radius_edge", r.radius_edge},
                   {"min_size_mm", r.min_size_mm},
                   {"boundary_sliver_angle_deg", bound_json(r.boundary_sliver_angle_deg)},
                   {"size_field", r.size_field.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(r.size_field)},
                   {"facet_size_field", r.facet_size_field.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(r.facet_size_field)}};
  j["skipped_min_size"] = r.skipped_min_size;
  j["vertices"] = r.vertices;
  j["tets"] = r.tets;
  j["faces"] = r.faces;
  j["insertions"] = {{"R1", r.insertions_r1}, {"R2", r.insertions_r2}, {"R3.1", r.insertions_r31}, {"R3.2", r.insertions_r32}, {"manifold", r.insertions_manifold},
                       {"boundary_sliver", r.insertions_boundary_sliver}};
  j["hit_max_vertices"] = r.hit_max_vertices;
  j["seconds"] = {{"read", r.read_s}, {"oracle", r.oracle_s}, {"refine", r.refine_s}, {"pump", r.pump.ran ? nlohmann::ordered_json(r.pump_s) : nlohmann::ordered_json(nullptr)}, {"write", r.write_s}};
  if (r.pump.ran)
    j["pump"] = {{"target_angle_deg", r.pump_target_angle_deg}, {"weights_changed", r.pump.pumped}, {"slivers_before", r.pump.slivers_before},
                 {"slivers_after", r.pump.slivers_after}, {"min_dihedral_before_deg", r.pump.min_quality_before},
                 {"min_dihedral_after_deg", r.pump.min_quality_after}, {"stopped_by", r.pump.stopped_by}};
  j["peak_rss_mib"] = r.peak_rss_mib;
  j["warnings"] = r.warnings;
  const nlohmann::ordered_json quality = nlohmann::ordered_json::parse(quality_json(r.quality, r.check));
  for (auto it = quality.begin(); it != quality.end(); ++it) j[it.key()] = it.value();
  return j.dump(2) + "\n";
}

void write_report(const MeshRunReport& report, const std::filesystem::path& path) { write_text_file(path, to_json(report)); }

}  // namespace volmesh
