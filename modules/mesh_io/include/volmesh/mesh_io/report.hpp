// The human-readable quality report: histograms as an SVG image and every figure as JSON.
#pragma once

#include <filesystem>
#include <string>

#include "volmesh/core/atomic_file.hpp"
#include "volmesh/mesh/check.hpp"
#include "volmesh/mesh/quality.hpp"

namespace volmesh {

// Two histograms side by side (minimum dihedral angle per tet, radius-radius ratio 0..1/3 normalized by
// area as in the paper), axes labelled, with the summary figures in the title. A standalone SVG document.
std::string quality_svg(const QualityReport& quality, const std::string& title);

// Every figure of `quality` and `check` (counts, extremes, histograms, per-label topology and volumes,
// findings) as a JSON object, pretty-printed.
std::string quality_json(const QualityReport& quality, const MeshCheck& check);

// Writes text atomically (temporary file, then rename). Throws Error(CannotCreateOutput).
void write_text_file(const std::filesystem::path& path, const std::string& text);
// Writes text to a temporary of `outputs`, renamed to `path` when the caller commits the set.
void write_text_file(const std::filesystem::path& path, const std::string& text, OutputSet& outputs);

}  // namespace volmesh
