// The byte layout walked here is OpenVDB 10's (io/Archive.cc readHeader and doReadGrid, io/File.cc
// readGridDescriptors, io/GridDescriptor.cc, MetaMap::readMeta, io/DelayedLoadMetadata.cc readValue,
// math/Transform.cc and Maps.h read, tree/RootNode.h, InternalNode.h and LeafNode.h readTopology and
// readBuffers, io/Compression.h readCompressedValues and readData). Each step reads what OpenVDB reads, in
// the same order, so that the offsets agree; where OpenVDB would take a count or a size on trust, the
// walk compares it with the bytes that can hold it.
#include "vdb_check.hpp"

#include <blosc.h>
#include <openvdb/Metadata.h>
#include <openvdb/openvdb.h>

#include <algorithm>
#include <array>
#include <bitset>
#include <cctype>
#include <fstream>
#include <map>
#include <set>
#include <system_error>
#include <tuple>

#include "volmesh/core/error.hpp"

namespace volmesh::detail {

namespace {

namespace fs = std::filesystem;

constexpr std::uint32_t kFirstFormat = 222;  // OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION: per-grid compression flags
constexpr std::uint32_t kLastFormat = 224;   // OPENVDB_FILE_VERSION of OpenVDB 10
constexpr std::uint32_t kCompressZip = 0x1, kCompressActiveMask = 0x2, kCompressBlosc = 0x4;
constexpr std::int32_t kRootChildSpan = 1 << 12;  // voxels along an edge of a root child (5 + 4 + 3 levels of bits)
// Coordinates beyond this are refused: image extents computed from them must not overflow an int.
constexpr std::int32_t kCoordLimit = 1 << 30;
// Every leaf stores its 64-byte value mask twice (topology and buffers): a bound on the leaves a file holds.
constexpr std::uint64_t kMinLeafBytes = 128;

// A file's text shown in a message: printable, bounded.
std::string shown(const std::string& s) {
  std::string out;
  for (const char c : s.substr(0, 40)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  return s.size() > 40 ? out + "..." : out;
}

class Cursor {
 public:
  Cursor(const fs::path& path, std::uint64_t file_bytes) : in_(path, std::ios::binary), source_(path.string()), end_(file_bytes) {
    if (!in_) throw Error(ErrorCode::NoInput, source_ + ": cannot open");
  }

  std::uint64_t pos() const { return pos_; }
  std::uint64_t left() const { return end_ - pos_; }
  // Reads past `end` are damage (the end of a grid's data, or of the file).
  void limit(std::uint64_t end) { end_ = end; }
  void seek(std::uint64_t at) {
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(at));
    pos_ = at;
  }

  void need(std::uint64_t bytes, const std::string& what) const {
    if (bytes > left())
      fail(what + " needs " + std::to_string(bytes) + " bytes, " + std::to_string(left()) + " remain");
  }
  void read(void* to, std::uint64_t bytes, const std::string& what) {
    need(bytes, what);
    in_.read(static_cast<char*>(to), static_cast<std::streamsize>(bytes));
    if (static_cast<std::uint64_t>(in_.gcount()) != bytes) fail("cannot read " + what);
    pos_ += bytes;
  }
  template <class T>
  T get(const std::string& what) {
    T value;
    read(&value, sizeof value, what);
    return value;
  }
  void skip(std::uint64_t bytes, const std::string& what) {
    need(bytes, what);
    in_.seekg(static_cast<std::streamoff>(bytes), std::ios::cur);
    pos_ += bytes;
  }
  std::vector<unsigned char> bytes(std::uint64_t count, const std::string& what) {
    need(count, what);
    std::vector<unsigned char> out(count);
    read(out.data(), count, what);
    return out;
  }
  std::string string(const std::string& what) {
    const auto size = get<std::uint32_t>(what + " length");
    need(size, what);
    std::string out(size, '\0');
    read(out.data(), size, what);
    return out;
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(ErrorCode::BadData, source_ + ": damaged OpenVDB file: " + what + " at byte " + std::to_string(pos_));
  }
  [[noreturn]] void refuse(const std::string& what) const { throw Error(ErrorCode::BadData, source_ + ": " + what); }

 private:
  std::ifstream in_;
  std::string source_;
  std::uint64_t pos_ = 0, end_;
};

// A Blosc chunk of `compressed` bytes that must expand to `expected` (or, with `padded`, to the 128 bytes
// OpenVDB pads shorter metadata tables to before compressing them: points/StreamCompression.h,
// BLOSC_PAD_BYTES). Blosc reads as far as its own header says, so that must agree with the stored length.
void check_blosc(Cursor& in, std::uint64_t compressed, std::uint64_t expected, const std::string& what, bool padded = false) {
  constexpr std::uint64_t kPadBytes = 128;
  const std::uint64_t at = in.pos();
  const std::vector<unsigned char> chunk = in.bytes(compressed, what);
  std::size_t bytes = 0;
  const bool valid = blosc_cbuffer_validate(chunk.data(), chunk.size(), &bytes) == 0;
  if (!valid || (bytes != expected && !(padded && expected <= kPadBytes && bytes == kPadBytes))) {
    in.seek(at);
    in.fail(what + ": Blosc chunk of " + std::to_string(compressed) + " bytes is not one of " + std::to_string(expected) + " bytes");
  }
}

// DelayedLoadMetadata::readValue: leaf count, then a mask byte and a compressed size per leaf, each table
// Blosc-compressed or raw. OpenVDB sizes its tables by the count before looking at the data.
void check_delayed_load(Cursor& in, std::uint32_t declared, std::uint64_t file_bytes) {
  if (declared == 0) return;
  const std::uint64_t start = in.pos();
  const auto leaves = in.get<std::uint32_t>("delayed-load leaf count");
  if (leaves > file_bytes / kMinLeafBytes)
    in.fail("delayed-load metadata claims " + std::to_string(leaves) + " leaves, more than the file can hold");
  const auto table = [&](std::uint32_t stored, std::uint64_t entry_bytes, const char* what) {
    if (stored > 0)
      check_blosc(in, stored, leaves * entry_bytes, what, true);
    else
      in.skip(leaves * entry_bytes, what);
  };
  table(in.get<std::uint32_t>("delayed-load mask size"), 1, "delayed-load mask table");
  const auto sizes = in.get<std::uint32_t>("delayed-load size table size");
  if (sizes != 0xffffffffu) table(sizes, 8, "delayed-load size table");
  const std::uint64_t used = in.pos() - start;
  if (used > declared) in.fail("delayed-load metadata runs past its " + std::to_string(declared) + " bytes");
  in.skip(declared - used, "delayed-load metadata");
}

// MetaMap::readMeta: a count, then (name, type, size, value). Registered fixed-size types are read for
// their own size whatever the stored one, so the two must agree or the following offsets would differ.
void check_metadata(Cursor& in, std::uint64_t file_bytes, const char* owner) {
  const auto count = in.get<std::uint32_t>(std::string(owner) + " metadata count");
  in.need(std::uint64_t{count} * 12, std::string(owner) + " metadata (" + std::to_string(count) + " items)");
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::string name = in.string("metadata name");
    const std::string type = in.string("metadata type of \"" + shown(name) + "\"");
    const auto size = in.get<std::uint32_t>("metadata size");
    in.need(size, "metadata \"" + shown(name) + "\"");
    if (type == openvdb::io::DelayedLoadMetadata::staticTypeName()) {
      check_delayed_load(in, size, file_bytes);
    } else if (type != openvdb::StringMetadata::staticTypeName() && openvdb::Metadata::isRegisteredType(type)) {
      const openvdb::Index32 expected = openvdb::Metadata::createMetadata(type)->size();
      if (size != expected)
        in.fail("metadata \"" + shown(name) + "\" of type " + shown(type) + " holds " + std::to_string(size) + " bytes, not " + std::to_string(expected));
      if (type == openvdb::BoolMetadata::staticTypeName()) {
        if (in.get<std::uint8_t>("boolean metadata") > 1) in.fail("boolean metadata \"" + shown(name) + "\" is neither 0 nor 1");
      } else {
        in.skip(size, "metadata");
      }
    } else {
      in.skip(size, "metadata");  // a string, or a type this OpenVDB does not know: kept as raw bytes
    }
  }
}

// Bytes of each map's stored state (math/Maps.h, read()).
std::uint64_t map_bytes(const std::string& type) {
  static const std::map<std::string, std::uint64_t> kBytes = {
      {"AffineMap", 16 * 8},         {"UnitaryMap", 16 * 8},        {"ScaleMap", 5 * 24}, {"UniformScaleMap", 5 * 24},
      {"TranslationMap", 24},        {"ScaleTranslateMap", 6 * 24}, {"UniformScaleTranslateMap", 6 * 24}};
  const auto found = kBytes.find(type);
  return found == kBytes.end() ? 0 : found->second;
}

// The tree of a float or int32 grid, 5-4-3 configuration.
class TreeCheck {
 public:
  // `half`: float values stored as 16-bit halves.
  TreeCheck(Cursor& in, std::uint32_t compression, bool half) : in_(in), compression_(compression), half_(half) {}

