// 3D Slicer segmentations (.seg.nrrd), read into one label map and written from one, without ITK.
//
// What Slicer writes (vtkMRMLSegmentationStorageNode through teem): one NRRD file with its data attached,
// "encoding: gzip" (raw without compression), "space: left-posterior-superior", and the segments in
// SegmentN_ key/value pairs ("SegmentN_Name:=liver"). Segments that overlap are kept in separate layers along
// a leading list axis: "dimension: 4", "sizes: L X Y Z", "space directions: none (..) (..) (..)", "kinds:
// list domain domain domain"; a segmentation whose segments do not overlap is one 3-D layer. The space origin
// is the world position of the file's first voxel already: Segmentation_ReferenceImageExtentOffset only says
// where that voxel lies in Slicer's reference grid, and the segment extents count from the file's first
// voxel, so the offset moves nothing here.
//
// Why not ITK's NRRD reader: it takes the list axis for voxel components (which the label-map path
// refuses), and the key/value pairs and layers need parsing here anyway. This reader parses the header
// itself (bounded in size), checks that the data can hold what the header announces before allocating,
// decodes the voxels a chunk at a time straight into the label map (a layered file is never held whole),
// and checks the end of a gzip stream (gzread_final).
#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include "io_detail.hpp"
#include "volmesh/core/atomic_file.hpp"
#include "volmesh/core/error.hpp"

namespace volmesh::detail {

namespace fs = std::filesystem;

namespace {

// Hundreds of segments take some 1 KB of header each (their terminology tags are long); no real header is
// near this, and a file without a blank line is not read further.
constexpr std::size_t kMaxHeaderBytes = std::size_t{16} << 20;
constexpr bool kHostLittleEndian = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string trimmed(const std::string& s) {
  const auto a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// teem's escaping of key/value pairs: a backslash and a line break are written as "\\" and "\n".
std::string unescaped(const std::string& value) {
  std::string out;
  for (std::size_t at = 0; at < value.size(); ++at) {
    if (value[at] == '\\' && at + 1 < value.size() && (value[at + 1] == '\\' || value[at + 1] == 'n')) {
      out += value[++at] == 'n' ? '\n' : '\\';
      continue;
    }
    out += value[at];
  }
  return out;
}

std::string escaped(const std::string& value) {
  std::string out;
  for (const char c : value) out += c == '\\' ? std::string("\\\\") : std::string(1, c);
  return out;
}

// The shortest text that reads back as the same double, in the classic locale.
std::string number(double v) {
  char text[32];
  const auto [end, ec] = std::to_chars(text, text + sizeof text, v == 0 ? 0.0 : v);  // no "-0"
  return ec == std::errc() ? std::string(text, end) : std::string("nan");
}

bool has_control_byte(const std::string& s) {
  return std::any_of(s.begin(), s.end(), [](unsigned char c) { return c < 0x20 || c == 0x7f; });
}

// A whole token as an integer or a finite number; std::from_chars ignores the locale.
bool parse_integer(const std::string& token, std::int64_t& value) {
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, value);
  return ec == std::errc() && ptr == end && !token.empty();
}

bool parse_number(const std::string& token, double& value) {
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, value);
  return ec == std::errc() && ptr == end && !token.empty() && std::isfinite(value);
}

// Words separated by white space, where a parenthesised vector "(1, 0, 0)" is one word.
std::vector<std::string> words(const std::string& text) {
  std::vector<std::string> out;
  std::string word;
  int depth = 0;
  for (const char c : text) {
    if ((c == ' ' || c == '\t') && depth == 0) {
      if (!word.empty()) out.push_back(word);
      word.clear();
      continue;
    }
    if (c == '(') ++depth;
    if (c == ')') --depth;
    word += c;
  }
  if (!word.empty()) out.push_back(word);
  return out;
}

// "(a,b,c)" with white space anywhere.
bool parse_vector(const std::string& word, Vec3& v) {
  std::string s;
  for (const char c : word)
    if (c != ' ' && c != '\t') s += c;
  if (s.size() < 2 || s.front() != '(' || s.back() != ')') return false;
  std::istringstream parts(s.substr(1, s.size() - 2));
  std::string part;
  int n = 0;
  while (std::getline(parts, part, ',')) {
    if (n == 3 || !parse_number(part, v[n])) return false;
    ++n;
  }
  return n == 3;
}

// The header as read: the fields (names lower-cased, teem's one-word spellings of the skips and the data
// file made its usual ones), the key/value pairs (unescaped), and where the attached data starts.
struct Header {
  std::map<std::string, std::string> fields;
  std::map<std::string, std::string> values;
  std::uint64_t data_offset = 0;
};

std::string field_name(const std::string& name) {
  const std::string n = lower(trimmed(name));
  if (n == "datafile") return "data file";
  if (n == "lineskip") return "line skip";
  if (n == "byteskip") return "byte skip";
  return n;
}

// The header's lines up to the blank line that ends it. `source` names the file in refusals; with
// `refuse` false, a file that is not a whole NRRD header gives an empty optional instead.
std::optional<Header> read_header(const fs::path& path, const std::string& source, bool refuse) {
  const auto fail = [&](const std::string& why) -> std::optional<Header> {
    if (refuse) throw Error(ErrorCode::BadData, source + ": " + why);
    return std::nullopt;
  };
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (refuse) throw Error(ErrorCode::NoInput, source + ": cannot open file");
    return std::nullopt;
  }
  Header header;
  std::string line;
  std::uint64_t read = 0;
  for (int number = 1;; ++number) {
    line.clear();
    bool ended = false;
    for (int c; (c = in.get()) != EOF;) {
      ++read;
      if (c == '\n') {
        ended = true;
        break;
      }
      line += static_cast<char>(c);
      if (read > kMaxHeaderBytes) return fail("NRRD header does not end (with a blank line) within its first " + std::to_string(kMaxHeaderBytes >> 20) + " MiB");
    }
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (number == 1) {
      line = trimmed(line);
      if (line.size() != 8 || line.compare(0, 7, "NRRD000") != 0 || line[7] < '1' || line[7] > '5')
        return fail("not a NRRD file (its first line is not NRRD0001 to NRRD0005)");
      continue;
    }
    if (!ended) return fail("truncated file: the NRRD header ends without the blank line that comes before the voxels");
    if (line.empty()) break;
    if (line[0] == '#') continue;
    const std::string where = "NRRD header line " + std::to_string(number);
    // teem takes a line holding ":=" for a key/value pair, whatever comes before it.
    const auto pair = line.find(":=");
    if (pair != std::string::npos) {
      const std::string key = line.substr(0, pair);
      if (key.empty()) return fail(where + ": a key/value pair without a key");
      if (!header.values.emplace(key, unescaped(line.substr(pair + 2))).second) return fail(where + ": key " + printable_excerpt(key) + " given twice");
      continue;
    }
    const auto colon = line.find(": ");
    if (colon == std::string::npos) return fail(where + " (\"" + printable_excerpt(line) + "\") is neither a field, a key/value pair nor a comment");
    const std::string name = field_name(line.substr(0, colon));
    if (!header.fields.emplace(name, trimmed(line.substr(colon + 2))).second) return fail(where + ": field \"" + printable_excerpt(name) + "\" given twice");
  }
  header.data_offset = read;
  return header;
}

