// The ITK back end of the image readers and writers: NRRD, NIfTI, MetaImage and DICOM series.
// ITK types stay in this file; ITK and GDCM exceptions are translated to volmesh::Error here, in one line
// that starts with the path.
#include <gdcmDirectory.h>
#include <gdcmScanner.h>
#include <gdcmTrace.h>
#include <gdcmUIDGenerator.h>
#include <itkGDCMImageIO.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImage.h>
#include <itkImageFileWriter.h>
#include <itkImageSeriesReader.h>
#include <itkMetaDataObject.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <type_traits>

#include "io_detail.hpp"
#include "itk_message.hpp"
#include "volmesh/core/atomic_file.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/image/summary.hpp"

namespace volmesh::detail {

namespace fs = std::filesystem;
using IOComponent = itk::IOComponentEnum;

std::string itk_message(const itk::ExceptionObject& e) {
  std::string text = one_line(e.GetDescription());
  static const std::regex prefix(R"((itk::ERROR|ITK ERROR): \w+\(0x[0-9a-f]+\): )");
  text = std::regex_replace(text, prefix, "");
  const auto last = text.rfind("[nrrd] ");
  if (last != std::string::npos) {
    text = text.substr(last + 7);
    static const std::regex function(R"(^_?nrrd\w*: )");
    text = std::regex_replace(text, function, "");
  }
  return text;
}

namespace {



itk::ImageIOBase::Pointer make_io(ImageFormat format) {
  switch (format) {
    case ImageFormat::Nrrd: return itk::NrrdImageIO::New().GetPointer();
    case ImageFormat::Nifti: return itk::NiftiImageIO::New().GetPointer();
    case ImageFormat::MetaImage: return itk::MetaImageIO::New().GetPointer();
    case ImageFormat::Inr:
    case ImageFormat::DicomSeries: break;
  }
  throw Error(ErrorCode::Internal, "no ITK reader for this format");
}

ScalarType from_itk(IOComponent component, const std::string& source) {
  switch (component) {
    case IOComponent::UCHAR: return ScalarType::UInt8;
    case IOComponent::CHAR: return ScalarType::Int8;
    case IOComponent::USHORT: return ScalarType::UInt16;
    case IOComponent::SHORT: return ScalarType::Int16;
    case IOComponent::UINT: return ScalarType::UInt32;
    case IOComponent::INT: return ScalarType::Int32;
    case IOComponent::FLOAT: return ScalarType::Float32;
    case IOComponent::DOUBLE: return ScalarType::Float64;
    default: break;
  }
  throw Error(ErrorCode::BadData, source + ": unsupported voxel type " + itk::ImageIOBase::GetComponentTypeAsString(component));
}

IOComponent to_itk(ScalarType type) {
  switch (type) {
    case ScalarType::UInt8: return IOComponent::UCHAR;
    case ScalarType::Int8: return IOComponent::CHAR;
    case ScalarType::UInt16: return IOComponent::USHORT;
    case ScalarType::Int16: return IOComponent::SHORT;
    case ScalarType::UInt32: return IOComponent::UINT;
    case ScalarType::Int32: return IOComponent::INT;
    case ScalarType::Float32: return IOComponent::FLOAT;
    case ScalarType::Float64: return IOComponent::DOUBLE;
  }
  return IOComponent::UNKNOWNCOMPONENTTYPE;
}

// Geometry as the ImageIO read it; a 2-D image becomes one slice of unit thickness.
ImageGeometry geometry_of(const itk::ImageIOBase& io, const std::string& source) {
  const unsigned dims = io.GetNumberOfDimensions();
  if (dims < 2 || dims > 3)
    throw Error(ErrorCode::BadData, source + ": image has " + std::to_string(dims) + " dimensions; only 2-D and 3-D images are supported");
  if (io.GetNumberOfComponents() != 1)
    throw Error(ErrorCode::BadData, source + ": image has " + std::to_string(io.GetNumberOfComponents()) +
                                        " components per voxel; only scalar images are supported");
  ImageGeometry g;
  g.size = {1, 1, 1};
  for (unsigned a = 0; a < dims; ++a) {
    g.size[a] = static_cast<std::int64_t>(io.GetDimensions(a));
    g.spacing_mm[static_cast<int>(a)] = io.GetSpacing(a);
    g.origin_mm[static_cast<int>(a)] = io.GetOrigin(a);
    const std::vector<double> column = io.GetDirection(a);
    for (unsigned r = 0; r < 3; ++r) g.direction.m[r][a] = r < column.size() ? column[r] : 0.0;
  }
  return g;
}


// ITK's MetaImage reader only prints a warning when the data is shorter than the header says, and
// niftilib silently replaces NaN voxels by 0 and tolerates short files. These pre-checks read what the file
// itself stores so that such files are refused instead of meshed.

// MetaImage: the data of ElementDataFile = LOCAL starts after that line; compare what is stored with what
// the header announces (CompressedDataSize for compressed data).
void check_metaimage_payload(const fs::path& path, std::uint64_t needed_bytes) {
  const std::string source = path.string();
  std::ifstream in(path, std::ios::binary);
  std::map<std::string, std::string> fields;
  std::string line;
  std::uint64_t data_offset = 0;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    const auto trim = [](std::string t) {
      const auto a = t.find_first_not_of(" \t\r"), b = t.find_last_not_of(" \t\r");
      return a == std::string::npos ? std::string() : t.substr(a, b - a + 1);
    };
    const std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
    fields[key] = value;
    if (key == "ElementDataFile") {
      data_offset = static_cast<std::uint64_t>(in.tellg());
      break;
    }
  }
  const auto file = fields.find("ElementDataFile");
  if (file == fields.end()) return;  // ITK's header parser reports this one
  fs::path data = path;
  std::uint64_t offset = data_offset;
  if (file->second != "LOCAL") {
    if (file->second.find_first_of("%* ") != std::string::npos || file->second == "LIST") return;  // slice lists
    data = path.parent_path() / file->second;
    offset = 0;
    if (fields.count("HeaderSize")) offset = std::stoull(fields["HeaderSize"]);
  }
  std::error_code ec;
  const std::uint64_t size = fs::file_size(data, ec);
  if (ec) throw Error(ErrorCode::NoInput, source + ": data file " + data.string() + " is missing");
  const bool compressed = fields.count("CompressedData") && (fields["CompressedData"] == "True" || fields["CompressedData"] == "true");
  std::uint64_t expected = needed_bytes;
  if (compressed) {
    if (!fields.count("CompressedDataSize")) return;
    expected = std::stoull(fields["CompressedDataSize"]);
  }
  const std::uint64_t stored = size > offset ? size - offset : 0;
  if (stored < expected)
    throw Error(ErrorCode::BadData, source + ": truncated file: the header announces " + std::to_string(expected) + (compressed ? " compressed" : "") +
                                        " bytes of voxels, the file holds " + std::to_string(stored));
}

// NRRD fields that teem and ITK take in silence or mangle: sizes that are not positive integers (-20 gave
// "axis 1 size is zero!", 2^63 - 1 and 23-digit sizes wrapped past the memory guard), a NaN spacing on an
// axis (read as 1 mm), a byte skip below -1 (-1 means "the data ends the file"; -5 shifted the voxels).
void check_nrrd_field(const fs::path& path, int number, const std::string& line) {
  const auto colon = line.find(':');
  if (colon == std::string::npos) return;
  const std::string key = line.substr(0, colon);
  std::istringstream values(line.substr(colon + 1));
  const auto refuse = [&](const std::string& token, const std::string& why) {
    throw Error(ErrorCode::BadData, path.string() + ": NRRD header line " + std::to_string(number) + " (\"" + key + "\"): " + token + " " + why);
  };
  int axis = 0;
  for (std::string token; values >> token;) {
    ++axis;
    if (key == "sizes") {
      const bool digits = !token.empty() && token.size() <= 10 && std::all_of(token.begin(), token.end(), [](char d) { return d >= '0' && d <= '9'; });
      if (!digits || std::stoll(token) < 1 || std::stoll(token) > std::numeric_limits<std::int32_t>::max())
        refuse(token, "is not a size (1 to 2147483647 voxels along axis " + std::to_string(axis) + ")");
    } else if (key == "spacings") {
      char* end = nullptr;
      const double v = std::strtod(token.c_str(), &end);
      if (*end != '\0' || !std::isfinite(v)) refuse(token, "is not a spacing: axis " + std::to_string(axis) + " has no finite voxel spacing");
    } else if (key == "byte skip" || key == "byteskip") {
      char* end = nullptr;
      const long long v = std::strtoll(token.c_str(), &end, 10);
      if (*end != '\0' || v < -1) refuse(token, "is not a byte skip (-1: the data ends the file, else 0 or more bytes)");
    }
  }
}

// NRRD: teem formats its parse errors into fixed buffers of about a kilobyte, so a header field line of
// about 950 characters or more ("type:", "kinds:", "units:", "data file:", ... measured) aborted the
// process ("buffer overflow detected"). No valid field needs half that (space directions at full double
// precision: about 250); key/value pairs (":=") and comments are stored whole and are not limited. Read
// before ITK sees the file, without reading a runaway line whole.
void check_nrrd_header(const fs::path& path) {
  constexpr std::size_t kMaxFieldLine = 512;
  constexpr std::size_t kMaxHeaderBytes = 1 << 20;
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::size_t read = 0;
  for (int number = 1; in && read < kMaxHeaderBytes; ++number) {
    line.clear();
    char c;
    while (in.get(c) && c != '\n' && line.size() <= kMaxFieldLine) line.push_back(c);
    read += line.size() + 1;
    if (number == 1) {
      if (line.compare(0, 4, "NRRD") != 0) return;  // not NRRD: ITK says so
      continue;
    }
    if (line.empty() || line == "\r") return;  // the end of the header
    if (line.size() <= kMaxFieldLine || line[0] == '#' || line.find(":=") != std::string::npos) {
      if (line.size() > kMaxFieldLine)
        while (in.get(c) && c != '\n') ++read;  // the rest of a long comment or key/value line
      else if (line[0] != '#' && line.find(":=") == std::string::npos)
        check_nrrd_field(path, number, line);
      continue;
    }
    const std::string field = line.substr(0, std::min<std::size_t>(line.find(':'), 40));
    throw Error(ErrorCode::BadData, path.string() + ": NRRD header line " + std::to_string(number) + " (\"" + field + "\") is longer than " +
                                        std::to_string(kMaxFieldLine) + " characters: not a valid field");
  }
}

// A file read through zlib (plain or gzip-compressed), closed when the handle goes.
using GzInput = std::unique_ptr<std::remove_pointer_t<gzFile>, int (*)(gzFile)>;
GzInput open_gz(const std::string& source) {
  gzFile in = gzopen(source.c_str(), "rb");
  if (!in) throw Error(ErrorCode::NoInput, source + ": cannot open file");
  return GzInput(in, gzclose);
}

// The NIfTI-1 or -2 header fields volmesh checks, in the host's byte order.
struct NiftiHeader {
  int version = 1;       // 1 (348-byte header) or 2 (540)
  bool swap = false;     // stored in the other byte order
  std::string magic;     // "n+1", "ni1", "n+2", "ni2", or what the file has there
  std::int64_t dims = 0;                // dim[0]
  std::array<double, 8> pixdim{};       // pixdim[0..7]
  int datatype = 0, bitpix = 0;
  std::uint64_t vox_offset = 0;
  int qform_code = 0, sform_code = 0;
  std::array<double, 6> quaternion{};   // quatern_b, c, d, qoffset_x, y, z
  std::array<double, 12> srow{};        // srow_x, srow_y, srow_z
};

NiftiHeader read_nifti_header(const fs::path& path) {
  const std::string source = path.string();
  const GzInput file = open_gz(source);
  gzFile in = file.get();
  unsigned char header[540];
  if (gzread(in, header, 348) != 348) throw Error(ErrorCode::BadData, source + ": truncated NIfTI header");
  NiftiHeader h;
  std::int32_t sizeof_hdr;
  std::memcpy(&sizeof_hdr, header, 4);
  h.swap = sizeof_hdr != 348 && sizeof_hdr != 540;
  if (h.swap) sizeof_hdr = static_cast<std::int32_t>(__builtin_bswap32(static_cast<std::uint32_t>(sizeof_hdr)));
  if (sizeof_hdr != 348 && sizeof_hdr != 540)
    throw Error(ErrorCode::BadData, source + ": not a NIfTI file (header size field is " + std::to_string(sizeof_hdr) + ")");
  h.version = sizeof_hdr == 348 ? 1 : 2;
  if (h.version == 2 && gzread(in, header + 348, 540 - 348) != 540 - 348) throw Error(ErrorCode::BadData, source + ": truncated NIfTI-2 header");
  const auto bytes = [&](std::size_t at, std::size_t n) {
    std::uint64_t v = 0;
    unsigned char b[8];
    std::memcpy(b, header + at, n);
    if (h.swap) std::reverse(b, b + n);
    std::memcpy(&v, b, n);
    return v;
  };
  const auto int16 = [&](std::size_t at) { return static_cast<std::int16_t>(bytes(at, 2)); };
  const auto real = [&](std::size_t at, std::size_t n) {
    const std::uint64_t v = bytes(at, n);
    if (n == 8) {
      double d;
      std::memcpy(&d, &v, 8);
      return d;
    }
    const std::uint32_t v32 = static_cast<std::uint32_t>(v);
    float f;
    std::memcpy(&f, &v32, 4);
    return static_cast<double>(f);
  };
  if (h.version == 1) {
    h.magic = std::string(reinterpret_cast<const char*>(header + 344), strnlen(reinterpret_cast<const char*>(header + 344), 4));
    h.dims = int16(40);
    h.datatype = int16(70);
    h.bitpix = int16(72);
    for (int i = 0; i < 8; ++i) h.pixdim[i] = real(76 + 4 * i, 4);
    const double offset = real(108, 4);
    h.vox_offset = std::isfinite(offset) && offset > 0 ? static_cast<std::uint64_t>(offset) : 0;
    h.qform_code = int16(252);
    h.sform_code = int16(254);
    for (int i = 0; i < 6; ++i) h.quaternion[i] = real(256 + 4 * i, 4);
    for (int i = 0; i < 12; ++i) h.srow[i] = real(280 + 4 * i, 4);
  } else {
    h.magic = std::string(reinterpret_cast<const char*>(header + 4), strnlen(reinterpret_cast<const char*>(header + 4), 4));
    h.datatype = int16(12);
    h.bitpix = int16(14);
    h.dims = static_cast<std::int64_t>(bytes(16, 8));
    for (int i = 0; i < 8; ++i) h.pixdim[i] = real(104 + 8 * i, 8);
    h.vox_offset = bytes(168, 8);
    h.qform_code = static_cast<std::int32_t>(bytes(344, 4));
    h.sform_code = static_cast<std::int32_t>(bytes(348, 4));
    for (int i = 0; i < 6; ++i) h.quaternion[i] = real(352 + 8 * i, 8);
    for (int i = 0; i < 12; ++i) h.srow[i] = real(400 + 8 * i, 8);
  }
  return h;
}

// What ITK and niftilib would accept in silence or abort on: a .nii without NIfTI's magic (read as
// Analyze 7.5, whose orientation is undefined), a bit depth that disagrees with the voxel type (3/4 of the
// buffer left unread for float32 with bitpix 8), a voxel spacing of 0 or NaN (silently 1 mm), and a
// non-finite orientation (sform NaN: vnl aborts the process).
void check_nifti_header(const fs::path& path, const NiftiHeader& h) {
  const std::string source = path.string();
  if (h.magic != (h.version == 1 ? "n+1" : "n+2") && h.magic != (h.version == 1 ? "ni1" : "ni2"))
    throw Error(ErrorCode::BadData, source + ": not a NIfTI file (no NIfTI-" + std::to_string(h.version) + " magic in the header)");
  static const std::map<int, std::pair<int, const char*>> kBits = {
      {2, {8, "uint8"}},     {4, {16, "int16"}},    {8, {32, "int32"}},     {16, {32, "float32"}},  {64, {64, "float64"}},
      {256, {8, "int8"}},    {512, {16, "uint16"}}, {768, {32, "uint32"}},  {1024, {64, "int64"}}, {1280, {64, "uint64"}}};
  const auto bits = kBits.find(h.datatype);
  if (bits != kBits.end() && bits->second.first != h.bitpix)
    throw Error(ErrorCode::BadData, source + ": NIfTI datatype " + std::to_string(h.datatype) + " (" + bits->second.second + ") has " +
                                        std::to_string(bits->second.first) + " bits per voxel, the header says bitpix " + std::to_string(h.bitpix));
  for (std::int64_t a = 1; a <= std::min<std::int64_t>(h.dims, 3); ++a)
    if (!(std::isfinite(h.pixdim[a]) && h.pixdim[a] > 0))
      throw Error(ErrorCode::BadData, source + ": voxel spacing (pixdim 1-3) " + to_string(Vec3{h.pixdim[1], h.pixdim[2], h.pixdim[3]}) +
                                          " mm: each must be finite and > 0");
  if (h.qform_code > 0)
    for (const double q : h.quaternion)
      if (!std::isfinite(q)) throw Error(ErrorCode::BadData, source + ": the qform orientation has a non-finite value (NaN or infinite)");
  if (h.sform_code > 0)
    for (const double v : h.srow)
      if (!std::isfinite(v)) throw Error(ErrorCode::BadData, source + ": the sform orientation (srow_x, srow_y, srow_z) has a non-finite value (NaN or infinite)");
}

// NIfTI-1 and -2 (.nii, .nii.gz): the stored voxel bytes must all be there, and floating-point voxels finite.
void check_nifti_payload(const fs::path& path, const NiftiHeader& h, std::uint64_t voxel_count) {
  const std::string source = path.string();
  if (h.vox_offset == 0) return;  // a .hdr/.img pair: the data is in another file
  const GzInput file = open_gz(source);
  gzFile in = file.get();
  std::vector<unsigned char> chunk(1 << 20);
  for (std::uint64_t skip = h.vox_offset; skip > 0;) {
    const unsigned n = static_cast<unsigned>(std::min<std::uint64_t>(skip, chunk.size()));
    if (gzread(in, chunk.data(), n) != static_cast<int>(n)) throw Error(ErrorCode::BadData, source + ": truncated file: ends inside the NIfTI header extensions");
    skip -= n;
  }
  const std::uint64_t width = static_cast<std::uint64_t>(h.bitpix) / 8, needed = voxel_count * width;
  const bool is_float32 = h.datatype == 16, is_float64 = h.datatype == 64;
  std::uint64_t got = 0, non_finite = 0;
  chunk.resize((1 << 20) / width * width);
  while (got < needed) {
    const unsigned n = static_cast<unsigned>(std::min<std::uint64_t>(needed - got, chunk.size()));
    const int r = gzread(in, chunk.data(), n);
    if (r <= 0) break;
    if (is_float32 || is_float64)
      for (int at = 0; at + static_cast<int>(width) <= r; at += static_cast<int>(width)) {
        unsigned char b[8];
        std::memcpy(b, chunk.data() + at, width);
        if (h.swap) std::reverse(b, b + width);
        double v;
        if (is_float32) {
          float f;
          std::memcpy(&f, b, 4);
          v = f;
        } else {
          std::memcpy(&v, b, 8);
        }
        non_finite += !std::isfinite(v);
      }
    got += static_cast<std::uint64_t>(r);
  }
  if (got < needed)
    throw Error(ErrorCode::BadData, source + ": truncated file: the header announces " + std::to_string(needed) +
                                        " bytes of voxels, the file holds " + std::to_string(got));
  if (non_finite)
    throw Error(ErrorCode::BadData, source + ": " + std::to_string(non_finite) + " voxels are NaN or infinite");
}

}  // namespace

