// INRIMAGE-4 (.inr, .inr.gz), the format of CGAL's image data sets, read and written without ITK.
//
// The header is text in blocks of 256 bytes: "#INRIMAGE-4#{", one KEY=value line per field, optional
// "#"-prefixed user lines, then padding and "##}\n" closing the last block; the voxels follow, x fastest.
// Fields: XDIM YDIM ZDIM VDIM, TYPE (float | unsigned fixed | signed fixed), PIXSIZE ("32 bits"),
// CPU (decm/alpha/pc little-endian, sun/sgi big-endian), VX VY VZ (spacing, mm), TX TY TZ (translation, mm,
// as CGAL writes it). INRIMAGE has no orientation; volmesh stores one in a user line
// "#volmesh-direction=d00 d01 d02 d10 ... d22" (row-major) that other readers skip as a comment.
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <sstream>

#include "io_detail.hpp"
#include "volmesh/core/atomic_file.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/image/summary.hpp"

namespace volmesh::detail {

namespace {

constexpr const char* kMagic = "#INRIMAGE-4#{";
constexpr const char* kDirectionKey = "#volmesh-direction=";
constexpr std::size_t kBlock = 256;
constexpr std::size_t kMaxHeaderBlocks = 64;

struct GzFile {
  gzFile file = nullptr;
  ~GzFile() {
    if (file) gzclose(file);
  }
};

bool host_is_little_endian() {
  const std::uint16_t probe = 1;
  unsigned char first;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

void swap_bytes(unsigned char* data, std::size_t count, std::size_t width) {
  for (std::size_t v = 0; v < count; ++v) {
    unsigned char* p = data + v * width;
    for (std::size_t a = 0, b = width - 1; a < b; ++a, --b) std::swap(p[a], p[b]);
  }
}

// Reads up to `size` bytes; gzread takes an unsigned count, so large buffers go in chunks.
std::size_t read_all(gzFile file, unsigned char* data, std::size_t size) {
  std::size_t done = 0;
  while (done < size) {
    const unsigned chunk = static_cast<unsigned>(std::min<std::size_t>(size - done, 1u << 30));
    const int got = gzread(file, data + done, chunk);
    if (got <= 0) break;
    done += static_cast<std::size_t>(got);
  }
  return done;
}

double parse_number(const std::map<std::string, std::string>& fields, const std::string& key, double fallback,
                    const std::string& source) {
  const auto it = fields.find(key);
  if (it == fields.end()) return fallback;
  std::istringstream in(it->second);
  in.imbue(std::locale::classic());
  double value;
  if (!(in >> value)) throw Error(ErrorCode::BadData, source + ": INR header field " + key + "=" + it->second + " is not a number");
  return value;
}

std::int64_t parse_dimension(const std::map<std::string, std::string>& fields, const std::string& key,
                             const std::string& source) {
  const auto it = fields.find(key);
  if (it == fields.end()) throw Error(ErrorCode::BadData, source + ": INR header has no " + key + " field");
  std::istringstream in(it->second);
  long long value;
  if (!(in >> value) || value < 1)
    throw Error(ErrorCode::BadData, source + ": INR header field " + key + "=" + it->second + " is not a positive size");
  return value;
}

ScalarType parse_type(const std::map<std::string, std::string>& fields, const std::string& source) {
  const auto type = fields.find("TYPE");
  const auto pixsize = fields.find("PIXSIZE");
  if (type == fields.end() || pixsize == fields.end())
    throw Error(ErrorCode::BadData, source + ": INR header lacks TYPE or PIXSIZE");
  int bits = 0;
  std::istringstream(pixsize->second) >> bits;
  const std::string& t = type->second;
  if (t == "float" && bits == 32) return ScalarType::Float32;
  if (t == "float" && bits == 64) return ScalarType::Float64;
  if (t == "unsigned fixed" && bits == 8) return ScalarType::UInt8;
  if (t == "unsigned fixed" && bits == 16) return ScalarType::UInt16;
  if (t == "unsigned fixed" && bits == 32) return ScalarType::UInt32;
  if (t == "signed fixed" && bits == 8) return ScalarType::Int8;
  if (t == "signed fixed" && bits == 16) return ScalarType::Int16;
  if (t == "signed fixed" && bits == 32) return ScalarType::Int32;
  throw Error(ErrorCode::BadData, source + ": unsupported INR voxel type TYPE=" + t + " PIXSIZE=" + pixsize->second);
}

bool parse_little_endian(const std::map<std::string, std::string>& fields, const std::string& source) {
  const auto cpu = fields.find("CPU");
  if (cpu == fields.end()) throw Error(ErrorCode::BadData, source + ": INR header has no CPU field (byte order unknown)");
  const std::string& c = cpu->second;
  if (c == "decm" || c == "alpha" || c == "pc") return true;
  if (c == "sun" || c == "sgi") return false;
  throw Error(ErrorCode::BadData, source + ": unknown INR byte order CPU=" + c);
}

const char* inr_type_name(ScalarType type) {
  if (!is_integer(type)) return "float";
  const bool is_signed = type == ScalarType::Int8 || type == ScalarType::Int16 || type == ScalarType::Int32;
  return is_signed ? "signed fixed" : "unsigned fixed";
}

}  // namespace

Volume read_inr(const std::filesystem::path& path, const ReadOptions& options) {
  const std::string source = path.string();
  GzFile in;
  in.file = gzopen(source.c_str(), "rb");  // reads plain files too
  if (!in.file) throw Error(ErrorCode::NoInput, source + ": cannot open file");

  std::string header;
  for (std::size_t block = 0;; ++block) {
    if (block == kMaxHeaderBlocks)
      throw Error(ErrorCode::BadData, source + ": INR header does not end within " + std::to_string(kMaxHeaderBlocks * kBlock) + " bytes");
    unsigned char buffer[kBlock];
    if (read_all(in.file, buffer, kBlock) != kBlock)
      throw Error(ErrorCode::BadData, source + ": truncated INR header (file ends before the closing \"##}\")");
    header.append(reinterpret_cast<const char*>(buffer), kBlock);
    if (block == 0 && header.compare(0, std::strlen(kMagic), kMagic) != 0)
      throw Error(ErrorCode::BadData, source + ": not an INRIMAGE-4 file (no \"#INRIMAGE-4#{\" magic)");
    if (header.find("##}\n", header.size() - kBlock) != std::string::npos) break;
  }

  std::map<std::string, std::string> fields;
  std::string direction_text;
  std::istringstream lines(header);
  std::string line;
  std::getline(lines, line);  // magic
  while (std::getline(lines, line) && line.compare(0, 3, "##}") != 0) {
    if (line.compare(0, std::strlen(kDirectionKey), kDirectionKey) == 0) {
      direction_text = line.substr(std::strlen(kDirectionKey));
    } else if (!line.empty() && line[0] != '#') {
      const auto eq = line.find('=');
      if (eq != std::string::npos) fields[line.substr(0, eq)] = line.substr(eq + 1);
    }
  }

  ImageGeometry geometry;
  geometry.size = {parse_dimension(fields, "XDIM", source), parse_dimension(fields, "YDIM", source),
                   parse_dimension(fields, "ZDIM", source)};
  if (fields.count("VDIM") && parse_dimension(fields, "VDIM", source) != 1)
    throw Error(ErrorCode::BadData, source + ": INR image has VDIM=" + fields["VDIM"] + " components per voxel; only scalar images are supported");
  geometry.spacing_mm = {parse_number(fields, "VX", 1, source), parse_number(fields, "VY", 1, source),
                         parse_number(fields, "VZ", 1, source)};
  geometry.origin_mm = {parse_number(fields, "TX", 0, source), parse_number(fields, "TY", 0, source),
                        parse_number(fields, "TZ", 0, source)};
  if (!direction_text.empty()) {
    std::istringstream d(direction_text);
    d.imbue(std::locale::classic());
    for (auto& row : geometry.direction.m)
      for (double& value : row)
        if (!(d >> value)) throw Error(ErrorCode::BadData, source + ": malformed volmesh-direction line in INR header");
  }
  const ScalarType type = parse_type(fields, source);
  const bool little = parse_little_endian(fields, source);
  geometry.validate(source);
  check_allocation(geometry, type, options.max_bytes, source);
  const std::size_t width = byte_size(type);
  const std::size_t bytes = static_cast<std::size_t>(geometry.voxel_count()) * width;
  // A .inr.gz is one gzip stream, header included; gzdirect() says whether zlib reads the file as it is (a
  // plain .inr, whose voxels follow the header).
  std::error_code ec;
  const std::uint64_t file_bytes = std::filesystem::file_size(path, ec);
  if (!ec) {
    if (gzdirect(in.file))
      check_stored_bytes(bytes, file_bytes > header.size() ? file_bytes - header.size() : 0, StoredAs::Raw, width, source);
    else
      check_stored_bytes(bytes, file_bytes, StoredAs::Deflate, width, source);
  }

  Volume volume(geometry, type);
  auto* data = static_cast<unsigned char*>(volume.data());
  // All but the last voxel byte, then that one through gzread_final, which checks the end of a gzip stream.
  std::size_t got = read_all(in.file, data, bytes - 1);
  unsigned char last[2];
  if (got == bytes - 1 && gzread_final(in.file, last, 1, source) == 1) {
    data[bytes - 1] = last[0];
    ++got;
  }
  if (got != bytes)
    throw Error(ErrorCode::BadData, source + ": truncated file: the header announces " + std::to_string(bytes) +
                                        " bytes of voxels, the file holds " + std::to_string(got));
  if (little != host_is_little_endian() && width > 1) swap_bytes(data, static_cast<std::size_t>(geometry.voxel_count()), width);
  volmesh::check_finite(volume, source);
  return volume;
}

void write_inr(const Volume& volume, const std::filesystem::path& path, bool gzip) {
  const std::string target = path.string();
  const ImageGeometry& g = volume.geometry();
  const ScalarType type = volume.type();

  std::ostringstream h;
  h.imbue(std::locale::classic());
  h.precision(17);
  h << kMagic << "\nXDIM=" << g.size[0] << "\nYDIM=" << g.size[1] << "\nZDIM=" << g.size[2] << "\nVDIM=1\n";
  h << "TYPE=" << inr_type_name(type) << "\n";
  h << "PIXSIZE=" << byte_size(type) * 8 << " bits\n";
  if (is_integer(type)) h << "SCALE=2**0\n";
  h << "CPU=" << (host_is_little_endian() ? "decm" : "sun") << "\n";
  h << "VX=" << g.spacing_mm.x << "\nVY=" << g.spacing_mm.y << "\nVZ=" << g.spacing_mm.z << "\n";
  h << "TX=" << g.origin_mm.x << "\nTY=" << g.origin_mm.y << "\nTZ=" << g.origin_mm.z << "\n";
  if (!(g.direction == Mat3::identity())) {
    h << kDirectionKey;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) h << (r || c ? " " : "") << g.direction.m[r][c];
    h << "\n";
  }
  std::string header = h.str();
  const std::size_t closing = std::strlen("##}\n");
  const std::size_t total = (header.size() + closing + kBlock - 1) / kBlock * kBlock;
  header.append(total - closing - header.size(), '\n');
  header += "##}\n";

  AtomicOutput out(path);
  GzFile file;
  file.file = gzopen(out.temporary().c_str(), gzip ? "wb6" : "wbT");  // "T": plain, no gzip wrapper
  if (!file.file) throw Error(ErrorCode::CannotCreateOutput, target + ": cannot create file");
  const auto write = [&](const void* data, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t done = 0; done < size;) {
      const unsigned chunk = static_cast<unsigned>(std::min<std::size_t>(size - done, 1u << 30));
      if (gzwrite(file.file, p + done, chunk) != static_cast<int>(chunk))
        throw Error(ErrorCode::CannotCreateOutput, target + ": write failed (disk full?)");
      done += chunk;
    }
  };
  write(header.data(), header.size());
  write(volume.data(), static_cast<std::size_t>(volume.voxel_count()) * byte_size(type));
  const int closed = gzclose(file.file);
  file.file = nullptr;
  if (closed != Z_OK) throw Error(ErrorCode::CannotCreateOutput, target + ": write failed on close (disk full?)");
  out.commit();
}

}  // namespace volmesh::detail