// The voxel types of teem's names that a segmentation may hold: integers of 8 to 32 bits.
ScalarType parse_type(const std::string& text, const std::string& source) {
  static const std::map<std::string, ScalarType> kTypes = {
      {"signed char", ScalarType::Int8},      {"int8", ScalarType::Int8},          {"int8_t", ScalarType::Int8},
      {"uchar", ScalarType::UInt8},           {"unsigned char", ScalarType::UInt8}, {"uint8", ScalarType::UInt8},
      {"uint8_t", ScalarType::UInt8},         {"short", ScalarType::Int16},         {"short int", ScalarType::Int16},
      {"signed short", ScalarType::Int16},    {"signed short int", ScalarType::Int16}, {"int16", ScalarType::Int16},
      {"int16_t", ScalarType::Int16},         {"ushort", ScalarType::UInt16},       {"unsigned short", ScalarType::UInt16},
      {"unsigned short int", ScalarType::UInt16}, {"uint16", ScalarType::UInt16},   {"uint16_t", ScalarType::UInt16},
      {"int", ScalarType::Int32},             {"signed int", ScalarType::Int32},    {"int32", ScalarType::Int32},
      {"int32_t", ScalarType::Int32},         {"uint", ScalarType::UInt32},         {"unsigned int", ScalarType::UInt32},
      {"uint32", ScalarType::UInt32},         {"uint32_t", ScalarType::UInt32}};
  const std::string t = lower(text);
  const auto it = kTypes.find(t);
  if (it != kTypes.end()) return it->second;
  if (t == "float" || t == "double")
    throw Error(ErrorCode::BadData, source + ": voxel type " + t + ": a segmentation stores integer labels (Slicer writes no floating-point ones)");
  throw Error(ErrorCode::BadData, source + ": voxel type \"" + printable_excerpt(text) + "\" is not one a segmentation is read with (8- to 32-bit integers)");
}

std::int64_t type_max(ScalarType type) {
  switch (type) {
    case ScalarType::UInt8: return std::numeric_limits<std::uint8_t>::max();
    case ScalarType::Int8: return std::numeric_limits<std::int8_t>::max();
    case ScalarType::UInt16: return std::numeric_limits<std::uint16_t>::max();
    case ScalarType::Int16: return std::numeric_limits<std::int16_t>::max();
    case ScalarType::UInt32: return std::numeric_limits<std::uint32_t>::max();
    default: return std::numeric_limits<std::int32_t>::max();
  }
}

// The layout and geometry of the file, from its fields.
struct Layout {
  ScalarType type = ScalarType::UInt8;
  std::int64_t layers = 1;  // along the leading list axis of a 4-D file
  ImageGeometry geometry;
  bool gzip = false;
  bool swap = false;  // stored in the other byte order than this machine's
};