  // Tree::readTopology: buffer count, then RootNode::readTopology.
  void topology() {
    if (in_.get<std::int32_t>("tree buffer count") != 1) in_.fail("tree buffer count is not 1");
    in_.skip(kValueBytes, "background value");
    const auto tiles = in_.get<std::uint32_t>("root tile count");
    const auto children = in_.get<std::uint32_t>("root child count");
    // A tile: origin, value, active flag; a child: origin and at least its two 4096-byte masks.
    in_.need(std::uint64_t{tiles} * (12 + kValueBytes + 1) + std::uint64_t{children} * (12 + 2 * 4096),
             "root tiles (" + std::to_string(tiles) + ") and children (" + std::to_string(children) + ")");
    std::set<Key> origins;
    const auto origin = [&](const char* what) {
      Key key;
      for (auto& c : key) c = in_.get<std::int32_t>(what);
      for (const auto c : key)
        if (c % kRootChildSpan != 0 || c < -kCoordLimit || c > kCoordLimit) in_.fail(std::string(what) + " is not a root node origin");
      if (!origins.insert(key).second) in_.fail(std::string(what) + " repeats another");
      return key;
    };
    for (std::uint32_t n = 0; n < tiles; ++n) {
      origin("root tile origin");
      in_.skip(kValueBytes, "root tile value");
      if (in_.get<std::uint8_t>("root tile state") > 1) in_.fail("root tile state is neither 0 nor 1");
    }
    for (std::uint32_t n = 0; n < children; ++n) {
      const Key key = origin("root child origin");
      internal_topology(5, leaves_[key]);
    }
  }

