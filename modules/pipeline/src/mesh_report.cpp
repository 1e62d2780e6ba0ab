// The text and JSON forms of a `volmesh mesh` run's report.
#include <nlohmann/json.hpp>

#include <cstdio>

#include "volmesh/mesh_io/report.hpp"
#include "volmesh/pipeline/mesh_case.hpp"

namespace volmesh {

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
                "insertions: R1 %lld, R2 %lld, R3.1 %lld, R3.2 %lld, manifold repair %lld (%d rounds), boundary slivers %lld%s\n"
                "dihedral: min %.2f deg, max %.2f deg; %lld tets under 10 deg\n"
                "time: read %.2f s, oracle %.2f s, refine %.2f s, pump %.2f s, perturb %.2f s, order 2 %.2f s, check %.2f s, quality %.2f s, write %.2f s\n",
                r.input.c_str(), static_cast<long long>(r.vertices), static_cast<long long>(r.tets), static_cast<long long>(r.faces),
                criteria.c_str(), static_cast<long long>(r.insertions_r1),
                static_cast<long long>(r.insertions_r2), static_cast<long long>(r.insertions_r31), static_cast<long long>(r.insertions_r32),
                static_cast<long long>(r.insertions_manifold), r.manifold_rounds, static_cast<long long>(r.insertions_boundary_sliver), r.hit_max_vertices ? " (stopped at the vertex limit)" : "", r.quality.min_dihedral_deg, r.quality.max_dihedral_deg,
                static_cast<long long>(r.quality.tets_below_10_deg), r.read_s, r.oracle_s, r.refine_s, r.pump_s, r.perturb_s, r.order2_s, r.check_s, r.quality_s, r.write_s);
  std::string text = line;
  if (!r.input_resampled.empty()) text += "input resampled onto a regular grid: " + r.input_resampled + "\n";
  if (!r.segments.empty()) {
    text += "segments:";
    for (std::size_t n = 0; n < r.segments.size(); ++n)
      text += (n ? ", " : " ") + r.segments[n].name + " (label " + std::to_string(r.segments[n].label) + ", layer " + std::to_string(r.segments[n].layer) + ")";
    text += "\n";
  }
  if (r.manifold_fix && r.manifold_fix->tets_relabelled > 0) {
    std::snprintf(line, sizeof line, "manifold fix: %lld tets relabelled at %lld edges and %lld vertices in %d rounds; %lld non-manifold edges and %lld pinched vertices left\n",
                  static_cast<long long>(r.manifold_fix->tets_relabelled), static_cast<long long>(r.manifold_fix->edges_fixed),
                  static_cast<long long>(r.manifold_fix->vertices_fixed), r.manifold_fix->rounds, static_cast<long long>(r.manifold_fix->nonmanifold_edges_left),
                  static_cast<long long>(r.manifold_fix->pinched_vertices_left));
    text += line;
  }
  if (!r.dropped_components.empty()) {
    std::int64_t components = 0, voxels = 0;
    for (const auto& [label, d] : r.dropped_components) {
      components += d.components;
      voxels += d.voxels;
    }
    text += "dropped fragments: " + std::to_string(components) + " components, " + std::to_string(voxels) + " voxels, in " +
            std::to_string(r.dropped_components.size()) + " labels\n";
  }
  if (r.components_restored > 0 || r.components_missing > 0 || r.components_below_min_size > 0)
    text += "small components: " + std::to_string(r.components_checked) + " checked, " + std::to_string(r.components_restored) + " refined into the mesh, " +
            std::to_string(r.components_missing) + " missing, " + std::to_string(r.components_below_min_size) + " smaller than the minimum size\n";
  if (r.components_split > 0)
    text += "split components: " + std::to_string(r.components_split) + " found in pieces, " + std::to_string(r.insertions_split) + " points inserted at their necks, " +
            std::to_string(r.components_split_left) + " still split, " + std::to_string(r.components_split_below_min_size) +
            " split only at necks thinner than the minimum size\n";
  if (r.junction_distance_mm > 0) {
    std::snprintf(line, sizeof line,
                  "junction curves: %lld edges where three labels meet, farther than %.3g mm from the true curve: %lld before the guard's "
                  "%lld curve points, %lld at the end; %lld with no curve point found near them\n",
                  static_cast<long long>(r.junction_edges), r.junction_distance_mm, static_cast<long long>(r.junction_edges_far_before),
                  static_cast<long long>(r.insertions_junction), static_cast<long long>(r.junction_edges_far), static_cast<long long>(r.junction_edges_unlocated));
    text += line;
  }
  if (r.volume_labels_refined > 0 || r.volume_labels_off > 0) {
    std::snprintf(line, sizeof line, "volume guard: %lld labels refined for their volume (more than %.3g%% off the image's interpolated labels), %lld still off, %lld vertices added\n",
                  static_cast<long long>(r.volume_labels_refined), 100 * r.volume_tolerance, static_cast<long long>(r.volume_labels_off),
                  static_cast<long long>(r.insertions_volume));
    text += line;
  }
  if (!r.volume_offsets.empty()) {
    std::int64_t offset = 0;
    double largest = 0, worst = 0;
    Label worst_label = 0;
    for (const auto& [label, b] : r.volume_offsets) {
      offset += b != 0;
      largest = std::max(largest, std::abs(b));
    }
    for (const auto& [label, e] : r.oracle_volume_errors)
      if (std::abs(e) > std::abs(worst)) worst = e, worst_label = label;
    std::snprintf(line, sizeof line, "volume model: %lld of %zu labels offset to their voxels' volume (largest offset %.3g), oracle volume off by %.2g%% at most (label %d)\n",
                  static_cast<long long>(offset), r.volume_offsets.size(), largest, 100 * worst, worst_label);
    text += line;
  }
  if (r.skipped_min_size > 0) {
    text += "min size: " + std::to_string(r.skipped_min_size) + " elements left unrefined below it";
    // The three places with most of them (the report has up to 20), in world coordinates.
    for (std::size_t i = 0; i < r.min_size_spots.size() && i < 3; ++i) {
      const MinSizeSpot& spot = r.min_size_spots[i];
      std::snprintf(line, sizeof line, "%s(%.1f, %.1f, %.1f) mm: %lld", i == 0 ? "; most near " : ", ", spot.point.x, spot.point.y, spot.point.z,
                    static_cast<long long>(spot.elements));
      text += line;
    }
    text += "\n";
  }
  if (r.pump) {
    std::snprintf(line, sizeof line, "pump: %lld weights changed; tets under %.3g deg %lld -> %lld, min dihedral %.2f -> %.2f deg (stopped by %s)\n",
                  static_cast<long long>(r.pump->pumped), r.pump_target_angle_deg, static_cast<long long>(r.pump->slivers_before),
                  static_cast<long long>(r.pump->slivers_after), r.pump->min_quality_before, r.pump->min_quality_after,
                  std::string(to_string(r.pump->stopped_by)).c_str());
    text += line;
  }
  if (r.perturb) {
    std::snprintf(line, sizeof line, "perturb: %lld short edges contracted, %lld vertices moved (%lld on a surface, at most %.3g mm), %lld boundary slivers flipped; tets under %.3g deg %lld -> %lld, min dihedral %.2f -> %.2f deg (stopped by %s)\n",
                  static_cast<long long>(r.perturb->edges_contracted), static_cast<long long>(r.perturb->vertices_moved), static_cast<long long>(r.perturb->surface_vertices_moved), r.perturb->max_displacement_mm,
                  static_cast<long long>(r.perturb->boundary_slivers_flipped),
                  r.pump_target_angle_deg, static_cast<long long>(r.perturb->slivers_before), static_cast<long long>(r.perturb->slivers_after),
                  r.perturb->min_dihedral_before_deg, r.perturb->min_dihedral_after_deg, std::string(to_string(r.perturb->stopped_by)).c_str());
    text += line;
  }
  if (r.order2) {
    std::snprintf(line, sizeof line, "order 2: %lld edge nodes, %lld of %lld surface edges curved onto the true surface (%lld pulled back, keeping %.0f%% of their curving on average, %lld of them straight), %lld junction edges straight; min scaled Jacobian %.3f; volume %.6g -> %.6g mm3\n",
                  static_cast<long long>(r.order2->edges), static_cast<long long>(r.order2->edges_curved), static_cast<long long>(r.order2->surface_edges),
                  static_cast<long long>(r.order2->edges_pulled_back), 100 * r.order2->pulled_back_kept, static_cast<long long>(r.order2->edges_straightened), static_cast<long long>(r.order2->junction_edges),
                  r.order2->min_jacobian_ratio, r.order2->straight_volume_mm3, r.order2->curved_volume_mm3);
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
  j["input_resampled"] = r.input_resampled.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(r.input_resampled);
  // A segmentation's segments as meshed: which label each became, from which layer and label value.
  nlohmann::ordered_json segments = nlohmann::ordered_json::array();
  for (const Segment& s : r.segments)
    segments.push_back({{"name", s.name}, {"id", s.id}, {"label", s.label}, {"layer", s.layer}, {"label_value", s.file_label},
                        {"color_rgb", s.color_rgb}, {"extent", s.extent}});
  j["segments"] = segments;
  j["overlapping_voxels"] = r.overlapping_voxels;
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
  nlohmann::ordered_json given_names = nlohmann::ordered_json::object(), names = nlohmann::ordered_json::object();
  for (const auto& [label, name] : o.tissue_names) given_names[std::to_string(label)] = name;
  for (const auto& [label, name] : r.tissue_names) names[std::to_string(label)] = name;
  const auto path_or_null = [](const std::filesystem::path& p) { return p.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(p.string()); };
  j["parameters"] = {{"kind", o.iso ? "grey" : "labels"},
                     {"iso", o.iso ? nlohmann::ordered_json(*o.iso) : nlohmann::ordered_json(nullptr)},
                     {"inside", o.inside_above ? "above" : "below"},
                     {"labels", o.labels},
                     {"tissues", path_or_null(o.tissues)},
                     {"tissue_names", given_names},
                     {"segments", o.segments},
                     {"overlap", o.overlap},
                     {"series", o.dicom_series_uid},
                     {"dicom_resample", o.dicom_resample},
                     {"smooth_sigma_mm", o.smooth_sigma_mm},
                     {"min_component_voxels", o.min_component_voxels},
                     {"sparse", o.sparse},
                     {"preset", o.preset},
                     {"facet_angle_deg", o.facet_angle_deg},
                     {"facet_size_mm", o.facet_size_mm},
                     {"facet_distance_mm", o.facet_distance_mm},
                     {"cell_size_mm", o.cell_size_mm},
                     {"radius_edge", o.radius_edge},
                     {"min_size_mm", o.min_size_mm},
                     {"junction_distance_mm", o.junction_distance_mm},
                     {"boundary_sliver_angle_deg", o.boundary_sliver_angle_deg},
                     {"volume_tolerance", o.volume_tolerance ? nlohmann::ordered_json(*o.volume_tolerance) : nlohmann::ordered_json(nullptr)},
                     {"max_vertices", o.max_vertices},
                     {"label_size_mm", label_sizes},
                     {"size_field", path_or_null(o.size_field)},
                     {"lipschitz", o.lipschitz_size_field},
                     {"facet_size_field", path_or_null(o.facet_size_field)},
                     {"no_facet_distance", o.no_facet_distance},
                     {"no_cell_size", o.no_cell_size},
                     {"manifold_fix", o.manifold_fix},
                     {"pump", o.pump},
                     {"perturb", o.perturb},
                     {"order", o.order},
                     {"pump_target_angle_deg", o.pump_target_angle_deg},
                     {"pump_time_limit_s", o.pump_time_limit_s},
                     {"threads", o.threads},
                     {"outputs", outputs},
                     {"formats", o.formats}};
  j["tissues"] = names;
  j["oracle"] = r.read_in_slabs ? "sparse (OpenVDB), read in slabs" : r.sparse_oracle ? "sparse (OpenVDB)" : "dense";
  j["criteria"] = {{"facet_angle_deg", r.facet_angle_deg},
                   {"facet_size_mm", bound_json(r.facet_size_mm)},
                   {"facet_distance_mm", bound_json(r.facet_distance_mm)},
                   {"cell_size_mm", bound_json(r.cell_size_mm)},
                   {"radius_edge", r.radius_edge},
                   {"min_size_mm", r.min_size_mm},
                   {"junction_distance_mm", bound_json(r.junction_distance_mm)},
                   {"boundary_sliver_angle_deg", bound_json(r.boundary_sliver_angle_deg)},
                   {"size_field", r.size_field.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(r.size_field)},
                   {"facet_size_field", r.facet_size_field.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(r.facet_size_field)}};
  j["skipped_min_size"] = r.skipped_min_size;
  nlohmann::ordered_json spots = nlohmann::ordered_json::array();
  for (const MinSizeSpot& spot : r.min_size_spots) spots.push_back({{"point_mm", {spot.point.x, spot.point.y, spot.point.z}}, {"elements", spot.elements}});
  j["min_size_spots"] = spots;
  j["vertices"] = r.vertices;
  j["tets"] = r.tets;
  j["faces"] = r.faces;
  j["insertions"] = {{"R1", r.insertions_r1}, {"R2", r.insertions_r2}, {"R3.1", r.insertions_r31}, {"R3.2", r.insertions_r32}, {"manifold", r.insertions_manifold},
                       {"boundary_sliver", r.insertions_boundary_sliver}};
  nlohmann::ordered_json per_label = nlohmann::ordered_json::object();
  for (const auto& [label, image] : r.image_components) {
    const auto it = r.check.labels.find(label);
    per_label[std::to_string(label)] = {{"image_face_connected", image.face_connected},
                                        {"image_any_connected", image.any_connected},
                                        {"mesh", it == r.check.labels.end() ? 0 : it->second.components}};
  }
  nlohmann::ordered_json dropped = nlohmann::ordered_json::object();
  for (const auto& [label, d] : r.dropped_components) dropped[std::to_string(label)] = {{"components", d.components}, {"voxels", d.voxels}};
  j["dropped_components"] = dropped;
  j["components"] = {{"small_checked", r.components_checked}, {"small_restored", r.components_restored}, {"small_missing", r.components_missing},
                     {"small_below_min_size", r.components_below_min_size}, {"split", r.components_split}, {"split_left", r.components_split_left},
                     {"split_below_min_size", r.components_split_below_min_size},
                     {"split_insertions", r.insertions_split},
                     {"per_label", per_label}};
  j["junctions"] = {{"edges", r.junction_edges}, {"edges_far_before", r.junction_edges_far_before}, {"edges_far", r.junction_edges_far},
                    {"edges_unlocated", r.junction_edges_unlocated},
                    {"insertions", r.insertions_junction}};
  nlohmann::ordered_json offsets = nlohmann::ordered_json::object(), errors = nlohmann::ordered_json::object();
  for (const auto& [label, offset] : r.volume_offsets) offsets[std::to_string(label)] = offset;
  for (const auto& [label, error] : r.oracle_volume_errors) errors[std::to_string(label)] = error;
  j["volume_guard"] = {{"tolerance", r.volume_tolerance}, {"labels_refined", r.volume_labels_refined}, {"labels_off", r.volume_labels_off},
                       {"insertions", r.insertions_volume}, {"oracle_offsets", offsets}, {"oracle_volume_errors", errors}};
  j["manifold_rounds"] = r.manifold_rounds;
  j["hit_manifold_round_limit"] = r.hit_manifold_round_limit;
  j["hit_max_vertices"] = r.hit_max_vertices;
  j["seconds"] = {{"read", r.read_s}, {"oracle", r.oracle_s}, {"refine", r.refine_s}, {"pump", r.pump ? nlohmann::ordered_json(r.pump_s) : nlohmann::ordered_json(nullptr)},
                  {"perturb", r.perturb ? nlohmann::ordered_json(r.perturb_s) : nlohmann::ordered_json(nullptr)},
                  {"order2", r.order2 ? nlohmann::ordered_json(r.order2_s) : nlohmann::ordered_json(nullptr)}, {"check", r.check_s}, {"quality", r.quality_s}, {"write", r.write_s}};
  if (r.manifold_fix) {
    nlohmann::ordered_json per_label = nlohmann::ordered_json::object();
    for (const auto& [label, c] : r.manifold_fix->changes)
      per_label[std::to_string(label)] = {{"tets_gained", c.tets_gained}, {"tets_lost", c.tets_lost}, {"volume_gained_mm3", c.volume_gained_mm3},
                                          {"volume_lost_mm3", c.volume_lost_mm3}};
    j["manifold_fix"] = {{"rounds", r.manifold_fix->rounds},
                         {"hit_round_limit", r.manifold_fix->hit_round_limit},
                         {"edges_fixed", r.manifold_fix->edges_fixed},
                         {"vertices_fixed", r.manifold_fix->vertices_fixed},
                         {"escalations", r.manifold_fix->escalations},
                         {"tets_relabelled", r.manifold_fix->tets_relabelled},
                         {"nonmanifold_edges_left", r.manifold_fix->nonmanifold_edges_left},
                         {"pinched_vertices_left", r.manifold_fix->pinched_vertices_left},
                         {"per_label", per_label}};
  }
  if (r.pump)
    j["pump"] = {{"target_angle_deg", r.pump_target_angle_deg}, {"weights_changed", r.pump->pumped}, {"slivers_before", r.pump->slivers_before},
                 {"slivers_after", r.pump->slivers_after}, {"min_dihedral_before_deg", r.pump->min_quality_before},
                 {"min_dihedral_after_deg", r.pump->min_quality_after}, {"stopped_by", to_string(r.pump->stopped_by)}};
  if (r.perturb)
    j["perturb"] = {{"target_angle_deg", r.pump_target_angle_deg},
                    {"passes", r.perturb->passes},
                    {"edges_contracted", r.perturb->edges_contracted},
                    {"boundary_slivers_flipped", r.perturb->boundary_slivers_flipped},
                    {"moves", r.perturb->moves},
                    {"vertices_moved", r.perturb->vertices_moved},
                    {"surface_vertices_moved", r.perturb->surface_vertices_moved},
                    {"fixed_vertices", r.perturb->fixed_vertices},
                    {"max_displacement_mm", r.perturb->max_displacement_mm},
                    {"slivers_before", r.perturb->slivers_before},
                    {"slivers_after", r.perturb->slivers_after},
                    {"min_dihedral_before_deg", r.perturb->min_dihedral_before_deg},
                    {"min_dihedral_after_deg", r.perturb->min_dihedral_after_deg},
                    {"stopped_by", to_string(r.perturb->stopped_by)}};
  if (r.order2)
    j["order2"] = {{"edges", r.order2->edges},
                   {"surface_edges", r.order2->surface_edges},
                   {"junction_edges", r.order2->junction_edges},
                   {"edges_curved", r.order2->edges_curved},
                   {"edges_not_found", r.order2->edges_not_found},
                   {"edges_pulled_back", r.order2->edges_pulled_back},
                   {"edges_straightened", r.order2->edges_straightened},
                   {"pulled_back_kept", r.order2->pulled_back_kept},
                   {"tets_failing_before", r.order2->tets_failing_before},
                   {"pull_back_rounds", r.order2->pull_back_rounds},
                   {"tets_not_valid", r.order2->tets_not_valid},
                   {"min_jacobian_ratio", r.order2->min_jacobian_ratio},
                   {"max_displacement_mm", r.order2->max_displacement_mm},
                   {"straight_volume_mm3", r.order2->straight_volume_mm3},
                   {"curved_volume_mm3", r.order2->curved_volume_mm3}};
  j["peak_rss_mib"] = r.peak_rss_mib;
  j["warnings"] = r.warnings;
  const nlohmann::ordered_json quality = nlohmann::ordered_json::parse(quality_json(r.quality, r.check));
  for (auto it = quality.begin(); it != quality.end(); ++it) j[it.key()] = it.value();
  return j.dump(2) + "\n";
}

void write_report(const MeshRunReport& report, const std::filesystem::path& path, OutputSet& outputs) {
  write_text_file(path, to_json(report), outputs);
}

}  // namespace volmesh