Layout parse_layout(const Header& h, const std::string& source) {
  const auto refuse = [&](const std::string& why) { throw Error(ErrorCode::BadData, source + ": " + why); };
  const auto field = [&](const std::string& name) -> const std::string* {
    const auto it = h.fields.find(name);
    return it == h.fields.end() ? nullptr : &it->second;
  };
  const auto required = [&](const std::string& name) -> const std::string& {
    const std::string* value = field(name);
    if (!value) refuse("NRRD header has no \"" + name + "\" field");
    return *value;
  };
  Layout layout;
  layout.type = parse_type(required("type"), source);
  std::int64_t dimension = 0;
  if (!parse_integer(required("dimension"), dimension) || (dimension != 3 && dimension != 4))
    refuse("dimension " + printable_excerpt(required("dimension")) + ": a segmentation is 3-D, or 4-D with its layers first");
  const int first_spatial = dimension == 4 ? 1 : 0;

  const std::vector<std::string> sizes = words(required("sizes"));
  if (static_cast<std::int64_t>(sizes.size()) != dimension)
    refuse("sizes \"" + printable_excerpt(required("sizes")) + "\" gives " + std::to_string(sizes.size()) + " sizes for dimension " + std::to_string(dimension));
  std::array<std::int64_t, 4> size{};
  for (std::size_t a = 0; a < sizes.size(); ++a)
    if (!parse_integer(sizes[a], size[a]) || size[a] < 1 || size[a] > std::numeric_limits<std::int32_t>::max())
      refuse("sizes: " + printable_excerpt(sizes[a]) + " is not a size (1 to 2147483647) along axis " + std::to_string(a));
  layout.layers = dimension == 4 ? size[0] : 1;
  for (int a = 0; a < 3; ++a) layout.geometry.size[static_cast<std::size_t>(a)] = size[static_cast<std::size_t>(a + first_spatial)];

  if (const std::string* kinds = field("kinds")) {
    const std::vector<std::string> k = words(*kinds);
    if (static_cast<std::int64_t>(k.size()) != dimension) refuse("kinds \"" + printable_excerpt(*kinds) + "\" gives " + std::to_string(k.size()) + " kinds for dimension " + std::to_string(dimension));
    for (int a = 0; a < dimension; ++a) {
      const std::string kind = lower(k[static_cast<std::size_t>(a)]);
      const bool spatial = kind == "domain" || kind == "space" || kind == "???" || kind == "none";
      if (a < first_spatial && (kind == "domain" || kind == "space"))
        refuse("kinds \"" + printable_excerpt(*kinds) + "\": the first axis of a 4-D segmentation must be its list of layers, not a " + kind + " axis");
      if (a >= first_spatial && !spatial) refuse("kinds \"" + printable_excerpt(*kinds) + "\": axis " + std::to_string(a) + " is " + kind + ", not a spatial (domain) axis");
    }
  }

  // The frame: LPS as volmesh keeps it; RAS and LAS files have their x (and y) axes flipped.
  Vec3 flip{1, 1, 1};
  if (const std::string* space = field("space")) {
    const std::string s = lower(*space);
    if (s == "right-anterior-superior" || s == "ras") flip = {-1, -1, 1};
    else if (s == "left-anterior-superior" || s == "las") flip = {-1, 1, 1};
    else if (s != "left-posterior-superior" && s != "lps")
      refuse("space \"" + printable_excerpt(*space) + "\": expected left-posterior-superior, right-anterior-superior or left-anterior-superior");
  } else if (const std::string* space_dimension = field("space dimension")) {
    std::int64_t d = 0;
    if (!parse_integer(*space_dimension, d) || d != 3) refuse("space dimension " + printable_excerpt(*space_dimension) + ": a segmentation lies in 3-D space");
  }
  ImageGeometry& g = layout.geometry;
  if (const std::string* directions = field("space directions")) {
    const std::vector<std::string> d = words(*directions);
    if (static_cast<std::int64_t>(d.size()) != dimension)
      refuse("space directions \"" + printable_excerpt(*directions) + "\" gives " + std::to_string(d.size()) + " directions for dimension " + std::to_string(dimension));
    if (dimension == 4 && d[0] != "none") refuse("space directions: the first axis of a 4-D segmentation lists its layers and must be \"none\", not " + printable_excerpt(d[0]));
    for (int a = 0; a < 3; ++a) {
      Vec3 v;
      const std::string& word = d[static_cast<std::size_t>(a + first_spatial)];
      if (!parse_vector(word, v)) refuse("space directions: " + printable_excerpt(word) + " is not a vector (x,y,z) of finite numbers (axis " + std::to_string(a + first_spatial) + ")");
      const double length = norm(v);
      if (!(length > 0) || !std::isfinite(length)) refuse("space directions: " + printable_excerpt(word) + " has no length (axis " + std::to_string(a + first_spatial) + ")");
      g.spacing_mm[a] = length;
      for (int r = 0; r < 3; ++r) g.direction.m[static_cast<std::size_t>(r)][static_cast<std::size_t>(a)] = flip[r] * v[r] / length;
    }
  } else if (const std::string* spacings = field("spacings")) {
    const std::vector<std::string> s = words(*spacings);
    if (static_cast<std::int64_t>(s.size()) != dimension) refuse("spacings \"" + printable_excerpt(*spacings) + "\" gives " + std::to_string(s.size()) + " spacings for dimension " + std::to_string(dimension));
    for (int a = 0; a < 3; ++a) {
      const std::string& word = s[static_cast<std::size_t>(a + first_spatial)];
      if (!parse_number(word, g.spacing_mm[a]) || !(g.spacing_mm[a] > 0)) refuse("spacings: " + printable_excerpt(word) + " is not a positive spacing (axis " + std::to_string(a + first_spatial) + ")");
    }
  }
  if (const std::string* origin = field("space origin")) {
    Vec3 o;
    if (!parse_vector(*origin, o)) refuse("space origin \"" + printable_excerpt(*origin) + "\" is not a vector (x,y,z) of finite numbers");
    g.origin_mm = {flip.x * o.x, flip.y * o.y, flip.z * o.z};
  }
  g.validate(source);

  const std::string encoding = lower(required("encoding"));
  if (encoding == "gzip" || encoding == "gz") layout.gzip = true;
  else if (encoding != "raw")
    refuse("encoding \"" + printable_excerpt(encoding) + "\": segmentations are read raw or gzip-encoded (what Slicer writes)");
  if (byte_size(layout.type) > 1) {
    const std::string* endian = field("endian");
    if (!endian) refuse("NRRD header has no \"endian\" field for its " + std::string(to_string(layout.type)) + " voxels");
    const std::string e = lower(*endian);
    if (e != "little" && e != "big") refuse("endian \"" + printable_excerpt(*endian) + "\": expected little or big");
    layout.swap = (e == "little") != kHostLittleEndian;
  }
  if (field("data file")) refuse("the voxels are in another file (\"data file\"); segmentations are read with their data attached, as Slicer writes them");
  for (const char* skip : {"line skip", "byte skip"})
    if (const std::string* value = field(skip); value && *value != "0") refuse(std::string(skip) + " " + printable_excerpt(*value) + ": segmentations are read without skips");
  return layout;
}

