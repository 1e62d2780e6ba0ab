#include "volmesh/pipeline/inspect.hpp"

#include "image_oracle.hpp"

#include <nlohmann/json.hpp>

#include <cctype>
#include <cstdio>
#include <sstream>

#include "volmesh/core/error.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/oracle_vdb/vdb_oracle.hpp"
#include "volmesh/pipeline/mesh_case.hpp"

namespace volmesh {

namespace {

std::string fixed(double v, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, v);
  return buffer;
}

std::string triple(Vec3 v, int digits) { return fixed(v.x, digits) + " " + fixed(v.y, digits) + " " + fixed(v.z, digits); }

}  // namespace

std::array<double, 3> segment_palette_color(std::int64_t label) {
  // Twelve hues far apart, then the same again: label 1 red, 2 blue, 3 green, ...
  static constexpr std::array<std::array<double, 3>, 12> kPalette = {{{0.90, 0.10, 0.10}, {0.10, 0.45, 0.90}, {0.20, 0.75, 0.25}, {0.95, 0.80, 0.10},
                                                                      {0.60, 0.30, 0.80}, {0.95, 0.50, 0.10}, {0.10, 0.80, 0.80}, {0.90, 0.40, 0.70},
                                                                      {0.55, 0.35, 0.20}, {0.60, 0.85, 0.20}, {0.20, 0.25, 0.60}, {0.70, 0.70, 0.70}}};
  const std::int64_t n = static_cast<std::int64_t>(kPalette.size());
  return kPalette[static_cast<std::size_t>(((label - 1) % n + n) % n)];
}

namespace {

// The segments a label map is written with as a segmentation: one per label in the image (per label of
// the tissues table that is in it, when there is a table), named and coloured by the table, else by the
// segmentation it was read from, else by default.
std::vector<Segment> segments_of(const Volume& volume, const std::string& input, const std::vector<Segment>& read, const std::map<Label, Tissue>& table,
                                 const std::filesystem::path& table_path) {
  check_label_map(volume, input);
  std::map<std::int64_t, const Segment*> read_by_label;
  for (const Segment& s : read) read_by_label[s.label] = &s;
  std::vector<Segment> segments;
  for (const auto& [value, voxels] : label_voxel_counts(volume)) {
    if (value == 0 || (!table.empty() && !table.count(static_cast<Label>(value)))) continue;
    Segment s;
    s.label = value;
    if (const auto it = read_by_label.find(value); it != read_by_label.end()) {
      s.id = it->second->id;
      s.name = it->second->name;
      s.color_rgb = it->second->color_rgb;
    } else {
      s.id = "Segment_" + std::to_string(value);
      s.name = "label_" + std::to_string(value);  // as the mesh writers name an unnamed label
      s.color_rgb = segment_palette_color(value);
    }
    if (const auto it = table.find(static_cast<Label>(value)); it != table.end()) {
      s.name = it->second.name;
      if (it->second.color_rgb) s.color_rgb = *it->second.color_rgb;
    }
    segments.push_back(s);
  }
  if (segments.empty()) {
    std::string listed;
    for (const auto& [label, tissue] : table) listed += (listed.empty() ? "" : ", ") + std::to_string(label);
    throw Error(ErrorCode::InvalidArgument, "tissues", table_path.string() + ": none of its labels (" + listed + ") is in " + input);
  }
  return segments;
}

}  // namespace