  // RootNode::readBuffers visits the children in its table's order: origins sorted by x, y, z.
  void buffers() {
    for (const auto& [origin, leaves] : leaves_)
      for (const unsigned active : leaves) {
        in_.skip(64, "leaf value mask");
        values(512, active, 64, "leaf values");
      }
  }

 private:
  using Key = std::array<std::int32_t, 3>;
  static constexpr std::uint64_t kValueBytes = 4;

  // InternalNode::readTopology: child mask, value mask, all its values, then its children's topology.
  void internal_topology(int log2_dim, std::vector<std::uint16_t>& leaves) {
    const std::uint64_t entries = std::uint64_t{1} << (3 * log2_dim), mask_bytes = entries / 8;
    const std::vector<std::uint64_t> child = words(mask_bytes, "internal node child mask");
    const std::vector<std::uint64_t> value = words(mask_bytes, "internal node value mask");
    unsigned active = 0;
    for (std::size_t w = 0; w < child.size(); ++w) {
      if (child[w] & value[w]) in_.fail("internal node entry is both a child and an active tile");
      active += static_cast<unsigned>(std::bitset<64>(value[w]).count());
    }
    values(entries, active, mask_bytes, "internal node values");
    for (const std::uint64_t word : child)
      for (int bit = 0; bit < 64; ++bit) {
        if (!(word >> bit & 1)) continue;
        if (log2_dim == 5) {
          internal_topology(4, leaves);
        } else {
          // LeafNode::readTopology: its value mask; its values come with the buffers.
          const std::vector<std::uint64_t> mask = words(64, "leaf value mask");
          unsigned on = 0;
          for (const std::uint64_t m : mask) on += static_cast<unsigned>(std::bitset<64>(m).count());
          leaves.push_back(static_cast<std::uint16_t>(on));
        }
      }
  }

  std::vector<std::uint64_t> words(std::uint64_t bytes, const char* what) {
    std::vector<std::uint64_t> out(bytes / 8);
    in_.read(out.data(), bytes, what);
    return out;
  }