std::vector<Segment> parse_segments(const Header& h, const Layout& layout, const std::string& source) {
  const auto refuse = [&](const std::string& why) { throw Error(ErrorCode::BadData, source + ": " + why); };
  if (h.values.count("Segmentation_Extent"))
    refuse("a segmentation in the layout of Slicer before 4.11 (Segmentation_Extent, one segment per volume); open it in a recent Slicer and save it again");
  std::int64_t count = 0;
  while (h.values.count("Segment" + std::to_string(count) + "_ID")) ++count;
  // Fields of segments past the numbered run: a segment whose ID is missing, or damage.
  for (const auto& [key, value] : h.values) {
    if (key.compare(0, 7, "Segment") != 0 || key.size() < 9 || !std::isdigit(static_cast<unsigned char>(key[7]))) continue;
    const auto underscore = key.find('_', 7);
    std::int64_t n = -1;
    if (underscore == std::string::npos || underscore - 7 > 9 || !parse_integer(key.substr(7, underscore - 7), n) || n >= count)
      refuse("key " + printable_excerpt(key) + " belongs to no segment: segments are numbered 0, 1, 2, ... each with a SegmentN_ID (" + std::to_string(count) + " found)");
  }
  std::vector<Segment> segments;
  std::map<std::string, std::int64_t> number_of_id;
  std::map<std::pair<int, std::int64_t>, std::int64_t> number_of_value;  // (layer, label value) -> segment number
  const std::int64_t largest = type_max(layout.type);
  for (std::int64_t n = 0; n < count; ++n) {
    const std::string prefix = "Segment" + std::to_string(n) + "_";
    const auto value = [&](const std::string& name) -> const std::string* {
      const auto it = h.values.find(prefix + name);
      return it == h.values.end() ? nullptr : &it->second;
    };
    Segment s;
    s.id = *value("ID");
    if (s.id.empty()) refuse(prefix + "ID is empty");
    s.name = value("Name") && !value("Name")->empty() ? *value("Name") : s.id;
    for (const auto& [text, what] : {std::pair{&s.id, "ID"}, std::pair{&s.name, "Name"}})
      if (has_control_byte(*text)) refuse(prefix + what + " \"" + printable_excerpt(*text, 60) + "\" holds a control byte");
    if (const auto [it, added] = number_of_id.emplace(s.id, n); !added)
      refuse("Segment" + std::to_string(it->second) + " and Segment" + std::to_string(n) + " have the same ID \"" + printable_excerpt(s.id, 60) + "\"");
    if (const std::string* color = value("Color")) {
      const std::vector<std::string> c = words(*color);
      bool ok = c.size() == 3;
      for (std::size_t i = 0; ok && i < 3; ++i) ok = parse_number(c[i], s.color_rgb[i]) && s.color_rgb[i] >= 0 && s.color_rgb[i] <= 1;
      if (!ok) refuse(prefix + "Color \"" + printable_excerpt(*color) + "\" is not three numbers from 0 to 1 (red green blue)");
    }
    s.file_label = 1;  // vtkSegment's default
    if (const std::string* label = value("LabelValue")) {
      if (!parse_integer(trimmed(*label), s.file_label) || s.file_label < 1)
        refuse(prefix + "LabelValue \"" + printable_excerpt(*label) + "\" is not a label value (1 or more)");
      if (s.file_label > largest || s.file_label > std::numeric_limits<std::int32_t>::max())
        refuse(prefix + "LabelValue " + std::to_string(s.file_label) + " does not fit the file's " + std::string(to_string(layout.type)) + " voxels");
    }
    std::int64_t layer = n;  // Slicer's default: one layer per segment
    if (const std::string* text = value("Layer"))
      if (!parse_integer(trimmed(*text), layer)) refuse(prefix + "Layer \"" + printable_excerpt(*text) + "\" is not a layer number");
    if (layer < 0 || layer >= layout.layers)
      refuse(prefix + "Layer " + std::to_string(layer) + " is out of range: the file has " + std::to_string(layout.layers) + (layout.layers == 1 ? " layer" : " layers"));
    s.layer = static_cast<int>(layer);
    const auto& size = layout.geometry.size;
    s.extent = {0, size[0] - 1, 0, size[1] - 1, 0, size[2] - 1};
    if (const std::string* extent = value("Extent")) {
      const std::vector<std::string> e = words(*extent);
      bool ok = e.size() == 6;
      for (std::size_t i = 0; ok && i < 6; ++i)
        ok = parse_integer(e[i], s.extent[i]) && std::abs(s.extent[i]) <= std::numeric_limits<std::int32_t>::max();
      if (!ok) refuse(prefix + "Extent \"" + printable_excerpt(*extent) + "\" is not six voxel indices (i0 i1 j0 j1 k0 k1)");
    }
    if (const auto [it, added] = number_of_value.emplace(std::pair{s.layer, s.file_label}, n); !added)
      refuse("Segment" + std::to_string(it->second) + " and Segment" + std::to_string(n) + " both have label value " + std::to_string(s.file_label) + " in layer " +
             std::to_string(s.layer) + ": the voxels cannot say which is which");
    segments.push_back(std::move(s));
  }
  return segments;
}

