// Checks a .vdb file's structure before OpenVDB reads it (issue 15, rows 3 and 4). OpenVDB trusts every
// count, size and offset in a file: a damaged one crashes it (an uncompressed chunk longer than its buffer
// is read into that buffer; Blosc is never told how many compressed bytes there are) or makes it allocate
// and loop on garbage (a root node claiming 4 billion children, a delayed-load table of 4 billion entries).
// These functions walk what io::File::open and io::File::readGrid read, for the files volmesh reads (file
// formats 222 to 224 with grid offsets, as io::File writes them; float and int32 trees of the standard 5-4-3
// configuration), bound every count by the bytes left and every offset by the file size, and throw
// Error(BadData) naming the file, the damage and its byte. A grid they accept is one OpenVDB reads without
// leaving the file or its buffers, in memory proportional to the file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace volmesh::detail {

struct VdbGridEntry {
  std::string unique_name;  // as stored: the grid name, with OpenVDB's suffix when names repeat
  std::string name;         // the grid name (the unique name without its suffix), what io::File looks up
  std::string type;         // grid type, without the "_HalfFloat" suffix
  bool half = false;        // float values stored as 16-bit halves
  bool instance = false;    // shares the tree of another grid (stored with that one)
  std::uint64_t grid_pos = 0, block_pos = 0, end_pos = 0;  // byte offsets: grid start, buffers start, grid end
};

struct VdbLayout {
  std::uint32_t format_version = 0;
  std::uint64_t file_bytes = 0;
  std::vector<VdbGridEntry> grids;  // in file order
};

// The header, the file metadata and the grid descriptors. Throws NoInput for a missing file.
VdbLayout check_vdb_layout(const std::filesystem::path& path);

// The grid io::File reads for `grid_name` (empty: the first name in sort order, as File::beginName()).
// Throws BadData when there is none, or when several grids carry that name (io::File would then read the
// first one of them, which need not be the one checked).
const VdbGridEntry& pick_vdb_grid(const VdbLayout& layout, const std::string& grid_name, const std::string& source);

// One grid's data: compression flags, metadata and transform, and with `with_tree` its topology and leaf
// buffers (which must end where the descriptor says). With `with_tree`, the grid must be a float or int32
// grid and not an instance.
void check_vdb_grid(const std::filesystem::path& path, const VdbLayout& layout, const VdbGridEntry& grid, bool with_tree);

}  // namespace volmesh::detail