  // io::readCompressedValues for a node of `count` values, `active` of them active.
  void values(std::uint64_t count, unsigned active, std::uint64_t mask_bytes, const char* what) {
    const auto kind = in_.get<std::int8_t>(std::string(what) + " compression kind");
    if (kind < 0 || kind > 6) in_.fail(std::string(what) + ": unknown compression kind " + std::to_string(kind));
    // 2, 4, 5: one or two inactive values stored; 3, 4, 5: a selection mask; 6: every value stored.
    if (kind == 2 || kind == 4 || kind == 5) in_.skip(kValueBytes * (kind == 5 ? 2 : 1), std::string(what) + " inactive values");
    if (kind == 3 || kind == 4 || kind == 5) in_.skip(mask_bytes, std::string(what) + " selection mask");
    const std::uint64_t stored = (compression_ & kCompressActiveMask) && kind != 6 ? active : count;
    if (half_ && stored == 0) return;  // io::HalfReader reads nothing, not even a chunk size, for no values
    data(stored * (half_ ? 2 : kValueBytes), what);
  }

  // io::readData: a chunk of `expected` bytes, Blosc, zlib or plain. OpenVDB reads an uncompressed chunk
  // of the stored length into a buffer of the expected length before comparing the two.
  void data(std::uint64_t expected, const char* what) {
    if (!(compression_ & (kCompressBlosc | kCompressZip))) {
      in_.skip(expected, what);
      return;
    }
    const auto stored = in_.get<std::int64_t>(std::string(what) + " chunk size");
    if (stored <= 0) {
      if (stored != -static_cast<std::int64_t>(expected))
        in_.fail(std::string(what) + ": uncompressed chunk of " + std::to_string(0 - static_cast<std::uint64_t>(stored)) + " bytes where " +
                 std::to_string(expected) + " belong");
      in_.skip(expected, what);
    } else if (compression_ & kCompressBlosc) {
      check_blosc(in_, static_cast<std::uint64_t>(stored), expected, what);
    } else {
      in_.skip(static_cast<std::uint64_t>(stored), what);  // zlib stays within its source and destination
    }
  }

  Cursor& in_;
  std::uint32_t compression_;
  bool half_;
  std::map<Key, std::vector<std::uint16_t>> leaves_;  // active voxels of each leaf, per root child
};

}  // namespace

VdbLayout check_vdb_layout(const fs::path& path) {
  openvdb::initialize();
  const std::string source = path.string();
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw Error(ErrorCode::NoInput, source + ": no such file");
  if (!fs::is_regular_file(status)) throw Error(ErrorCode::BadData, source + ": not a regular file");
  VdbLayout layout;
  layout.file_bytes = fs::file_size(path, ec);
  if (ec) throw Error(ErrorCode::NoInput, source + ": cannot read: " + ec.message());
  if (layout.file_bytes == 0) throw Error(ErrorCode::BadData, source + ": empty file, not an OpenVDB file");
  Cursor in(path, layout.file_bytes);

  if (layout.file_bytes < 8 || in.get<std::int64_t>("magic number") != openvdb::OPENVDB_MAGIC)
    in.refuse("not an OpenVDB file (no VDB magic number)");
  layout.format_version = in.get<std::uint32_t>("file format version");
  if (layout.format_version < kFirstFormat || layout.format_version > kLastFormat)
    in.refuse("OpenVDB file format " + std::to_string(layout.format_version) + " is not supported (volmesh reads formats " +
              std::to_string(kFirstFormat) + " to " + std::to_string(kLastFormat) + ", OpenVDB 3 to 10)");
  in.skip(8, "library version");
  const auto offsets = in.get<std::uint8_t>("grid offsets flag");
  if (offsets == 0) in.refuse("an OpenVDB stream without grid offsets is not supported (write it with io::File)");
  if (offsets != 1) in.fail("grid offsets flag is neither 0 nor 1");
  // The UUID, as io::Archive writes it: 36 characters, hexadecimal digits and four dashes.
  const std::vector<unsigned char> uuid = in.bytes(36, "file UUID");
  for (std::size_t i = 0; i < uuid.size(); ++i) {
    const bool dash = i == 8 || i == 13 || i == 18 || i == 23;
    if (dash ? uuid[i] != '-' : !std::isxdigit(uuid[i])) in.fail("file UUID is not a UUID");
  }
  check_metadata(in, layout.file_bytes, "file");

  const auto count = in.get<std::int32_t>("grid count");
  // A descriptor: three strings of at least their 4-byte lengths, three 8-byte offsets.
  if (count < 0) in.fail("grid count is negative");
  in.need(std::uint64_t(count) * 36, "grid descriptors (" + std::to_string(count) + ")");
  for (std::int32_t i = 0; i < count; ++i) {
    VdbGridEntry grid;
    grid.unique_name = in.string("grid name");
    grid.name = grid.unique_name.substr(0, grid.unique_name.find('\x1e'));
    grid.type = in.string("grid type");
    const std::string half = "_HalfFloat";
    if (grid.type.size() > half.size() && grid.type.compare(grid.type.size() - half.size(), half.size(), half) == 0) {
      grid.half = true;
      grid.type.erase(grid.type.size() - half.size());
    }
    if (!openvdb::GridBase::isRegistered(grid.type)) in.fail("grid type \"" + shown(grid.type) + "\" is not an OpenVDB grid type");
    grid.instance = !in.string("instance parent name").empty();
    std::int64_t positions[3];
    for (auto& p : positions) p = in.get<std::int64_t>("grid offsets");
    // An instance (no tree of its own) has no buffers: block position 0.
    const bool blocks_in_order = grid.instance && positions[1] == 0 ? true : positions[0] <= positions[1] && positions[1] <= positions[2];
    if (positions[0] < static_cast<std::int64_t>(in.pos()) || positions[2] < positions[0] || !blocks_in_order)
      in.fail("grid \"" + shown(grid.name) + "\" has offsets out of order");
    if (static_cast<std::uint64_t>(positions[2]) > layout.file_bytes)
      in.refuse("truncated OpenVDB file: grid \"" + shown(grid.name) + "\" ends at byte " + std::to_string(positions[2]) + ", the file has " +
                std::to_string(layout.file_bytes) + " bytes");
    grid.grid_pos = static_cast<std::uint64_t>(positions[0]);
    grid.block_pos = static_cast<std::uint64_t>(positions[1]);
    grid.end_pos = static_cast<std::uint64_t>(positions[2]);
    layout.grids.push_back(grid);
    in.seek(grid.end_pos);  // the next descriptor follows this grid's data
  }
  return layout;
}

