// The volmesh command. It parses options, calls the pipeline, prints, and turns volmesh::Error codes into
// the exit statuses documented in the README (sysexits: 64 usage, 65 bad data, 66 no input, 70 internal,
// 73 cannot create output, 75 temporary failure).
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <string>

#include "volmesh/core/error.hpp"
#include "volmesh/pipeline/batch.hpp"
#include "volmesh/pipeline/console.hpp"
#include "volmesh/pipeline/inspect.hpp"
#include "volmesh/pipeline/mesh_case.hpp"
#include "volmesh/pipeline/stats.hpp"

namespace {

// The command line's name for a parameter the library names (Error::parameter()).
std::string flag_of(const std::string& parameter) {
  static const std::map<std::string, std::string> kFlags = {
      {"facet_angle_deg", "--facet-angle"},
      {"facet_size_mm", "--facet-size"},
      {"facet_distance_mm", "--facet-distance"},
      {"cell_size_mm", "--cell-size"},
      {"radius_edge", "--radius-edge"},
      {"min_size_mm", "--min-size"},
      {"junction_distance_mm", "--junction-distance"},
      {"boundary_sliver_angle_deg", "--boundary-sliver-angle"},
      {"volume_tolerance", "--volume-tolerance"},
      {"max_vertices", "--max-vertices"},
      {"label_size_mm", "--label-size"},
      {"size_field", "--size-field"},
      {"facet_size_field", "--facet-size-field"},
      {"pump_target_angle_deg", "--pump-target-angle"},
      {"pump_time_limit_s", "--pump-time-limit"},
      {"preset", "--preset"},
      {"sparse", "--sparse"},
      {"threads", "--threads"},
      {"formats", "--format"},
      {"iso", "--iso"},
      {"smooth_sigma_mm", "--smooth"},
      {"min_component_voxels", "--min-component-voxels"},
      {"jobs", "--jobs"},
      {"timeout_s", "--timeout"},
      {"tissues", "--tissues"},
      {"segments", "--segments"},
      {"overlap", "--overlap"},
  };
  const auto it = kFlags.find(parameter);
  return it != kFlags.end() ? it->second : parameter;
}

}  // namespace