// The voxel data after the header, raw or through zlib, read in chunks.
class DataReader {
 public:
  DataReader(const fs::path& path, std::uint64_t offset, bool gzip, const std::string& source) : source_(source) {
    if (!gzip) {
      raw_.open(path, std::ios::binary);
      raw_.seekg(static_cast<std::streamoff>(offset));
      if (!raw_) throw Error(ErrorCode::NoInput, source + ": cannot read the voxels");
      return;
    }
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 || ::lseek(fd, static_cast<off_t>(offset), SEEK_SET) < 0) {
      if (fd >= 0) ::close(fd);
      throw Error(ErrorCode::NoInput, source + ": cannot read the voxels");
    }
    gz_ = gzdopen(fd, "rb");  // reads from the descriptor's position: the data after the header
    if (!gz_) {
      ::close(fd);
      throw Error(ErrorCode::Temporary, source + ": out of memory opening the compressed voxels");
    }
    // zlib copies what is not a gzip stream as it is; "encoding: gzip" over raw bytes is damage.
    if (gzdirect(gz_)) {
      gzclose(gz_);  // a constructor that throws runs no destructor
      gz_ = nullptr;
      throw Error(ErrorCode::BadData, source + ": the header says gzip, the data after it is not a gzip stream");
    }
  }
  ~DataReader() {
    if (gz_) gzclose(gz_);
  }
  DataReader(const DataReader&) = delete;
  DataReader& operator=(const DataReader&) = delete;

  // Reads `size` bytes into `buffer`, which holds size + 1; `last`: they end the data, and a gzip stream
  // must end with them. Returns how many came (fewer: the file is short).
  std::size_t read(unsigned char* buffer, std::size_t size, bool last) {
    if (!gz_) {
      raw_.read(reinterpret_cast<char*>(buffer), static_cast<std::streamsize>(size));
      return static_cast<std::size_t>(raw_.gcount());
    }
    if (last) return gzread_final(gz_, buffer, size, source_);
    std::size_t done = 0;
    while (done < size) {
      const int got = gzread(gz_, buffer + done, static_cast<unsigned>(std::min<std::size_t>(size - done, 1u << 30)));
      if (got <= 0) break;
      done += static_cast<std::size_t>(got);
    }
    if (done < size) {
      int code = Z_OK;
      const char* why = gzerror(gz_, &code);
      if (code != Z_OK && code != Z_BUF_ERROR)
        throw Error(ErrorCode::BadData, source_ + ": compressed data is damaged (zlib: " + std::string(why ? why : "read error") + ")");
    }
    return done;
  }

 private:
  std::string source_;
  std::ifstream raw_;
  gzFile gz_ = nullptr;
};

template <class T>
std::int64_t load(const unsigned char* p, bool swap) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, p, sizeof(T));
  if (swap) std::reverse(bytes, bytes + sizeof(T));
  T v;
  std::memcpy(&v, bytes, sizeof(T));
  return static_cast<std::int64_t>(v);
}

// What decoding needs of the segments: per layer, the label values held there and the box Slicer clips
// that layer to; per segment, its label in the output (0: not selected).
struct Plan {
  struct Layer {
    std::vector<std::pair<std::int64_t, std::size_t>> segments;  // (label value, segment number), sorted
    std::array<std::int64_t, 6> box{{0, -1, 0, -1, 0, -1}};
  };
  std::vector<Layer> layers;
  std::vector<std::int64_t> output_label;  // per segment number
  OverlapRule overlap = OverlapRule::Refuse;
};

// A voxel that two selected segments hold: how many, and the first.
struct Overlaps {
  std::int64_t voxels = 0;
  std::array<std::int64_t, 3> first{};
  std::size_t a = 0, b = 0;  // the segment numbers at the first
};

template <class In, class Out>
void decode(DataReader& data, const Layout& layout, const Plan& plan, Out* out, Overlaps& overlaps, const std::string& source) {
  const auto& size = layout.geometry.size;
  const std::size_t layers = static_cast<std::size_t>(layout.layers), voxel_bytes = layers * sizeof(In);
  const std::uint64_t total = static_cast<std::uint64_t>(layout.geometry.voxel_count());
  const std::uint64_t chunk_voxels = std::max<std::uint64_t>(1, (std::uint64_t{1} << 20) / voxel_bytes);
  std::vector<unsigned char> buffer(static_cast<std::size_t>(std::min(chunk_voxels, total)) * voxel_bytes + 1);
  std::int64_t i = 0, j = 0, k = 0;
  for (std::uint64_t done = 0; done < total;) {
    const std::uint64_t n = std::min(chunk_voxels, total - done);
    const std::size_t bytes = static_cast<std::size_t>(n) * voxel_bytes;
    const std::size_t got = data.read(buffer.data(), bytes, done + n == total);
    if (got != bytes)
      throw Error(ErrorCode::BadData, source + ": truncated file: the header announces " + std::to_string(total * voxel_bytes) + " bytes of voxels, the file holds " +
                                          std::to_string(done * voxel_bytes + got));
    for (std::uint64_t v = 0; v < n; ++v) {
      const unsigned char* p = buffer.data() + v * voxel_bytes;
      // The selected segments holding this voxel: the winner by the overlap rule, and the first two.
      std::size_t winner = 0, holders = 0, first_holder = 0, second_holder = 0;
      for (std::size_t l = 0; l < layers; ++l) {
        const std::int64_t value = load<In>(p + l * sizeof(In), layout.swap);
        if (value == 0) continue;
        const Plan::Layer& layer = plan.layers[l];
        if (i < layer.box[0] || i > layer.box[1] || j < layer.box[2] || j > layer.box[3] || k < layer.box[4] || k > layer.box[5]) continue;
        const auto it = std::lower_bound(layer.segments.begin(), layer.segments.end(), std::pair{value, std::size_t{0}});
        if (it == layer.segments.end() || it->first != value || plan.output_label[it->second] == 0) continue;
        const std::size_t number = it->second;
        if (holders == 0) first_holder = winner = number;
        if (holders == 1) second_holder = number;
        if (holders > 0) winner = plan.overlap == OverlapRule::Last ? std::max(winner, number) : std::min(winner, number);
        ++holders;
      }
      if (holders > 1 && overlaps.voxels++ == 0)
        overlaps = {1, {i, j, k}, std::min(first_holder, second_holder), std::max(first_holder, second_holder)};
      out[done + v] = static_cast<Out>(holders > 0 ? plan.output_label[winner] : 0);
      if (++i == size[0]) {
        i = 0;
        if (++j == size[1]) j = 0, ++k;
      }
    }
    done += n;
  }
}

