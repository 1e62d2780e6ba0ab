// VolmeshTetMesh: volmesh as a 3D Slicer CLI module (Slicer Execution Model).
//
// Slicer runs the executable with --xml to learn its parameters (the description below), then with the
// command line it builds from them: "--longflag value" for each set parameter, booleans as a bare flag
// (other SEM runners send "--flag true|false", accepted too), indexed parameters (the output mesh) in
// index order, and "--returnparameterfile FILE" for the output parameters. Progress goes to stdout as
// <filter-progress> lines, flushed, so Slicer's progress bar moves.
//
// Slicer hands over images as files in LPS (NRRD) and reads the .vtu back; the mesh is written as
// MeshFormat::VtuSlicer, with field data SPACE = "LPS", so the model lands on the image.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <map>
#include <new>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "volmesh/core/error.hpp"
#include "volmesh/mesh_io/mesh_io.hpp"
#include "volmesh/mesh_io/report.hpp"
#include "volmesh/pipeline/console.hpp"
#include "volmesh/pipeline/mesh_case.hpp"

namespace {

constexpr const char* kName = "VolmeshTetMesh";

std::string module_xml() {
  return std::string(R"(<?xml version="1.0" encoding="utf-8"?>
<executable>
  <category>Surface Models</category>
  <title>Tetrahedral Mesh (volmesh)</title>
  <description><![CDATA[Makes a labeled tetrahedral mesh for finite-element simulation from a label map (one tissue per label) or from a scalar volume at an isovalue, with the Delaunay refinement of Oudot, Rineau and Yvinec followed by sliver pumping. The output is a VTK unstructured grid with cell data "Label" (the tissue) and "MinDihedral"; it is placed on the image (LPS). Sizes left at 0 are derived from the voxel spacing and the object's size. Documentation: the README of volmesh, section "3D Slicer".]]></description>
  <version>)") + std::string(volmesh::volmesh_version()) + R"(</version>
  <documentation-url></documentation-url>
  <license>GPL-3.0-or-later</license>
  <contributor>The volmesh developers</contributor>
  <parameters>
    <label>Input and output</label>
    <description><![CDATA[Give a label map, or a scalar volume with its isovalue.]]></description>
    <image type="label">
      <name>inputLabelMap</name>
      <longflag>inputLabelMap</longflag>
      <label>Input label map</label>
      <description><![CDATA[Segmentation: every non-zero label (or those listed below) becomes a tissue of the mesh.]]></description>
      <channel>input</channel>
    </image>
    <image type="scalar">
      <name>inputVolume</name>
      <longflag>inputVolume</longflag>
      <label>Input scalar volume</label>
      <description><![CDATA[Grey-level scan (CT, MRI) meshed where its value is above the isovalue.]]></description>
      <channel>input</channel>
    </image>
    <double>
      <name>isovalue</name>
      <longflag>isovalue</longflag>
      <label>Isovalue</label>
      <description><![CDATA[Scalar volume: the grey level of the boundary.]]></description>
      <default>0</default>
    </double>
    <boolean>
      <name>insideBelow</name>
      <longflag>insideBelow</longflag>
      <label>Object below the isovalue</label>
      <description><![CDATA[Scalar volume: the object is where the value is below the isovalue (default: above).]]></description>
      <default>false</default>
    </boolean>
    <string>
      <name>labels</name>
      <longflag>labels</longflag>
      <label>Labels</label>
      <description><![CDATA[Label map: comma-separated labels to mesh (empty: all non-zero labels).]]></description>
      <default></default>
    </string>
    <geometry type="model" fileExtensions=".vtu">
      <name>outputMesh</name>
      <label>Output tetrahedral mesh</label>
      <description><![CDATA[The tetrahedral mesh (.vtu).]]></description>
      <channel>output</channel>
      <index>0</index>
    </geometry>
  </parameters>
  <parameters advanced="true">
    <label>Mesh criteria</label>
    <description><![CDATA[Refinement criteria in mm and degrees; 0 means derived from the voxel spacing.]]></description>
    <string-enumeration>
      <name>preset</name>
      <longflag>preset</longflag>
      <label>Preset</label>
      <description><![CDATA[Sizes derived from the voxel spacing: coarse, default or fine.]]></description>
      <default>default</default>
      <element>coarse</element>
      <element>default</element>
      <element>fine</element>
    </string-enumeration>
    <double>
      <name>facetSize</name>
      <longflag>facetSize</longflag>
      <label>Facet size (mm)</label>
      <description><![CDATA[Largest surface Delaunay ball radius of a boundary triangle (0: from the preset).]]></description>
      <default>0</default>
      <constraints><minimum>0</minimum><maximum>1000</maximum><step>0.1</step></constraints>
    </double>
    <double>
      <name>facetDistance</name>
      <longflag>facetDistance</longflag>
      <label>Facet distance (mm)</label>
      <description><![CDATA[Largest distance from a boundary triangle to the true surface (0: from the preset).]]></description>
      <default>0</default>
      <constraints><minimum>0</minimum><maximum>100</maximum><step>0.05</step></constraints>
    </double>
    <double>
      <name>cellSize</name>
      <longflag>cellSize</longflag>
      <label>Cell size (mm)</label>
      <description><![CDATA[Largest tetrahedron circumradius (0: from the preset).]]></description>
      <default>0</default>
      <constraints><minimum>0</minimum><maximum>1000</maximum><step>0.1</step></constraints>
    </double>
    <double>
      <name>radiusEdge</name>
      <longflag>radiusEdge</longflag>
      <label>Radius-edge bound</label>
      <description><![CDATA[Largest circumradius / shortest edge of a tetrahedron.]]></description>
      <default>2</default>
      <constraints><minimum>1</minimum><maximum>10</maximum><step>0.1</step></constraints>
    </double>
    <double>
      <name>facetAngle</name>
      <longflag>facetAngle</longflag>
      <label>Facet angle (degrees)</label>
      <description><![CDATA[Smallest angle of a boundary triangle (at most 30).]]></description>
      <default>30</default>
      <constraints><minimum>0</minimum><maximum>30</maximum><step>1</step></constraints>
    </double>
    <double>
      <name>smooth</name>
      <longflag>smooth</longflag>
      <label>Label smoothing sigma (mm)</label>
      <description><![CDATA[Label map: Gaussian smoothing of the label boundaries (0: none).]]></description>
      <default>0</default>
      <constraints><minimum>0</minimum><maximum>20</maximum><step>0.1</step></constraints>
    </double>
    <double>
      <name>junctionDistance</name>
      <longflag>junctionDistance</longflag>
      <label>Junction distance (mm)</label>
      <description><![CDATA[Label map: largest distance of a mesh edge where three labels meet from the true junction curve; curve points are inserted where it is farther (0: not checked).]]></description>
      <default>0</default>
      <constraints><minimum>0</minimum><maximum>100</maximum><step>0.05</step></constraints>
    </double>
    <double>
      <name>volumeTolerance</name>
      <longflag>volumeTolerance</longflag>
      <label>Volume tolerance</label>
      <description><![CDATA[Label map: each label's interpolated surface is offset (at most 1/16 voxel) so its volume is its voxels'; then a label whose mesh volume is off by more than this fraction (and one voxel per component) is refined, up to 3 times (0: neither; default 0.01, from the preset when not given: coarse 0.02, fine 0.0075).]]></description>
      <default>0.01</default>
      <constraints><minimum>0</minimum><maximum>0.5</maximum><step>0.005</step></constraints>
    </double>
    <boolean>
      <name>skipPumping</name>
      <longflag>skipPumping</longflag>
      <label>Skip sliver pumping</label>
      <description><![CDATA[Leave the refined mesh as it is (faster; slivers remain).]]></description>
      <default>false</default>
    </boolean>
    <boolean>
      <name>skipPerturbation</name>
      <longflag>skipPerturbation</longflag>
      <label>Skip vertex perturbation</label>
      <description><![CDATA[Do not move the vertices of the tets that pumping left below 15 degrees (surface vertices move along the true surface; junctions stay).]]></description>
      <default>false</default>
    </boolean>
    <boolean>
      <name>quadratic</name>
      <longflag>quadratic</longflag>
      <label>Curved 10-node tetrahedra</label>
      <description><![CDATA[Order 2: a node on every edge, those of boundary and interface edges on the true surface, each element proved valid (VTK quadratic tetra cells).]]></description>
      <default>false</default>
    </boolean>
  </parameters>
  <parameters>
    <label>Results</label>
    <description><![CDATA[Figures of the mesh made.]]></description>
    <integer>
      <name>vertices</name>
      <label>Vertices</label>
      <description><![CDATA[Number of mesh vertices.]]></description>
      <channel>output</channel>
      <default>0</default>
    </integer>
    <integer>
      <name>tetrahedra</name>
      <label>Tetrahedra</label>
      <description><![CDATA[Number of tetrahedra.]]></description>
      <channel>output</channel>
      <default>0</default>
    </integer>
    <double>
      <name>minDihedral</name>
      <label>Smallest dihedral angle (degrees)</label>
      <description><![CDATA[Worst tetrahedron of the mesh.]]></description>
      <channel>output</channel>
      <default>0</default>
    </double>
    <double>
      <name>maxDihedral</name>
      <label>Largest dihedral angle (degrees)</label>
      <description><![CDATA[Worst tetrahedron of the mesh, the other way.]]></description>
      <channel>output</channel>
      <default>0</default>
    </double>
  </parameters>
</executable>
)";
}

// Slicer's progress protocol: one fraction for the whole run, the stages weighted by their usual share.
class SlicerReporter : public volmesh::Reporter {
 public:
  void progress(std::string_view stage, double fraction, std::string_view) override {
    static const std::map<std::string_view, std::pair<double, double>> kSpan = {
        {"read", {0.0, 0.05}}, {"oracle", {0.05, 0.1}}, {"refine", {0.1, 0.7}}, {"pump", {0.7, 0.9}}, {"perturb", {0.9, 0.93}},
        {"order2", {0.93, 0.95}}, {"write", {0.95, 1.0}}};
    const auto it = kSpan.find(stage);
    if (it == kSpan.end()) return;
    const double overall = it->second.first + (it->second.second - it->second.first) * std::clamp(fraction, 0.0, 1.0);
    if (overall < last_ + 0.01 && overall < 1) return;  // at most a hundred lines
    last_ = overall;
    std::printf("<filter-progress>%.3f</filter-progress>\n", overall);
    std::fflush(stdout);
  }
  void log(volmesh::LogLevel level, std::string_view message) override {
    if (level == volmesh::LogLevel::Debug) return;
    std::fprintf(stderr, "%s%.*s\n", level == volmesh::LogLevel::Warning ? "warning: " : "", static_cast<int>(message.size()), message.data());
  }
  bool cancel_requested() const override { return volmesh::interrupt_requested(); }

 private:
  double last_ = -1;
};

// The command line as Slicer and other SEM runners build it.
struct CommandLine {
  std::map<std::string, std::string> values;  // by long flag, without the dashes
  std::vector<std::string> positional;
};

// The parameters the description declares (its long flags) and the runner's own: one list, so that a
// parameter declared is a parameter accepted (volumeTolerance and skipPerturbation were declared in the
// description and refused as unknown by a second, hand-kept list).
std::set<std::string> known_parameters() {
  std::set<std::string> known = {"returnparameterfile", "processinformationaddress", "help", "version"};
  const std::string xml = module_xml(), open = "<longflag>", close = "</longflag>";
  for (auto at = xml.find(open); at != std::string::npos; at = xml.find(open, at)) {
    at += open.size();
    known.insert(xml.substr(at, xml.find(close, at) - at));
  }
  return known;
}

// The long flags of the description's <boolean> parameters, from the description too (quadratic, added
// to the description, was taken by a hand-kept list as a flag that needs a value).
bool is_boolean(const std::string& name) {
  static const std::set<std::string> booleans = [] {
    std::set<std::string> found;
    const std::string xml = module_xml(), open = "<longflag>", close = "</longflag>";
    for (auto at = xml.find("<boolean>"); at != std::string::npos; at = xml.find("<boolean>", at + 1)) {
      const auto end = xml.find("</boolean>", at), flag = xml.find(open, at);
      if (flag < end) found.insert(xml.substr(flag + open.size(), xml.find(close, flag) - flag - open.size()));
    }
    return found;
  }();
  return booleans.count(name) > 0;
}

CommandLine parse(int argc, char** argv) {
  CommandLine line;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.rfind("--", 0) != 0 || arg.size() == 2) {
      line.positional.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2), value;
    const auto eq = name.find('=');
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    } else if (name == "xml" || name == "help" || name == "version") {
      value = "true";
    } else if (is_boolean(name)) {
      // A bare flag means true; an explicit true/false (other SEM runners) is taken as given.
      if (i + 1 < argc && (std::string(argv[i + 1]) == "true" || std::string(argv[i + 1]) == "false")) value = argv[++i];
      else value = "true";
    } else if (i + 1 < argc) {
      value = argv[++i];
    } else {
      throw volmesh::Error(volmesh::ErrorCode::InvalidArgument, "--" + name + " needs a value");
    }
    line.values[name] = value;
  }
  return line;
}