static int run(int argc, char** argv) {
  CLI::App app{"volmesh: tetrahedral meshes of medical images for finite-element simulation", "volmesh"};
  app.set_version_flag("--version", "volmesh " + std::string(volmesh::volmesh_version()));
  app.require_subcommand(1);
  app.footer(
      "Examples:\n"
      "  volmesh mesh testdata/skull_2.9.inr --iso 2.9 -o skull.vtu -o skull.msh --report skull.json\n"
      "  volmesh mesh testdata/liver.inr.gz --facet-size 2 --facet-distance 1 --cell-size 3 --radius-edge 3 -o liver.vtu\n"
      "  volmesh mesh labels.nrrd --tissues tissues.txt --preset fine -o seg.msh --format msh22 -o seg.inp --quiet\n"
      "  volmesh mesh labels.nrrd --tissues tissues.txt -o seg.vtu -o 'models/{name}.vtp'   # plus one closed model per tissue\n"
      "  volmesh mesh case.seg.nrrd --segments liver,tumour --overlap last -o case.inp   # a 3D Slicer segmentation, named by its segments\n"
      "  volmesh convert labels.nrrd labels.seg.nrrd --tissues colours.ctbl   # for 3D Slicer, with names and colours\n"
      "  volmesh mesh testdata/liver.inr.gz --order 2 -o liver.inp -o liver.feb   # curved 10-node tets for CalculiX and FEBio\n"
      "  volmesh info testdata/skull_2.9.inr --iso 2.9\n"
      "  volmesh info testdata/liver.inr.gz\n"
      "  volmesh convert big_labels.nrrd big_labels.vdb && volmesh mesh big_labels.vdb -o big.vtu\n"
      "  volmesh info /data/ct_folder --series 1.2.840.113619.2.55.3\n"
      "  volmesh batch cases.csv --out runs --jobs 2 -- --preset coarse\n"
      "  volmesh batch /data/segmentations --pattern '*.nii.gz' --out runs -o mesh.vtu -o mesh.inp\n"
      "  volmesh stats mesh.msh --json\n"
      "  volmesh stats skull.vtu --image testdata/skull_2.9.inr --iso 2.9\n"
      "Exit status: 0 ok, 64 usage, 65 bad data, 66 no input, 70 internal, 73 cannot create output, 75 retry,\n"
      "130 interrupted (Ctrl-C, SIGTERM or SIGHUP; no output file is left); batch: 1 if any case failed.");

  volmesh::InspectOptions inspect;
  std::string image, meaning = "auto";
  std::optional<double> iso;
  bool json = false;
  CLI::App* info = app.add_subcommand("info", "Print an image's geometry, value range and labels");
  info->add_option("IMAGE", image, "Image file (.nrrd .nhdr .seg.nrrd .nii .nii.gz .mha .mhd .inr .inr.gz) or DICOM folder")->required();
  info->add_option("--series", inspect.dicom_series_uid, "DICOM SeriesInstanceUID when the folder holds several");
  info->add_flag("--dicom-resample", inspect.dicom_resample, "DICOM: resample a series whose slices are not a regular grid (gantry tilt, uneven or missing slices) instead of refusing it");
  info->add_option("--as", meaning, "Read values as grey levels or labels (default: auto)")
      ->check(CLI::IsMember({"auto", "grey", "labels"}));
  info->add_option("--iso", iso, "Grey-level isovalue to check against the value range");
  info->add_flag("--json", json, "Print the summary as JSON");

  std::string convert_input, convert_output;
  volmesh::ConvertOptions convert_options;
  CLI::App* convert = app.add_subcommand("convert", "Write an image in another format, e.g. a huge label map as an OpenVDB sparse grid (.vdb)");
  convert->add_option("INPUT", convert_input, "Image file or DICOM folder")->required();
  convert->add_option("OUTPUT", convert_output, "Output image: .vdb .seg.nrrd (a 3D Slicer segmentation of a label map) .nrrd .nii .nii.gz .mha .inr .inr.gz")->required();
  convert->add_option("--tissues", convert_options.tissues,
                      ".seg.nrrd: a table of LABEL NAME lines (or a Slicer colour table, whose R G B colour the segments): one segment per label listed "
                      "that is in the image (default: one per label, label_<value>)");
  convert->add_option("--series", convert_options.dicom_series_uid, "DICOM SeriesInstanceUID when the folder holds several");
  convert->add_flag("--dicom-resample", convert_options.dicom_resample, "DICOM: resample a series whose slices are not a regular grid (gantry tilt, uneven or missing slices) instead of refusing it");

  volmesh::MeshOptions mesh_options;
  std::string mesh_input, inside = "above", report_path;
  std::vector<std::string> outputs;
  std::vector<int> label_list;
  bool mesh_json = false;
  CLI::App* mesh = app.add_subcommand("mesh", "Mesh an image: a grey-level scan at --iso, or a label map (one tissue per label)");
  mesh->add_option("INPUT", mesh_input, "Image file (.nrrd .seg.nrrd .nii .mha .inr .vdb ...) or DICOM folder")->required();
  mesh->add_option("-o,--output", outputs,
                   "Output mesh(es): .vtu .vtk .msh .mesh .inp .feb .stl .ply; or a pattern with {label} or {name} in its file name and "
                   ".stl .ply .obj .vtp after them (e.g. 'surf/{name}.vtp'): one closed surface per tissue label, {name} from --tissues "
                   "(label_<value> when unnamed); the folder must exist")
      ->required();
  mesh->add_option("--format", mesh_options.formats,
                   "Force the format of the outputs with its extension: msh22, msh41, msh41-binary, vtu-slicer (also vtu mesh inp feb stl ply)");
  mesh->add_option("--tissues", mesh_options.tissues,
                   "Label maps: a table of LABEL NAME lines (or a Slicer colour table): mesh and name those labels (a .seg.nrrd: only rename them)");
  mesh->add_option("--segments", mesh_options.segments,
                   "3D Slicer segmentation (.seg.nrrd): the segments to mesh, by name (default: all); each becomes a tissue named after it")
      ->delimiter(',');
  mesh->add_option("--overlap", mesh_options.overlap,
                   "3D Slicer segmentation: a voxel in two segments is refused (default), or goes to the first or last of them in the file")
      ->check(CLI::IsMember({"refuse", "first", "last"}));
  mesh->add_option("--preset", mesh_options.preset, "Default sizes from the voxel spacing: coarse, default or fine")
      ->check(CLI::IsMember({"coarse", "default", "fine"}));
  mesh->add_option("--sparse", mesh_options.sparse,
                   "Oracle storage: on (OpenVDB sparse grid), off (dense), auto (sparse for large, mostly empty images; streamed when larger than "
                   "half the memory), stream (NRRD/MetaImage read slab by slab into the sparse grid: images larger than memory)")
      ->check(CLI::IsMember({"auto", "on", "off", "stream"}));
  mesh->add_option("--threads", mesh_options.threads, "Threads for refinement, pumping, checking (0: the cores this process may use). The output is the same for any count");
  mesh->add_option("--iso", mesh_options.iso, "Grey level: mesh where the value is above (or below) this isovalue");
  mesh->add_option("--inside", inside, "Grey level: the object is above or below the isovalue")->check(CLI::IsMember({"above", "below"}));
  mesh->add_option("--labels", label_list, "Label maps: the labels to mesh (default: all non-zero)")->delimiter(',');
  mesh->add_option("--series", mesh_options.dicom_series_uid, "DICOM SeriesInstanceUID when the folder holds several");
  mesh->add_flag("--dicom-resample", mesh_options.dicom_resample, "DICOM: resample a series whose slices are not a regular grid (gantry tilt, uneven or missing slices) instead of refusing it");
  mesh->add_option("--smooth", mesh_options.smooth_sigma_mm, "Label maps: Gaussian smoothing of the labels, sigma in mm (0: none)");
  mesh->add_option("--min-component-voxels", mesh_options.min_component_voxels,
                   "Label maps: fragments of fewer voxels take their neighbours' label before meshing (default 0: keep all)");
  // Given on the command line, a size is a positive number of mm (the library's 0, "the preset's value",
  // is what leaving the option out means), and the radius-edge bound at least 1.
  const CLI::Validator positive_mm(
      [](std::string& text) {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        return *end == '\0' && std::isfinite(v) && v > 0 ? std::string() : "must be a positive number of mm, got " + text;
      },
      "MM > 0");
  const CLI::Validator at_least_one(
      [](std::string& text) {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        return *end == '\0' && std::isfinite(v) && v >= 1 ? std::string() : "must be a number >= 1 (no tetrahedron meets a bound below 1), got " + text;
      },
      "B >= 1");
  mesh->add_option("--facet-angle", mesh_options.facet_angle_deg, "Smallest boundary triangle angle, degrees (default 30)");
  mesh->add_option("--facet-size", mesh_options.facet_size_mm, "Largest surface Delaunay ball radius, mm (default 1.5 x spacing)")->check(positive_mm);
  mesh->add_option("--facet-distance", mesh_options.facet_distance_mm, "Largest distance to the true surface, mm (default 0.25 x spacing)")->check(positive_mm);
  mesh->add_option("--cell-size", mesh_options.cell_size_mm, "Largest tetrahedron circumradius, mm (default 2 x spacing)")->check(positive_mm);
  mesh->add_option("--radius-edge", mesh_options.radius_edge, "Largest circumradius / shortest edge of a tetrahedron (default 2)")->check(at_least_one);
  mesh->add_option("--min-size", mesh_options.min_size_mm, "Elements smaller than this (mm) are not refined further (default 0.1 x spacing)")->check(positive_mm);
  mesh->add_option("--junction-distance", mesh_options.junction_distance_mm,
                   "Label maps: largest distance of an edge where three labels meet from the true junction curve, mm; curve points are "
                   "inserted where it is farther (default 0: not checked)");
  std::vector<std::string> label_sizes;
  mesh->add_option("--label-size", label_sizes, "Per-label size bound, LABEL=MM (comma-separated list)")->delimiter(',');
  mesh->add_option("--size-field", mesh_options.size_field, "3-D image of size bounds in mm, in the patient frame, over the input");
  mesh->add_flag("--lipschitz", mesh_options.lipschitz_size_field, "Replace --size-field by its 1-Lipschitz lift (smooth grading)");
  mesh->add_option("--facet-size-field", mesh_options.facet_size_field, "Image of facet sizes in mm only (no bound inside)");
  mesh->add_flag("--no-facet-distance", mesh_options.no_facet_distance, "No facet distance bound (instead of the default)");
  mesh->add_flag("--no-cell-size", mesh_options.no_cell_size, "No cell size bound: tets refined by --radius-edge only");
  bool no_pump = false;
  mesh->add_option("--boundary-sliver-angle", mesh_options.boundary_sliver_angle_deg,
                   "Refine tets whose four vertices lie on the surface and whose smallest dihedral angle is below this, deg; "
                   "pumping cannot remove them without changing the boundary (default 10, 0 = off)");
  mesh->add_option("--volume-tolerance", mesh_options.volume_tolerance,
                   "Label maps: offset each label's interpolated surface (at most 1/16 voxel) so its volume is its voxels', then refine labels "
                   "whose mesh volume is off by more than this fraction (and one voxel), with a smaller facet distance, up to 3 times "
                   "(default 0.01; --preset coarse 0.02, fine 0.0075; 0 = neither)");
  bool no_manifold_fix = false, no_perturb = false;
  mesh->add_flag("--no-manifold-fix", no_manifold_fix, "Keep the refined labels where a surface is pinched (no relabelling of tets)");
  mesh->add_flag("--no-pump", no_pump, "Skip sliver pumping (weights that remove slivers; the boundary is kept)");
  mesh->add_flag("--no-perturb", no_perturb, "Skip vertex perturbation after pumping (moves vertices of tets still under the target angle; surface vertices stay on the surface)");
  mesh->add_option("--order", mesh_options.order,
                   "Element order: 1 linear tets (default), 2 10-node tets whose boundary and interface edge nodes lie on the true surface, "
                   "pulled back where needed so every element's Jacobian is provably positive");
  mesh->add_option("--pump-target-angle", mesh_options.pump_target_angle_deg, "Pump tets whose smallest dihedral angle is below this, deg (default 15)");
  mesh->add_option("--pump-time-limit", mesh_options.pump_time_limit_s, "Stop pumping after this many seconds (default: no limit)");
  mesh->add_option("--max-vertices", mesh_options.max_vertices, "Stop refining at this many vertices");
  mesh->add_option("--report", report_path,
                   "Write the JSON report here (default: beside the first output, <stem>.report.json; with only patterns, report.json in "
                   "the first one's folder)");
  mesh->add_flag("--json", mesh_json, "Print the report as JSON on stdout");
  bool quiet = false;
  mesh->add_flag("--quiet", quiet, "No progress and no summary; errors only (the report is still written)");

  std::string batch_source, batch_out;
  volmesh::BatchOptions batch_options;
  std::vector<std::string> batch_patterns, batch_outputs;
  CLI::App* batch = app.add_subcommand("batch", "Mesh many cases, each in its own process; resumable (a rerun skips finished cases)");
  batch->add_option("MANIFEST", batch_source, "CSV manifest (columns case_id, input, optional per-case options) or a folder of images")->required();
  batch->add_option("MESH_OPTIONS", batch_options.args, "After --: options for every case's volmesh mesh");
  batch->add_option("--out", batch_out, "Output folder: one subfolder per case, summary.csv and summary.json")->required();
  batch->add_option("--jobs", batch_options.jobs, "Cases run at once (default 1)");
  batch->add_option("--timeout", batch_options.timeout_s, "Stop a case after this many seconds and mark it failed (default: none)");
  batch->add_option("--pattern", batch_patterns, "Folder input: file name patterns (default *.nrrd *.nhdr *.nii *.nii.gz *.mha *.mhd *.inr *.inr.gz)");
  batch->add_option("-o,--output", batch_outputs, "Output file names inside each case folder (default mesh.vtu)");
  std::optional<int> case_index;
  batch->add_option("--case-index", case_index, "Run only the N-th case (1-based: 1 to the number of cases; a SLURM array task) and write no run summary");

  std::string mesh_path, svg_path;
  bool stats_json = false, strict = false;
  CLI::App* stats = app.add_subcommand("stats", "Validate a tetrahedral mesh and report its quality (any tool's mesh)");
  stats->add_option("MESH", mesh_path, "Mesh file (.vtu .msh .mesh)")->required();
  stats->add_flag("--json", stats_json, "Print the report as JSON");
  stats->add_flag("--strict", strict, "Exit 65 if the mesh has defects (inverted tets, holes, non-conforming faces)");
  stats->add_option("--svg", svg_path, "Also write the quality histograms as an SVG image");
  std::string surface_image, stats_inside = "above";
  std::optional<double> stats_iso;
  stats->add_option("--image", surface_image, "Also measure the distance of the boundary to this image's surface (the mesh's source)");
  stats->add_option("--iso", stats_iso, "With --image: the image is grey level, its surface at this isovalue (else a label map)");
  stats->add_option("--inside", stats_inside, "With --image and --iso: the object is above or below the isovalue")
      ->check(CLI::IsMember({"above", "below"}));

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "volmesh: usage error: " << volmesh::one_line(e.what()) << " (see volmesh --help)\n";
    return volmesh::exit_status(volmesh::ErrorCode::InvalidArgument);
  }

  try {
    if (info->parsed()) {
      inspect.meaning = meaning == "grey" ? volmesh::VoxelMeaning::Grey
                        : meaning == "labels" ? volmesh::VoxelMeaning::Labels
                                              : volmesh::VoxelMeaning::Auto;
      inspect.iso = iso;
      const volmesh::ImageReport report = volmesh::inspect_image(image, inspect);
      std::cout << (json ? volmesh::to_json(report) : volmesh::to_text(report));
    }
    if (convert->parsed()) volmesh::convert_image(convert_input, convert_output, convert_options);
    if (mesh->parsed()) {
      for (const std::string& item : label_sizes) {
        const auto eq = item.find('=');
        std::size_t used = 0;
        try {
          if (eq == std::string::npos) throw std::invalid_argument(item);
          const int label = std::stoi(item.substr(0, eq), &used);
          if (used != eq) throw std::invalid_argument(item);
          mesh_options.label_size_mm[label] = std::stod(item.substr(eq + 1));
        } catch (const std::logic_error&) {
          throw volmesh::Error(volmesh::ErrorCode::InvalidArgument, "--label-size " + item + ": expected LABEL=MM, e.g. 3=1.5");
        }
      }
      mesh_options.inside_above = inside == "above";
      mesh_options.pump = !no_pump;
      mesh_options.perturb = !no_perturb;
      mesh_options.manifold_fix = !no_manifold_fix;
      mesh_options.labels.assign(label_list.begin(), label_list.end());
      mesh_options.outputs.assign(outputs.begin(), outputs.end());
      mesh_options.report = report_path.empty() ? volmesh::default_report_path(mesh_options) : std::filesystem::path(report_path);
      volmesh::install_interrupt_handlers();
      volmesh::ConsoleReporter console(quiet ? volmesh::ConsoleReporter::Mode::Quiet : volmesh::ConsoleReporter::Mode::Auto);
      const volmesh::MeshRunReport report = volmesh::run_mesh(mesh_input, mesh_options, console);
      console.finish();
      if (mesh_json) std::cout << volmesh::to_json(report);
      else if (!quiet) std::cout << volmesh::to_text(report);
    }
    if (batch->parsed()) {
      std::error_code ec;
      if (batch_patterns.empty()) batch_patterns = {"*.nrrd", "*.nhdr", "*.nii", "*.nii.gz", "*.mha", "*.mhd", "*.inr", "*.inr.gz"};
      std::vector<volmesh::BatchCase> cases = std::filesystem::is_directory(batch_source, ec)
                                                        ? volmesh::scan_folder(batch_source, batch_patterns)
                                                        : volmesh::read_manifest(batch_source);
      if (case_index) {
        // 0 (a job array numbered from 0) ran every case in each task before: it is refused like any other
        // number outside 1..N.
        if (*case_index < 1 || *case_index > static_cast<int>(cases.size()))
          throw volmesh::Error(volmesh::ErrorCode::InvalidArgument, "--case-index " + std::to_string(*case_index) + ": cases are numbered 1 to " +
                                                                        std::to_string(cases.size()) + " (the manifest's order)");
        cases = {cases[static_cast<std::size_t>(*case_index - 1)]};
        batch_options.write_summary = false;
      }
      batch_options.out = batch_out;
      if (!batch_outputs.empty()) batch_options.outputs = batch_outputs;
      for (const std::string& name : batch_options.outputs)
        if (name.empty() || name.find('/') != std::string::npos)
          throw volmesh::Error(volmesh::ErrorCode::InvalidArgument, "batch -o " + name + ": give a file name, not a path");
      batch_options.volmesh = std::filesystem::read_symlink("/proc/self/exe", ec);
      if (ec) batch_options.volmesh = argv[0];
      // Each case runs this program's `mesh` in a forked copy of this process (no new start of it per case).
      const std::string program = argv[0];
      batch_options.run_in_child = [program](const std::vector<std::string>& args) {
        std::vector<std::string> words = {program};
        words.insert(words.end(), args.begin(), args.end());
        std::vector<char*> raw;
        for (std::string& w : words) raw.push_back(w.data());
        raw.push_back(nullptr);
        const int status = run(static_cast<int>(words.size()), raw.data());
        std::cout.flush();
        std::cerr.flush();
        return status;
      };
      volmesh::install_interrupt_handlers();
      volmesh::ConsoleReporter console;
      const volmesh::BatchResult result = volmesh::run_batch(cases, batch_options, console);
      console.finish();
      std::cout << "batch: " << result.ok << " done, " << result.skipped << " skipped (done before), " << result.failed << " failed"
                << (result.interrupted ? ", interrupted" : "") << (batch_options.write_summary ? "; summary in " + (std::filesystem::path(batch_out) / "summary.csv").string() : std::string())
                << "\n";
      if (result.interrupted) return volmesh::exit_status(volmesh::ErrorCode::Cancelled);
      if (result.failed > 0) return 1;
    }
    if (stats->parsed()) {
      std::optional<volmesh::SurfaceReference> reference;
      if (!surface_image.empty()) reference = volmesh::SurfaceReference{surface_image, stats_iso, stats_inside == "above"};
      else if (stats_iso) throw volmesh::Error(volmesh::ErrorCode::InvalidArgument, "stats: --iso needs --image");
      const volmesh::MeshStats report = volmesh::mesh_stats(mesh_path, reference);
      std::cout << (stats_json ? volmesh::to_json(report) : volmesh::to_text(report));
      if (!svg_path.empty()) volmesh::write_stats_svg(report, svg_path);
      if (strict && !report.check.ok()) {
        std::cerr << "volmesh: error: " << mesh_path << ": mesh has defects: " << report.check.findings.front() << "\n";
        return volmesh::exit_status(volmesh::ErrorCode::BadData);
      }
    }
    return 0;
  } catch (const volmesh::Error& e) {
    std::cerr << "volmesh: error: " << e.message_naming(flag_of(e.parameter())) << "\n";
    return volmesh::exit_status(e.code());
  } catch (const std::bad_alloc&) {
    // Named after the file the command works on: in a log of many runs, "out of memory" alone says nothing.
    const std::string& subject = info->parsed() ? image : convert->parsed() ? convert_input : mesh->parsed() ? mesh_input : batch->parsed() ? batch_source : mesh_path;
    std::cerr << "volmesh: error: " << subject << ": out of memory (" << app.get_subcommands().front()->get_name()
              << " needs more memory than this process may use; retrying with more may work)\n";
    return volmesh::exit_status(volmesh::ErrorCode::Temporary);
  } catch (const std::exception& e) {
    std::cerr << "volmesh: internal error: " << volmesh::one_line(e.what()) << "\n";
    return volmesh::exit_status(volmesh::ErrorCode::Internal);
  }
}

int main(int argc, char** argv) { return run(argc, argv); }
