#include "volmesh/pipeline/inspect.hpp"

#include "image_oracle.hpp"

#include <nlohmann/json.hpp>

#include <cctype>
#include <cstdio>
#include <sstream>

#include "volmesh/core/error.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/oracle_vdb/vdb_oracle.hpp"

namespace volmesh {

namespace {

std::string fixed(double v, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, v);
  return buffer;
}

std::string triple(Vec3 v, int digits) { return fixed(v.x, digits) + " " + fixed(v.y, digits) + " " + fixed(v.z, digits); }

}  // namespace

void convert_image(const std::filesystem::path& input, const std::filesystem::path& output, const ConvertOptions& options) {
  std::string name = output.filename().string();
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const auto ends_with = [&](std::string_view ext) { return name.size() > ext.size() && name.compare(name.size() - ext.size(), ext.size(), ext) == 0; };
  const bool vdb = detail::is_vdb_file(output);
  // Refused before reading what may be a large input.
  if (!vdb && !ends_with(".nrrd") && !ends_with(".nii") && !ends_with(".nii.gz") && !ends_with(".mha") && !ends_with(".inr") && !ends_with(".inr.gz"))
    throw Error(ErrorCode::InvalidArgument, output.string() + ": cannot write this image format (expected .vdb .nrrd .nii .nii.gz .mha .inr .inr.gz)");
  ReadOptions read;
  read.dicom_series_uid = options.dicom_series_uid;
  read.dicom_resample = options.dicom_resample;
  const Volume volume = read_volume(input, read);
  if (vdb) write_vdb(volume, output, "image");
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
  ReadNotes notes;
  const Volume volume = read_volume(path, read, &notes);
  ImageReport report;
  report.path = path.string();
  report.format = std::string(format_name(image_format(path)));
  report.resampled = notes.resampled;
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
  return j.dump(2) + "\n";
}

}  // namespace volmesh