double number(const CommandLine& line, const std::string& name, double fallback) {
  const auto it = line.values.find(name);
  if (it == line.values.end() || it->second.empty()) return fallback;
  try {
    std::size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used != it->second.size()) throw std::invalid_argument(it->second);
    return v;
  } catch (const std::logic_error&) {
    throw volmesh::Error(volmesh::ErrorCode::InvalidArgument, "--" + name + " " + it->second + ": not a number");
  }
}

std::string text(const CommandLine& line, const std::string& name) {
  const auto it = line.values.find(name);
  return it == line.values.end() ? "" : it->second;
}

bool flag(const CommandLine& line, const std::string& name) { return text(line, name) == "true"; }

int run(int argc, char** argv) {
  const CommandLine line = parse(argc, argv);
  if (flag(line, "xml")) {
    std::fputs(module_xml().c_str(), stdout);
    return 0;
  }
  if (flag(line, "version")) {
    std::printf("VolmeshTetMesh %s\n", std::string(volmesh::volmesh_version()).c_str());
    return 0;
  }
  if (flag(line, "help")) {
    std::fputs("VolmeshTetMesh: the volmesh tetrahedral mesher as a 3D Slicer CLI module.\n"
               "usage: VolmeshTetMesh (--inputLabelMap SEG | --inputVolume IMAGE --isovalue V) [options] OUT.vtu\n"
               "--xml prints the module description, with every option, its default and its range; --version the version.\n",
               stdout);
    return 0;
  }
  const std::set<std::string> known = known_parameters();
  for (const auto& [name, value] : line.values)
    if (!known.count(name))
      throw volmesh::Error(volmesh::ErrorCode::InvalidArgument, "unknown parameter --" + name + " (see --xml)");
  const std::string labels = text(line, "inputLabelMap"), scalars = text(line, "inputVolume");
  if (labels.empty() == scalars.empty())
    throw volmesh::Error(volmesh::ErrorCode::InvalidArgument, "give one input: --inputLabelMap or --inputVolume");
  if (line.positional.size() != 1) throw volmesh::Error(volmesh::ErrorCode::InvalidArgument, "expected one output mesh file (.vtu)");

  volmesh::MeshOptions options;
  if (!scalars.empty()) {
    options.iso = number(line, "isovalue", 0);
    options.inside_above = !flag(line, "insideBelow");
  }
  std::stringstream list(text(line, "labels"));
  for (std::string item; std::getline(list, item, ',');) {
    if (item.empty()) continue;
    char* end = nullptr;
    const long label = std::strtol(item.c_str(), &end, 10);
    if (*end != '\0' || label <= 0 || label > 65535)
      throw volmesh::Error(volmesh::ErrorCode::InvalidArgument, "--labels " + text(line, "labels") + ": expected labels 1..65535 separated by commas");
    options.labels.push_back(static_cast<volmesh::Label>(label));
  }
  options.preset = text(line, "preset").empty() ? "default" : text(line, "preset");
  options.facet_size_mm = number(line, "facetSize", 0);
  options.facet_distance_mm = number(line, "facetDistance", 0);
  options.cell_size_mm = number(line, "cellSize", 0);
  options.radius_edge = number(line, "radiusEdge", 2);
  options.facet_angle_deg = number(line, "facetAngle", 30);
  options.smooth_sigma_mm = number(line, "smooth", 0);
  options.junction_distance_mm = number(line, "junctionDistance", 0);
  if (line.values.count("volumeTolerance")) options.volume_tolerance = number(line, "volumeTolerance", 0.01);
  options.pump = !flag(line, "skipPumping");
  options.perturb = !flag(line, "skipPerturbation");
  options.order = flag(line, "quadratic") ? 2 : 1;
  options.outputs = {line.positional.front()};
  // Slicer names the output .vtu (fileExtensions) and only Slicer reads it: the variant that says SPACE =
  // "LPS", so Slicer need not fall back on its storage node's default coordinate system (LPS unless set
  // otherwise, with a warning in its log), which the plain .vtu, written for meshio, leaves it to.
  if (volmesh::mesh_format_for(options.outputs.front()) == volmesh::MeshFormat::Vtu)
    options.formats = {std::string(volmesh::to_string(volmesh::MeshFormat::VtuSlicer))};

  std::printf("<filter-start><filter-name>%s</filter-name><filter-comment>meshing %s</filter-comment></filter-start>\n", kName,
              (labels.empty() ? scalars : labels).c_str());
  std::fflush(stdout);
  volmesh::install_interrupt_handlers();
  SlicerReporter reporter;
  const std::string input = labels.empty() ? scalars : labels;
  const volmesh::MeshRunReport report = [&] {
    try {
      return volmesh::run_mesh(input, options, reporter);
    } catch (const std::bad_alloc&) {
      // Named after the image: Slicer's error log shows this line alone.
      throw volmesh::Error(volmesh::ErrorCode::Temporary, input + ": out of memory (meshing it needs more memory than this process may use)");
    }
  }();
  const std::string params = text(line, "returnparameterfile");
  if (!params.empty()) {
    std::ostringstream out;
    out << "vertices = " << report.vertices << "\ntetrahedra = " << report.tets << "\nminDihedral = " << report.quality.min_dihedral_deg
        << "\nmaxDihedral = " << report.quality.max_dihedral_deg << "\n";
    volmesh::write_text_file(params, out.str());
  }
  const double seconds = report.read_s + report.oracle_s + report.refine_s + report.pump_s + report.perturb_s + report.write_s;
  std::printf("<filter-progress>1</filter-progress>\n<filter-end><filter-name>%s</filter-name><filter-time>%.2f</filter-time></filter-end>\n",
              kName, seconds);
  std::fflush(stdout);
  std::fprintf(stderr, "%s", volmesh::to_text(report).c_str());
  return 0;
}

// This module's name for a parameter the library names (Error::parameter()): the flag Slicer passes.
std::string flag_of(const std::string& parameter) {
  static const std::map<std::string, std::string> kFlags = {
      {"iso", "--isovalue"},           {"preset", "--preset"},          {"facet_size_mm", "--facetSize"}, {"facet_distance_mm", "--facetDistance"},
      {"cell_size_mm", "--cellSize"},  {"radius_edge", "--radiusEdge"}, {"facet_angle_deg", "--facetAngle"}, {"smooth_sigma_mm", "--smooth"},
      {"junction_distance_mm", "--junctionDistance"}, {"volume_tolerance", "--volumeTolerance"}};
  const auto it = kFlags.find(parameter);
  return it != kFlags.end() ? it->second : parameter;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const volmesh::Error& e) {
    std::fprintf(stderr, "%s: error: %s\n", kName, e.message_naming(flag_of(e.parameter())).c_str());
    return volmesh::exit_status(e.code());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "%s: error: out of memory\n", kName);
    return volmesh::exit_status(volmesh::ErrorCode::Temporary);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: internal error: %s\n", kName, volmesh::one_line(e.what()).c_str());
    return volmesh::exit_status(volmesh::ErrorCode::Internal);
  }
}
