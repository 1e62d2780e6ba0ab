#include "volmesh/pipeline/stats.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "image_oracle.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/mesh_io/mesh_io.hpp"
#include "volmesh/mesh_io/report.hpp"

namespace volmesh {

MeshStats mesh_stats(const std::filesystem::path& path, const std::optional<SurfaceReference>& reference) {
  const TetMesh mesh = read_mesh(path);
  MeshStats s;
  s.path = path.string();
  s.points = static_cast<std::int64_t>(mesh.points.size());
  s.tets = static_cast<std::int64_t>(mesh.tets.size());
  s.faces = static_cast<std::int64_t>(mesh.faces.size());
  s.order = mesh.quadratic() ? 2 : 1;
  s.edge_nodes = static_cast<std::int64_t>(mesh.edge_nodes.points.size());
  s.check = check_mesh(mesh, null_reporter(), 0);  // every core: the same result for any count
  s.quality = quality_report(mesh, 0);
  if (reference) {
    Volume image = read_volume(reference->image);
    const ImageGeometry geometry = image.geometry();
    detail::ImageOracleOptions options;
    options.iso = reference->iso;
    options.inside_above = reference->inside_above;
    const auto oracle = detail::make_image_oracle(std::move(image), options, reference->image.string());
    // Far enough for any reasonable approximation error, near enough not to reach other parts of thin
    // shapes: 4 voxels.
    const Vec3 spacing = geometry.spacing_mm;
    s.search_radius_mm = 4 * std::max({spacing.x, spacing.y, spacing.z});
    s.reference = reference->image.string();
    s.surface_distance = boundary_distance(mesh, [&](Vec3 p) { return detail::surface_distance(*oracle, geometry, p, s.search_radius_mm); });
  }
  return s;
}

std::string to_text(const MeshStats& s) {
  std::ostringstream out;
  char line[256];
  out << "file:        " << s.path << "\n";
  out << "points:      " << s.points << "\ntets:        " << s.tets << (s.order == 2 ? " (10-node, " + std::to_string(s.edge_nodes) + " mid-edge nodes)" : "")
      << "\nfaces:       " << s.faces << " (boundary and interface)\n";
  std::snprintf(line, sizeof line, "dihedral:    min %.2f deg, max %.2f deg; %lld tets under 10 deg, %lld over 170 deg\n",
                s.quality.min_dihedral_deg, s.quality.max_dihedral_deg, static_cast<long long>(s.quality.tets_below_10_deg),
                static_cast<long long>(s.quality.tets_above_170_deg));
  out << line;
  std::snprintf(line, sizeof line, "radius ratio: min %.4f, mean %.4f (regular tet 1/3); max radius-edge %.3f\n", s.quality.min_radius_ratio,
                s.quality.mean_radius_ratio, s.quality.max_radius_edge);
  out << line;
  if (s.surface_distance) {
    std::snprintf(line, sizeof line, "surface distance: max %.4f mm, mean %.4f mm over %lld points (to %s, searched to %.2f mm)\n",
                  s.surface_distance->max_mm, s.surface_distance->mean_mm, static_cast<long long>(s.surface_distance->samples), s.reference.c_str(),
                  s.search_radius_mm);
    out << line;
  }
  out << "     label      tets  components  surface  euler   volume_mm3    area_mm2\n";
  for (const auto& [label, t] : s.check.labels) {
    std::snprintf(line, sizeof line, "%10d %9lld %11d %8d %6lld %12.4f %11.4f\n", label, static_cast<long long>(t.tets), t.components,
                  t.surface_components, static_cast<long long>(t.euler_characteristic), t.volume_mm3, t.boundary_area_mm2);
    out << line;
  }
  if (s.check.ok()) {
    out << "valid:       yes (positive tets, conforming, closed manifold label surfaces)\n";
  } else {
    out << "valid:       no\n";
    for (const std::string& f : s.check.findings) out << "finding:     " << f << "\n";
  }
  return out.str();
}

std::string to_json(const MeshStats& s) {
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(quality_json(s.quality, s.check));
  nlohmann::ordered_json out;
  out["path"] = s.path;
  out["points"] = s.points;
  out["tets"] = s.tets;
  out["faces"] = s.faces;
  out["order"] = s.order;
  out["edge_nodes"] = s.edge_nodes;
  for (auto it = j.begin(); it != j.end(); ++it) out[it.key()] = it.value();
  if (s.surface_distance)
    out["surface_distance"] = {{"reference", s.reference},
                               {"max_mm", s.surface_distance->max_mm},
                               {"mean_mm", s.surface_distance->mean_mm},
                               {"samples", s.surface_distance->samples},
                               {"search_radius_mm", s.search_radius_mm}};
  return out.dump(2) + "\n";
}

void write_stats_svg(const MeshStats& stats, const std::filesystem::path& svg) {
  write_text_file(svg, quality_svg(stats.quality, stats.path));
}

}  // namespace volmesh