Volume read_itk(const fs::path& path, const ReadOptions& options) {
  const std::string source = path.string();
  itk::ImageIOBase::Pointer io = make_io(image_format(path));
  if (!io->CanReadFile(source.c_str()))
    throw Error(ErrorCode::BadData, source + ": not a readable " + std::string(format_name(image_format(path))) + " file");
  io->SetFileName(source);
  const ImageFormat format = image_format(path);
  if (format == ImageFormat::Nrrd) check_nrrd_header(path);
  std::optional<NiftiHeader> nifti;
  if (format == ImageFormat::Nifti) {
    nifti = read_nifti_header(path);
    check_nifti_header(path, *nifti);
  }
  try {
    io->ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    throw Error(ErrorCode::BadData, source + ": cannot read header: " + itk_message(e));
  }
  const ImageGeometry geometry = geometry_of(*io, source);
  const ScalarType type = from_itk(io->GetComponentType(), source);
  geometry.validate(source);
  check_allocation(geometry, type, options.max_bytes, source);

  if (format == ImageFormat::MetaImage)
    check_metaimage_payload(path, static_cast<std::uint64_t>(geometry.voxel_count()) * byte_size(type));
  if (nifti) check_nifti_payload(path, *nifti, static_cast<std::uint64_t>(geometry.voxel_count()));

  Volume volume(geometry, type);
  const unsigned dims = io->GetNumberOfDimensions();
  itk::ImageIORegion region(dims);
  for (unsigned a = 0; a < dims; ++a) {
    region.SetIndex(a, 0);
    region.SetSize(a, static_cast<itk::SizeValueType>(geometry.size[a]));
  }
  io->SetIORegion(region);
  try {
    io->Read(volume.data());
  } catch (const itk::ExceptionObject& e) {
    throw Error(ErrorCode::BadData, source + ": cannot read voxels (truncated or corrupt file?): " + itk_message(e));
  }
  volmesh::check_finite(volume, source);
  return volume;
}