template <class In>
void decode_into(DataReader& data, const Layout& layout, const Plan& plan, Volume& volume, Overlaps& overlaps, const std::string& source) {
  std::visit([&](auto& voxels) { decode<In>(data, layout, plan, voxels.data(), overlaps, source); }, volume.storage());
}

// The smallest of the label maps' usual types that holds every label.
ScalarType output_type(std::int64_t largest_label) {
  if (largest_label <= std::numeric_limits<std::uint8_t>::max()) return ScalarType::UInt8;
  if (largest_label <= std::numeric_limits<std::uint16_t>::max()) return ScalarType::UInt16;
  return ScalarType::Int32;
}

std::string quoted_names(const std::vector<Segment>& segments) {
  std::string list;
  for (const Segment& s : segments) list += (list.empty() ? "\"" : ", \"") + printable_excerpt(s.name, 60) + "\"";
  return list.empty() ? "none" : list;
}

}  // namespace

bool is_segmentation(const fs::path& path) {
  const std::string name = lower(path.filename().string());
  if (ends_with(name, ".seg.nrrd")) return true;
  if (!ends_with(name, ".nrrd")) return false;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  try {
    const std::optional<Header> header = read_header(path, path.string(), false);
    if (!header) return false;
    const auto first = header->values.lower_bound("Segment0_");
    return first != header->values.end() && first->first.compare(0, 9, "Segment0_") == 0;
  } catch (const Error&) {
    return false;
  }
}

Volume read_segmentation(const fs::path& path, const ReadOptions& options, ReadNotes* notes) {
  const std::string source = path.string();
  const Header header = *read_header(path, source, true);
  const Layout layout = parse_layout(header, source);
  std::vector<Segment> segments = parse_segments(header, layout, source);

  // The selection, by name, in the file's order.
  std::vector<bool> selected(segments.size(), options.segments.empty());
  for (const std::string& name : options.segments) {
    bool found = false;
    for (std::size_t n = 0; n < segments.size(); ++n)
      if (segments[n].name == name) selected[n] = found = true;
    if (!found)
      throw Error(ErrorCode::InvalidArgument, "segments",
                  "\"" + printable_excerpt(name, 60) + "\": " + source + " has no segment of that name (its segments: " + quoted_names(segments) + ")");
  }
  // Slicer makes a layer for a segment or several, so a file has no more layers than segments; more are
  // damage (and each voxel's layers are decoded at once: a claim of 2^31 layers is not allocated).
  if (layout.layers > 1 && layout.layers > static_cast<std::int64_t>(segments.size()))
    throw Error(ErrorCode::BadData, source + ": " + std::to_string(layout.layers) + " layers for " + std::to_string(segments.size()) +
                                        (segments.size() == 1 ? " segment" : " segments") + " (Segment0_ID, ...): each layer holds a segment at least");

  // Labels: the label values when the selected segments' values are distinct, else 1, 2, 3, ... in file order.
  Plan plan;
  plan.overlap = options.overlap;
  plan.output_label.assign(segments.size(), 0);
  std::set<std::int64_t> values;
  std::size_t count = 0;
  bool distinct = true;
  for (std::size_t n = 0; n < segments.size(); ++n)
    if (selected[n]) {
      distinct = values.insert(segments[n].file_label).second && distinct;
      ++count;
    }
  std::int64_t next = 0, largest = 0;
  for (std::size_t n = 0; n < segments.size(); ++n)
    if (selected[n]) {
      plan.output_label[n] = distinct ? segments[n].file_label : ++next;
      largest = std::max(largest, plan.output_label[n]);
    }
  plan.layers.resize(static_cast<std::size_t>(layout.layers));
  for (std::size_t n = 0; n < segments.size(); ++n) {
    Plan::Layer& layer = plan.layers[static_cast<std::size_t>(segments[n].layer)];
    layer.segments.emplace_back(segments[n].file_label, n);
    const auto& e = segments[n].extent;
    if (e[0] > e[1] || e[2] > e[3] || e[4] > e[5]) continue;  // an empty segment widens nothing
    if (layer.box[0] > layer.box[1]) {
      layer.box = e;
      continue;
    }
    for (int a = 0; a < 3; ++a) {
      layer.box[2 * a] = std::min(layer.box[2 * a], e[2 * a]);
      layer.box[2 * a + 1] = std::max(layer.box[2 * a + 1], e[2 * a + 1]);
    }
  }
  for (Plan::Layer& layer : plan.layers) std::sort(layer.segments.begin(), layer.segments.end());

  // Before allocating: what the header announces must fit in memory and in the bytes stored.
  const ImageGeometry& g = layout.geometry;
  const std::size_t width = byte_size(layout.type);
  const long double claimed = static_cast<long double>(g.size[0]) * g.size[1] * g.size[2] * static_cast<long double>(layout.layers) * width;
  std::error_code ec;
  const std::uint64_t file_bytes = fs::file_size(path, ec);
  if (ec) throw Error(ErrorCode::NoInput, source + ": cannot read the file's size");
  const std::uint64_t stored = file_bytes > header.data_offset ? file_bytes - header.data_offset : 0;
  if (claimed > static_cast<long double>(std::uint64_t{1} << 62))
    throw Error(ErrorCode::BadData, source + ": truncated file: the header announces " + std::to_string(static_cast<double>(claimed)) + " bytes of voxels, far more than the file holds");
  check_stored_bytes(static_cast<std::uint64_t>(claimed), stored, layout.gzip ? StoredAs::Deflate : StoredAs::Raw, width, source);
  const ScalarType type = segments.empty() ? layout.type : output_type(largest);
  check_allocation(g, type, options.max_bytes, source);

  Volume volume(g, type);
  DataReader data(path, header.data_offset, layout.gzip, source);
  Overlaps overlaps;
  if (segments.empty()) {
    // No segment fields: the voxels are the label map, as Slicer imports a plain label map.
    auto* bytes = static_cast<unsigned char*>(volume.data());
    const std::size_t total = static_cast<std::size_t>(g.voxel_count()) * width;
    // All but the last byte, then that one with the check of the stream's end.
    unsigned char last[2];
    std::size_t got = data.read(bytes, total - 1, false);
    if (got == total - 1 && data.read(last, 1, true) == 1) {
      bytes[total - 1] = last[0];
      ++got;
    }
    if (got != total)
      throw Error(ErrorCode::BadData, source + ": truncated file: the header announces " + std::to_string(total) + " bytes of voxels, the file holds " + std::to_string(got));
    if (layout.swap)
      for (std::size_t at = 0; at < total; at += width) std::reverse(bytes + at, bytes + at + width);
  } else {
    switch (layout.type) {
      case ScalarType::UInt8: decode_into<std::uint8_t>(data, layout, plan, volume, overlaps, source); break;
      case ScalarType::Int8: decode_into<std::int8_t>(data, layout, plan, volume, overlaps, source); break;
      case ScalarType::UInt16: decode_into<std::uint16_t>(data, layout, plan, volume, overlaps, source); break;
      case ScalarType::Int16: decode_into<std::int16_t>(data, layout, plan, volume, overlaps, source); break;
      case ScalarType::UInt32: decode_into<std::uint32_t>(data, layout, plan, volume, overlaps, source); break;
      case ScalarType::Int32: decode_into<std::int32_t>(data, layout, plan, volume, overlaps, source); break;
      default: throw Error(ErrorCode::Internal, source + ": unhandled segmentation voxel type");
    }
    if (overlaps.voxels > 0 && options.overlap == OverlapRule::Refuse) {
      const auto& f = overlaps.first;
      throw Error(ErrorCode::BadData, source + ": segments \"" + printable_excerpt(segments[overlaps.a].name, 60) + "\" and \"" +
                                          printable_excerpt(segments[overlaps.b].name, 60) + "\" overlap: " + std::to_string(overlaps.voxels) +
                                          (overlaps.voxels == 1 ? " voxel lies" : " voxels lie") + " in two selected segments or more, the first at voxel (" +
                                          std::to_string(f[0]) + ", " + std::to_string(f[1]) + ", " + std::to_string(f[2]) +
                                          "); give the overlap rule first or last, or select segments that do not overlap");
    }
  }
  if (notes) {
    notes->overlapping_voxels = overlaps.voxels;
    notes->segments.clear();
    for (std::size_t n = 0; n < segments.size(); ++n)
      if (selected[n]) {
        segments[n].label = plan.output_label[n];
        notes->segments.push_back(segments[n]);
      }
  }
  return volume;
}