void convert_image(const std::filesystem::path& input, const std::filesystem::path& output, const ConvertOptions& options) {
  std::string name = output.filename().string();
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const auto ends_with = [&](std::string_view ext) { return name.size() > ext.size() && name.compare(name.size() - ext.size(), ext.size(), ext) == 0; };
  const bool vdb = detail::is_vdb_file(output), segmentation = ends_with(".seg.nrrd");
  // Refused before reading what may be a large input.
  if (!vdb && !ends_with(".nrrd") && !ends_with(".nii") && !ends_with(".nii.gz") && !ends_with(".mha") && !ends_with(".inr") && !ends_with(".inr.gz"))
    throw Error(ErrorCode::InvalidArgument, output.string() + ": cannot write this image format (expected .vdb .seg.nrrd .nrrd .nii .nii.gz .mha .inr .inr.gz)");
  if (!options.tissues.empty() && !segmentation)
    throw Error(ErrorCode::InvalidArgument, "tissues", "names the segments of a .seg.nrrd output; " + output.string() + " is not one");
  const std::map<Label, Tissue> table = options.tissues.empty() ? std::map<Label, Tissue>() : read_tissue_table(options.tissues);
  ReadOptions read;
  read.dicom_series_uid = options.dicom_series_uid;
  read.dicom_resample = options.dicom_resample;
  ReadNotes notes;
  const Volume volume = read_volume(input, read, &notes);
  if (vdb) write_vdb(volume, output, "image");
  else if (segmentation) write_segmentation(volume, segments_of(volume, input.string(), notes.segments, table, options.tissues), output);
  else write_volume(volume, output);
}

ImageReport inspect_image(const std::filesystem::path& path, const InspectOptions& options) {
  if (detail::is_vdb_file(path)) {
    // A sparse grid is summarised from its stored values; it is never made dense.
    ImageReport report;
    report.path = path.string();
    report.format = "OpenVDB";
    report.summary = summarize_vdb(path, "");
    if (options.iso) {
      if (report.summary.is_label_map) throw Error(ErrorCode::InvalidArgument, report.path + ": holds a label grid: --iso does not apply");
      check_isovalue(report.summary.min, report.summary.max, *options.iso, report.path);
      report.iso = options.iso;
    }
    return report;
  }
  ReadOptions read;
  read.dicom_series_uid = options.dicom_series_uid;
  read.dicom_resample = options.dicom_resample;
  // A segmentation's overlapping segments are counted, not refused: info shows what the file holds.
  read.overlap = OverlapRule::First;
  ReadNotes notes;
  const Volume volume = read_volume(path, read, &notes);
  ImageReport report;
  report.path = path.string();
  report.format = is_segmentation_file(path) ? "3D Slicer segmentation (NRRD)" : std::string(format_name(image_format(path)));
  report.resampled = notes.resampled;
  report.segments = notes.segments;
  report.overlapping_voxels = notes.overlapping_voxels;
  VoxelMeaning meaning = options.meaning;
  if (options.iso) meaning = VoxelMeaning::Grey;  // an isovalue says the values are grey levels
  report.summary = summarize(volume, meaning);
  if (options.iso) {
    check_isovalue(volume, *options.iso, report.path);
    report.iso = options.iso;
    volume.visit([&](const auto& v) {
      for (auto x : v) report.voxels_above_iso += static_cast<double>(x) > *options.iso;
    });
  } else if (report.summary.is_label_map) {
    check_label_map(volume, report.path);
  }
  return report;
}