const VdbGridEntry& pick_vdb_grid(const VdbLayout& layout, const std::string& grid_name, const std::string& source) {
  if (layout.grids.empty()) throw Error(ErrorCode::BadData, source + ": holds no grid");
  std::string name = grid_name;
  if (name.empty())
    name = std::min_element(layout.grids.begin(), layout.grids.end(), [](const auto& a, const auto& b) { return a.name < b.name; })->name;
  const VdbGridEntry* found = nullptr;
  for (const VdbGridEntry& grid : layout.grids) {
    if (grid.name != name) continue;
    if (found) throw Error(ErrorCode::BadData, source + ": holds several grids named \"" + shown(name) + "\"; volmesh cannot tell which to read");
    found = &grid;
  }
  if (!found) throw Error(ErrorCode::BadData, source + ": has no grid named \"" + shown(name) + "\"");
  return *found;
}

void check_vdb_grid(const fs::path& path, const VdbLayout& layout, const VdbGridEntry& grid, bool with_tree) {
  Cursor in(path, layout.file_bytes);
  in.seek(grid.grid_pos);
  in.limit(grid.end_pos);
  const auto compression = in.get<std::uint32_t>("grid compression flags");
  if (compression & ~(kCompressZip | kCompressActiveMask | kCompressBlosc)) in.fail("unknown grid compression flags");
  check_metadata(in, layout.file_bytes, "grid");
  const std::string map = in.string("transform type");
  if (map == "NonlinearFrustumMap") in.refuse("grid transform is not linear (frustum grids are not supported)");
  if (map_bytes(map) == 0) in.fail("transform type \"" + shown(map) + "\" is not an OpenVDB map");
  in.skip(map_bytes(map), "transform");
  if (!with_tree) return;

  const bool floats = grid.type == openvdb::FloatGrid::gridType();
  if (!floats && grid.type != openvdb::Int32Grid::gridType())
    in.refuse("grid \"" + shown(grid.name) + "\" is of type " + shown(grid.type) + "; volmesh reads float and int32 grids");
  if (grid.instance) in.refuse("grid \"" + shown(grid.name) + "\" is an instance of another grid; volmesh reads grids that store their tree");
  TreeCheck tree(in, compression, floats && grid.half);
  tree.topology();
  if (in.pos() != grid.block_pos)
    in.fail("grid topology ends at byte " + std::to_string(in.pos()) + ", its descriptor says " + std::to_string(grid.block_pos));
  tree.buffers();
  if (in.pos() != grid.end_pos)
    in.fail("grid data ends at byte " + std::to_string(in.pos()) + ", its descriptor says " + std::to_string(grid.end_pos));
}

}  // namespace volmesh::detail