namespace {

// Points the process's stderr (descriptor 2) at /dev/null while it lives: niftilib and MetaIO print their
// write failures there (and then report success), and library code does not print.
class QuietStderr {
 public:
  QuietStderr() {
    std::fflush(stderr);
    saved_ = ::dup(STDERR_FILENO);
    const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    if (saved_ >= 0 && null >= 0) ::dup2(null, STDERR_FILENO);
    if (null >= 0) ::close(null);
  }
  ~QuietStderr() {
    std::fflush(stderr);
    if (saved_ < 0) return;
    ::dup2(saved_, STDERR_FILENO);
    ::close(saved_);
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  int saved_ = -1;
};

// ITK's NIfTI and MetaImage writers do not report a failed write (a full disk, a file size limit): they
// leave a short file. The file is read back through the same ImageIO (without the reader's checks of what
// it holds: writing a NaN is allowed) and must hold the same voxels.
void check_written(const Volume& volume, const fs::path& written, const std::string& target) {
  const std::string failed = target + ": write failed (disk full?): ";
  const auto& size = volume.geometry().size;
  std::vector<unsigned char> back(static_cast<std::size_t>(volume.voxel_count()) * byte_size(volume.type()));
  bool same_layout = false;
  try {
    const QuietStderr quiet;
    itk::ImageIOBase::Pointer io = make_io(image_format(written));
    io->SetFileName(written.string());
    io->ReadImageInformation();
    const unsigned dims = io->GetNumberOfDimensions();
    same_layout = io->GetComponentType() == to_itk(volume.type()) && io->GetNumberOfComponents() == 1 && dims <= 3;
    itk::ImageIORegion region(dims);
    for (unsigned a = 0; a < 3; ++a) {
      const auto along = static_cast<itk::SizeValueType>(size[a]);
      if (a < dims) {
        same_layout = same_layout && io->GetDimensions(a) == along;
        region.SetIndex(a, 0);
        region.SetSize(a, along);
      } else {
        same_layout = same_layout && along == 1;
      }
    }
    if (!same_layout) throw Error(ErrorCode::CannotCreateOutput, failed + "the written file reads back with another size or type");
    io->SetIORegion(region);
    io->Read(back.data());
  } catch (const itk::ExceptionObject&) {
    throw Error(ErrorCode::CannotCreateOutput, failed + "the written file does not read back");
  }
  if (std::memcmp(back.data(), volume.data(), back.size()) == 0) return;
  // niftilib reads NaN and infinities as 0, so those alone may differ.
  bool same = true;
  volume.visit([&](const auto& voxels) {
    using T = typename std::decay_t<decltype(voxels)>::value_type;
    std::vector<T> read(voxels.size());
    std::memcpy(read.data(), back.data(), back.size());
    for (std::size_t n = 0; n < voxels.size() && same; ++n)
      if constexpr (std::is_floating_point_v<T>)
        same = std::isfinite(voxels[n]) ? read[n] == voxels[n] : (!std::isfinite(read[n]) || read[n] == 0);
      else
        same = read[n] == voxels[n];
  });
  if (!same) throw Error(ErrorCode::CannotCreateOutput, failed + "the written file reads back with other voxels");
}

}  // namespace

void write_itk(const Volume& volume, const fs::path& path) {
  const std::string target = path.string();
  const ImageGeometry& g = volume.geometry();
  itk::ImageIOBase::Pointer io = make_io(image_format(path));
  AtomicOutput out(path);
  io->SetNumberOfDimensions(3);
  for (unsigned a = 0; a < 3; ++a) {
    io->SetDimensions(a, static_cast<itk::SizeValueType>(g.size[a]));
    io->SetSpacing(a, g.spacing_mm[static_cast<int>(a)]);
    io->SetOrigin(a, g.origin_mm[static_cast<int>(a)]);
    io->SetDirection(a, std::vector<double>{g.direction.m[0][a], g.direction.m[1][a], g.direction.m[2][a]});
  }
  io->SetPixelType(itk::IOPixelEnum::SCALAR);
  io->SetNumberOfComponents(1);
  io->SetComponentType(to_itk(volume.type()));
  io->SetUseCompression(true);
  io->SetFileName(out.temporary().string());
  itk::ImageIORegion region(3);
  for (unsigned a = 0; a < 3; ++a) {
    region.SetIndex(a, 0);
    region.SetSize(a, static_cast<itk::SizeValueType>(g.size[a]));
  }
  io->SetIORegion(region);
  try {
    const QuietStderr quiet;
    io->Write(volume.data());
  } catch (const itk::ExceptionObject& e) {
    throw Error(ErrorCode::CannotCreateOutput, target + ": cannot write: " + itk_message(e));
  }
  check_written(volume, out.temporary(), target);
  out.commit();
}

// ---------------------------------------------------------------------------------------------------- DICOM

namespace {

const gdcm::Tag kSeriesUid(0x0020, 0x000e), kDescription(0x0008, 0x103e), kModality(0x0008, 0x0060),
    kRows(0x0028, 0x0010), kColumns(0x0028, 0x0011);

std::string trimmed(std::string s) {
  // DICOM pads values to even length with spaces or NUL.
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  const auto first = s.find_first_not_of(' ');
  return first == std::string::npos ? std::string() : s.substr(first);
}

struct ScannedFolder {
  gdcm::Scanner scanner;
  std::map<std::string, std::vector<std::string>> files_by_uid;  // only files that carry a series UID
};

void scan_folder(const fs::path& folder, ScannedFolder& scanned) {
  const std::string source = folder.string();
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw Error(ErrorCode::NoInput, source + ": no such folder");
  gdcm::Directory directory;
  directory.Load(source, false);
  for (const gdcm::Tag& tag : {kSeriesUid, kDescription, kModality, kRows, kColumns}) scanned.scanner.AddTag(tag);
  if (!scanned.scanner.Scan(directory.GetFilenames()))
    throw Error(ErrorCode::BadData, source + ": cannot scan the folder for DICOM files");
  for (const std::string& file : directory.GetFilenames()) {
    if (!scanned.scanner.IsKey(file.c_str())) continue;
    const char* uid = scanned.scanner.GetValue(file.c_str(), kSeriesUid);
    if (uid) scanned.files_by_uid[trimmed(uid)].push_back(file);
  }
  if (scanned.files_by_uid.empty())
    throw Error(ErrorCode::BadData, source + ": folder holds no DICOM image file with a SeriesInstanceUID");
}

std::string tag_value(const gdcm::Scanner& scanner, const std::string& file, const gdcm::Tag& tag) {
  const char* value = scanner.GetValue(file.c_str(), tag);
  return value ? trimmed(value) : std::string();
}

std::vector<DicomSeriesInfo> series_of(const ScannedFolder& scanned) {
  std::vector<DicomSeriesInfo> series;
  for (const auto& [uid, files] : scanned.files_by_uid) {
    DicomSeriesInfo info;
    info.uid = uid;
    info.description = tag_value(scanned.scanner, files.front(), kDescription);
    info.modality = tag_value(scanned.scanner, files.front(), kModality);
    info.slice_count = static_cast<int>(files.size());
    series.push_back(info);
  }
  return series;
}

std::string series_list(const std::vector<DicomSeriesInfo>& series) {
  std::ostringstream s;
  for (std::size_t i = 0; i < series.size(); ++i) {
    if (i) s << "; ";
    s << series[i].uid << " (" << series[i].modality << ", \"" << series[i].description << "\", "
      << series[i].slice_count << " slices)";
  }
  return s.str();
}

template <class T>
Volume read_series_as(const std::vector<std::string>& files, const std::string& source, const ReadOptions& options,
                      ScalarType type) {
  using Image = itk::Image<T, 3>;
  auto reader = itk::ImageSeriesReader<Image>::New();
  auto io = itk::GDCMImageIO::New();
  reader->SetImageIO(io);
  reader->SetFileNames(files);
  try {
    reader->UpdateOutputInformation();
  } catch (const itk::ExceptionObject& e) {
    throw Error(ErrorCode::BadData, source + ": cannot read DICOM series: " + itk_message(e));
  }
  const Image* info = reader->GetOutput();
  ImageGeometry g;
  const auto size = info->GetLargestPossibleRegion().GetSize();
  for (unsigned a = 0; a < 3; ++a) {
    g.size[a] = static_cast<std::int64_t>(size[a]);
    g.spacing_mm[static_cast<int>(a)] = info->GetSpacing()[a];
    g.origin_mm[static_cast<int>(a)] = info->GetOrigin()[a];
    for (unsigned r = 0; r < 3; ++r) g.direction.m[r][a] = info->GetDirection()[r][a];
  }
  g.validate(source);
  check_allocation(g, type, options.max_bytes, source);
  try {
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    throw Error(ErrorCode::BadData, source + ": cannot read DICOM series: " + itk_message(e));
  }
  const T* pixels = reader->GetOutput()->GetBufferPointer();
  return Volume(g, std::vector<T>(pixels, pixels + g.voxel_count()));
}

}  // namespace

Volume read_dicom_series(const fs::path& folder, const ReadOptions& options) {
  const std::string source = folder.string();
  ScannedFolder scanned;
  scan_folder(folder, scanned);
  const std::vector<DicomSeriesInfo> series = series_of(scanned);
  std::string uid = options.dicom_series_uid;
  if (uid.empty()) {
    if (series.size() > 1)
      throw Error(ErrorCode::InvalidArgument, source + ": folder holds " + std::to_string(series.size()) +
                                                  " DICOM series, choose one with --series UID: " + series_list(series));
    uid = series.front().uid;
  } else if (!scanned.files_by_uid.count(uid)) {
    throw Error(ErrorCode::InvalidArgument, source + ": no DICOM series with UID " + uid + " in folder; it holds " + series_list(series));
  }

  // Every slice must have the same size, or the volume has no grid. Checked here to name the culprit.
  const std::vector<std::string>& unsorted = scanned.files_by_uid.at(uid);
  const std::string rows0 = tag_value(scanned.scanner, unsorted.front(), kRows);
  const std::string cols0 = tag_value(scanned.scanner, unsorted.front(), kColumns);
  for (const std::string& file : unsorted) {
    const std::string rows = tag_value(scanned.scanner, file, kRows), cols = tag_value(scanned.scanner, file, kColumns);
    if (rows != rows0 || cols != cols0)
      throw Error(ErrorCode::BadData, source + ": slices of different sizes in series " + uid + ": " + unsorted.front() +
                                          " is " + cols0 + "x" + rows0 + ", " + file + " is " + cols + "x" + rows);
  }

  // ITK sorts the slices along the normal of their orientation by ImagePositionPatient.
  auto names = itk::GDCMSeriesFileNames::New();
  names->SetUseSeriesDetails(false);
  names->SetDirectory(source);
  std::vector<std::string> files;
  try {
    files = names->GetFileNames(uid);
  } catch (const itk::ExceptionObject& e) {
    throw Error(ErrorCode::BadData, source + ": cannot sort DICOM series " + uid + ": " + itk_message(e));
  }
  if (files.size() != unsorted.size())
    throw Error(ErrorCode::BadData, source + ": series " + uid + " has " + std::to_string(unsorted.size()) +
                                        " files but only " + std::to_string(files.size()) + " could be ordered into a volume");

  // The pixel type after rescale (slope/intercept): CT comes out in Hounsfield units.
  auto probe = itk::GDCMImageIO::New();
  probe->SetFileName(files.front());
  try {
    probe->ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    throw Error(ErrorCode::BadData, files.front() + ": cannot read DICOM header: " + itk_message(e));
  }
  if (probe->GetNumberOfComponents() != 1)
    throw Error(ErrorCode::BadData, source + ": DICOM series " + uid + " is not grey-level (" +
                                        std::to_string(probe->GetNumberOfComponents()) + " components per pixel)");
  const ScalarType type = from_itk(probe->GetComponentType(), source);
  switch (type) {
    case ScalarType::UInt8: return read_series_as<std::uint8_t>(files, source, options, type);
    case ScalarType::Int8: return read_series_as<std::int8_t>(files, source, options, type);
    case ScalarType::UInt16: return read_series_as<std::uint16_t>(files, source, options, type);
    case ScalarType::Int16: return read_series_as<std::int16_t>(files, source, options, type);
    case ScalarType::UInt32: return read_series_as<std::uint32_t>(files, source, options, type);
    case ScalarType::Int32: return read_series_as<std::int32_t>(files, source, options, type);
    case ScalarType::Float32: return read_series_as<float>(files, source, options, type);
    case ScalarType::Float64: return read_series_as<double>(files, source, options, type);
  }
  throw Error(ErrorCode::Internal, source + ": unhandled DICOM pixel type");
}

namespace {

std::string ds(double value) {
  // DICOM decimal strings hold at most 16 characters.
  std::ostringstream s;
  s.imbue(std::locale::classic());
  for (int precision = 15; precision > 0; --precision) {
    s.str("");
    s.precision(precision);
    s << value;
    if (s.str().size() <= 16) break;
  }
  return s.str();
}

template <class T>
void write_series_as(const Volume& volume, const std::vector<T>& voxels, const fs::path& folder,
                     const DicomWriteOptions& options) {
  using Slice = itk::Image<T, 3>;
  const ImageGeometry& g = volume.geometry();
  gdcm::UIDGenerator uids;
  const std::string study = options.study_uid.empty() ? uids.Generate() : options.study_uid;
  const std::string series = options.series_uid.empty() ? uids.Generate() : options.series_uid;
  const std::string frame = uids.Generate();
  const Vec3 row = g.direction.column(0), column = g.direction.column(1);
  std::ostringstream orientation;
  orientation << ds(row.x) << '\\' << ds(row.y) << '\\' << ds(row.z) << '\\' << ds(column.x) << '\\' << ds(column.y)
              << '\\' << ds(column.z);
  const std::size_t slice_voxels = static_cast<std::size_t>(g.size[0] * g.size[1]);

  for (std::int64_t k = 0; k < g.size[2]; ++k) {
    // Each slice is a one-voxel-thick 3-D image, so GDCM writes its position, orientation and spacing from
    // the image geometry itself.
    auto slice = Slice::New();
    typename Slice::RegionType region;
    region.SetSize({static_cast<itk::SizeValueType>(g.size[0]), static_cast<itk::SizeValueType>(g.size[1]), 1});
    slice->SetRegions(region);
    const Vec3 origin = g.index_to_world({0, 0, static_cast<double>(k)});
    typename Slice::PointType o;
    typename Slice::SpacingType sp;
    typename Slice::DirectionType d;
    for (unsigned a = 0; a < 3; ++a) {
      o[a] = origin[static_cast<int>(a)];
      sp[a] = g.spacing_mm[static_cast<int>(a)];
      for (unsigned r = 0; r < 3; ++r) d[r][a] = g.direction.m[r][a];
    }
    slice->SetOrigin(o);
    slice->SetSpacing(sp);
    slice->SetDirection(d);
    slice->Allocate();
    std::copy_n(voxels.data() + static_cast<std::size_t>(k) * slice_voxels, slice_voxels, slice->GetBufferPointer());

    itk::MetaDataDictionary& dict = slice->GetMetaDataDictionary();
    const auto set = [&dict](const char* tag, const std::string& value) { itk::EncapsulateMetaData<std::string>(dict, tag, value); };
    set("0008|0060", options.modality);
    set("0008|103e", options.series_description);
    set("0020|000d", study);
    set("0020|000e", series);
    set("0020|0052", frame);
    set("0008|0018", uids.Generate());
    set("0020|0013", std::to_string(k + 1));
    set("0020|0037", orientation.str());
    set("0018|0050", ds(g.spacing_mm.z));
    if (options.modality == "CT") {
      // GDCM applies the inverse rescale when writing, so the voxels given here are Hounsfield units.
      set("0028|1052", ds(options.rescale_intercept));
      set("0028|1053", "1");
    }
    auto io = itk::GDCMImageIO::New();
    io->KeepOriginalUIDOn();
    auto writer = itk::ImageFileWriter<Slice>::New();
    writer->SetImageIO(io);
    writer->SetInput(slice);
    const fs::path file = folder / ("slice" + std::to_string(100000 + k).substr(1) + ".dcm");
    writer->SetFileName(file.string());
    try {
      // GDCM warns on stderr, for every slice, that the photometric interpretation it is about to write is
      // not set yet; the file gets MONOCHROME2. Library code does not print, so that warning is silenced.
      struct QuietGdcm {
        bool was = gdcm::Trace::GetWarningFlag();
        QuietGdcm() { gdcm::Trace::WarningOff(); }
        ~QuietGdcm() { gdcm::Trace::SetWarning(was); }
      } quiet;
      writer->Update();
    } catch (const itk::ExceptionObject& e) {
      throw Error(ErrorCode::CannotCreateOutput, file.string() + ": cannot write DICOM slice: " + itk_message(e));
    }
  }
}

}  // namespace

}  // namespace volmesh::detail

