// `volmesh stats`: the quality and validity of any tetrahedral mesh file, ours or another tool's.
#pragma once

#include <filesystem>
#include <string>

#include "volmesh/mesh/check.hpp"
#include "volmesh/mesh/quality.hpp"

namespace volmesh {

struct MeshStats {
  std::string path;
  std::int64_t points = 0, tets = 0, faces = 0;
  MeshCheck check;
  QualityReport quality;
};

// Reads the mesh (errors as read_mesh), validates it and measures its quality. Defects are findings in
// `check`, not errors.
MeshStats mesh_stats(const std::filesystem::path& path);

std::string to_text(const MeshStats& stats);
std::string to_json(const MeshStats& stats);

// The quality histograms as an SVG image, written atomically.
void write_stats_svg(const MeshStats& stats, const std::filesystem::path& svg);

}  // namespace volmesh