void write_segmentation(const Volume& labels, const std::vector<Segment>& segments, const fs::path& path) {
  const std::string target = path.string();
  const auto refuse = [&](const std::string& why) { throw Error(ErrorCode::InvalidArgument, target + ": " + why); };
  if (!ends_with(lower(path.filename().string()), ".nrrd")) refuse("a segmentation is written as .seg.nrrd");
  if (!is_integer(labels.type())) refuse("the image holds floating-point values, not labels: a segmentation stores integer labels");
  const ImageGeometry& g = labels.geometry();
  g.validate(target);
  std::map<std::int64_t, std::size_t> index_of_label;
  std::set<std::string> ids;
  for (std::size_t n = 0; n < segments.size(); ++n) {
    const Segment& s = segments[n];
    if (s.label < 1 || s.label > std::numeric_limits<std::int32_t>::max()) refuse("segment \"" + printable_excerpt(s.name, 60) + "\" has label " + std::to_string(s.label) + " (1 to 2147483647)");
    if (!index_of_label.emplace(s.label, n).second) refuse("two segments have label " + std::to_string(s.label));
    if (s.id.empty()) refuse("segment \"" + printable_excerpt(s.name, 60) + "\" has no ID");
    if (!ids.insert(s.id).second) refuse("two segments have the ID \"" + printable_excerpt(s.id, 60) + "\"");
    if (has_control_byte(s.id) || has_control_byte(s.name)) refuse("segment \"" + printable_excerpt(s.name, 60) + "\" has a control byte in its name or ID");
    for (const double c : s.color_rgb)
      if (!(c >= 0 && c <= 1)) refuse("segment \"" + printable_excerpt(s.name, 60) + "\" has a colour component outside 0..1");
  }
  const std::int64_t largest = index_of_label.empty() ? 0 : index_of_label.rbegin()->first;
  const ScalarType type = output_type(largest);

  // The voxels as written (labels of no segment become 0), and each segment's box of voxels.
  std::vector<std::array<std::int64_t, 6>> extents(segments.size(), {{0, -1, 0, -1, 0, -1}});
  std::vector<unsigned char> voxels(static_cast<std::size_t>(labels.voxel_count()) * byte_size(type));
  std::int64_t linear = 0;
  for (std::int64_t k = 0; k < g.size[2]; ++k)
    for (std::int64_t j = 0; j < g.size[1]; ++j)
      for (std::int64_t i = 0; i < g.size[0]; ++i, ++linear) {
        const auto value = static_cast<std::int64_t>(labels.value(linear));
        const auto it = value == 0 ? index_of_label.end() : index_of_label.find(value);
        const std::int64_t written = it == index_of_label.end() ? 0 : value;
        if (it != index_of_label.end()) {
          auto& e = extents[it->second];
          e = e[0] > e[1] ? std::array<std::int64_t, 6>{i, i, j, j, k, k}
                          : std::array<std::int64_t, 6>{std::min(e[0], i), std::max(e[1], i), std::min(e[2], j), std::max(e[3], j), std::min(e[4], k), std::max(e[5], k)};
        }
        // Little-endian, whatever this machine's order.
        for (std::size_t b = 0; b < byte_size(type); ++b)
          voxels[static_cast<std::size_t>(linear) * byte_size(type) + b] = static_cast<unsigned char>((static_cast<std::uint64_t>(written) >> (8 * b)) & 0xff);
      }

  std::ostringstream h;
  h.imbue(std::locale::classic());
  const auto vector = [&](Vec3 v) { h << '(' << number(v.x) << ',' << number(v.y) << ',' << number(v.z) << ')'; };
  h << "NRRD0004\n# a 3D Slicer segmentation written by volmesh\n";
  h << "type: " << (type == ScalarType::UInt8 ? "unsigned char" : type == ScalarType::UInt16 ? "unsigned short" : "int") << "\n";
  h << "dimension: 3\nspace: left-posterior-superior\n";
  h << "sizes: " << g.size[0] << ' ' << g.size[1] << ' ' << g.size[2] << "\nspace directions:";
  for (int a = 0; a < 3; ++a) {
    h << ' ';
    vector(g.spacing_mm[a] * g.direction.column(a));
  }
  h << "\nkinds: domain domain domain\nencoding: gzip\n";
  if (byte_size(type) > 1) h << "endian: little\n";
  h << "space origin: ";
  vector(g.origin_mm);
  h << "\n";
  for (std::size_t n = 0; n < segments.size(); ++n) {
    const Segment& s = segments[n];
    const std::string prefix = "Segment" + std::to_string(n) + "_";
    const auto& e = extents[n];
    // "AutoGenerated 0": Slicer keeps the name and colour as given rather than deriving them from a terminology.
    h << prefix << "Color:=" << number(s.color_rgb[0]) << ' ' << number(s.color_rgb[1]) << ' ' << number(s.color_rgb[2]) << "\n";
    h << prefix << "ColorAutoGenerated:=0\n";
    h << prefix << "Extent:=" << e[0] << ' ' << e[1] << ' ' << e[2] << ' ' << e[3] << ' ' << e[4] << ' ' << e[5] << "\n";
    h << prefix << "ID:=" << escaped(s.id) << "\n";
    h << prefix << "LabelValue:=" << s.label << "\n";
    h << prefix << "Layer:=0\n";
    h << prefix << "Name:=" << escaped(s.name) << "\n";
    h << prefix << "NameAutoGenerated:=0\n";
    h << prefix << "Tags:=\n";
  }
  // Slicer keeps the grid of the segmentation as its reference geometry: the voxel-to-world matrix in RAS,
  // row by row, then the extent, each followed by ';' (vtkSegmentationConverter::SerializeImageGeometry).
  h << "Segmentation_ContainedRepresentationNames:=Binary labelmap|\n";
  h << "Segmentation_ConversionParameters:=Reference image geometry|";
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      const double ras = r == 3 ? (c == 3 ? 1.0 : 0.0) : (r < 2 ? -1.0 : 1.0) * (c == 3 ? g.origin_mm[r] : g.spacing_mm[c] * g.direction.m[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)]);
      h << number(ras) << ';';
    }
  h << "0;" << g.size[0] - 1 << ";0;" << g.size[1] - 1 << ";0;" << g.size[2] - 1 << ";|Geometry of the label map the segments were written from&\n";
  h << "Segmentation_MasterRepresentation:=Binary labelmap\n";
  h << "Segmentation_ReferenceImageExtentOffset:=0 0 0\n\n";
  const std::string header = h.str();

  AtomicOutput out(path);
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(out.temporary().c_str(), "wb"), std::fclose);
  if (!file) throw Error(ErrorCode::CannotCreateOutput, target + ": cannot create file");
  const auto write = [&](const void* data, std::size_t size) {
    if (std::fwrite(data, 1, size, file.get()) != size) throw Error(ErrorCode::CannotCreateOutput, target + ": write failed (disk full?)");
  };
  write(header.data(), header.size());
  // A gzip stream (windowBits 15 + 16), as teem writes one after the header.
  z_stream z{};
  if (deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) throw Error(ErrorCode::Temporary, target + ": out of memory starting the compression");
  std::vector<unsigned char> chunk(1 << 16);
  std::size_t fed = 0;
  int status = Z_OK;
  while (status != Z_STREAM_END) {
    if (z.avail_in == 0 && fed < voxels.size()) {
      const std::size_t n = std::min<std::size_t>(voxels.size() - fed, 1u << 30);
      z.next_in = voxels.data() + fed;
      z.avail_in = static_cast<uInt>(n);
      fed += n;
    }
    z.next_out = chunk.data();
    z.avail_out = static_cast<uInt>(chunk.size());
    status = deflate(&z, fed == voxels.size() ? Z_FINISH : Z_NO_FLUSH);
    if (status == Z_STREAM_ERROR) {
      deflateEnd(&z);
      throw Error(ErrorCode::Internal, target + ": compression failed");
    }
    try {
      write(chunk.data(), chunk.size() - z.avail_out);
    } catch (const Error&) {
      deflateEnd(&z);
      throw;
    }
  }
  deflateEnd(&z);
  if (std::fflush(file.get()) != 0 || std::fclose(file.release()) != 0) throw Error(ErrorCode::CannotCreateOutput, target + ": write failed on close (disk full?)");
  out.commit();
}

}  // namespace volmesh::detail