namespace volmesh {

std::vector<DicomSeriesInfo> list_dicom_series(const std::filesystem::path& folder) {
  detail::ScannedFolder scanned;
  detail::scan_folder(folder, scanned);
  return detail::series_of(scanned);
}

void write_dicom_series(const Volume& volume, const std::filesystem::path& folder, const DicomWriteOptions& options) {
  const std::string target = folder.string();
  std::error_code ec;
  if (std::filesystem::exists(folder, ec))
    throw Error(ErrorCode::CannotCreateOutput, target + ": already exists; DICOM series are written into a new folder");
  volume.geometry().validate(target);
  if (volume.geometry().direction.determinant() < 0)
    throw Error(ErrorCode::InvalidArgument, target + ": direction matrix is a reflection; DICOM can only store right-handed volumes");
  AtomicOutput out(folder);
  std::filesystem::create_directory(out.temporary(), ec);
  if (ec) throw Error(ErrorCode::CannotCreateOutput, target + ": cannot create folder: " + ec.message());
  if (const auto* v = std::get_if<std::vector<std::int16_t>>(&volume.storage()))
    detail::write_series_as(volume, *v, out.temporary(), options);
  else if (const auto* u = std::get_if<std::vector<std::uint16_t>>(&volume.storage()))
    detail::write_series_as(volume, *u, out.temporary(), options);
  else
    throw Error(ErrorCode::InvalidArgument, target + ": DICOM series are written from int16 or uint16 voxels, not " +
                                                std::string(to_string(volume.type())));
  out.commit();
}

}  // namespace volmesh