std::string to_text(const ImageReport& r) {
  const VolumeSummary& s = r.summary;
  const ImageGeometry& g = s.geometry;
  std::ostringstream out;
  out << "file:       " << r.path << " (" << r.format << ")\n";
  if (!r.resampled.empty()) out << "resampled:  onto a regular grid: " << r.resampled << "\n";
  out << "size:       " << g.size[0] << " x " << g.size[1] << " x " << g.size[2] << " voxels\n";
  out << "spacing:    " << triple(g.spacing_mm, 6) << " mm\n";
  out << "origin:     " << triple(g.origin_mm, 6) << " mm (LPS)\n";
  for (int row = 0; row < 3; ++row)
    out << (row == 0 ? "direction:  " : "            ")
        << triple({g.direction.m[row][0], g.direction.m[row][1], g.direction.m[row][2]}, 6) << "\n";
  out << "pixel type: " << to_string(s.type) << (s.is_label_map ? " (label map)" : " (grey level)") << "\n";
  out << "range:      " << s.min << " .. " << s.max << "\n";
  if (r.iso) {
    out << "isovalue:   " << *r.iso;
    if (r.format != "OpenVDB")
      out << ", " << r.voxels_above_iso << " voxels above ("
          << fixed(100.0 * static_cast<double>(r.voxels_above_iso) / static_cast<double>(g.voxel_count()), 2) << "%)";
    out << "\n";
  }
  if (s.is_label_map) {
    out << "labels:     " << s.labels.size() << "\n";
    out << "     label       voxels  components\n";
    for (const LabelInfo& l : s.labels) {
      char line[96];
      std::snprintf(line, sizeof line, "%10lld %12lld  %10s\n", static_cast<long long>(l.value),
                    static_cast<long long>(l.voxels),
                    l.value == 0 ? "background" : l.components < 0 ? "-" : std::to_string(l.components).c_str());
      out << line;
    }
  }
  if (!r.segments.empty()) {
    out << "segments:   " << r.segments.size() << "\n";
    out << "     label  layer  value  colour (r g b)      extent (i j k)          name (id)\n";
    for (const Segment& s : r.segments) {
      const auto& e = s.extent;
      char line[160];
      std::snprintf(line, sizeof line, "%10lld %6d %6lld  %5.3f %5.3f %5.3f  %s  ", static_cast<long long>(s.label), s.layer, static_cast<long long>(s.file_label),
                    s.color_rgb[0], s.color_rgb[1], s.color_rgb[2],
                    e[0] > e[1] ? "empty                 " : (std::to_string(e[0]) + ".." + std::to_string(e[1]) + " " + std::to_string(e[2]) + ".." + std::to_string(e[3]) + " " +
                                                              std::to_string(e[4]) + ".." + std::to_string(e[5])).c_str());
      out << line << s.name << " (" << s.id << ")\n";
    }
    if (r.overlapping_voxels > 0)
      out << "overlap:    " << r.overlapping_voxels << " voxels lie in two segments or more (counted above for the first; meshing refuses them unless an overlap rule is given)\n";
  }
  return out.str();
}

std::string to_json(const ImageReport& r) {
  const VolumeSummary& s = r.summary;
  const ImageGeometry& g = s.geometry;
  nlohmann::ordered_json j;
  j["path"] = r.path;
  j["format"] = r.format;
  if (!r.resampled.empty()) j["resampled"] = r.resampled;
  j["size"] = g.size;
  j["spacing_mm"] = {g.spacing_mm.x, g.spacing_mm.y, g.spacing_mm.z};
  j["origin_mm"] = {g.origin_mm.x, g.origin_mm.y, g.origin_mm.z};
  j["direction"] = g.direction.m;
  j["pixel_type"] = std::string(to_string(s.type));
  j["label_map"] = s.is_label_map;
  j["min"] = s.min;
  j["max"] = s.max;
  if (r.iso) {
    j["iso"] = *r.iso;
    if (r.format != "OpenVDB") j["voxels_above_iso"] = r.voxels_above_iso;
  }
  if (s.is_label_map) {
    j["labels"] = nlohmann::ordered_json::array();
    for (const LabelInfo& l : s.labels)
      j["labels"].push_back({{"label", l.value}, {"voxels", l.voxels},
                             {"components", l.components < 0 ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(l.components)}});
  }
  if (!r.segments.empty()) {
    j["segments"] = nlohmann::ordered_json::array();
    for (const Segment& s : r.segments)
      j["segments"].push_back({{"name", s.name}, {"id", s.id}, {"label", s.label}, {"layer", s.layer}, {"label_value", s.file_label},
                               {"color_rgb", s.color_rgb}, {"extent", s.extent}});
    j["overlapping_voxels"] = r.overlapping_voxels;
  }
  return j.dump(2) + "\n";
}

}  // namespace volmesh
