// The ITK back end of the image readers and writers: NRRD, NIfTI, MetaImage and DICOM series.
// ITK types stay in this file; ITK and GDCM exceptions are translated to volmesh::Error here, in one line
// that starts with the path.
#include <gdcmDirectory.h>
#include <gdcmImageReader.h>
#include <gdcmReader.h>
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
#include <itkByteSwapper.h>
#include <itkNrrdImageIO.h>

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <type_traits>
#include <variant>

#include "child_process.hpp"
#include "dicom_file.hpp"
#include "dicom_geometry.hpp"
#include "io_detail.hpp"
#include "itk_message.hpp"
#include "volmesh/core/atomic_file.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/core/input_file.hpp"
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

// A header line read without reading a runaway line whole (LOCAL data follows the header, and a file with
// no line break would be one line of gigabytes). False at the end of the file.
bool read_header_line(std::istream& in, std::size_t max_chars, std::string& line, std::uint64_t& read) {
  line.clear();
  char c;
  bool any = false;
  while (in.get(c)) {
    any = true;
    ++read;
    if (c == '\n') break;
    line.push_back(c);
    if (line.size() > max_chars) break;
  }
  return any;
}

std::string trimmed_field(const std::string& text) {
  const auto a = text.find_first_not_of(" \t\r"), b = text.find_last_not_of(" \t\r");
  return a == std::string::npos ? std::string() : text.substr(a, b - a + 1);
}

// A data file a header names: relative to the header's folder; missing, a FIFO or a device is NoInput, naming it (MetaIO
// printed "cannot open slice" and left the slice zero; teem's "couldn't open" was exit 65, as for a
// damaged file).
fs::path existing_data_file(const fs::path& header, const std::string& name) {
  const fs::path file = fs::path(name).is_absolute() ? fs::path(name) : header.parent_path() / name;
  // A FIFO or a device is named as such (check_input_file), not called missing.
  check_input_file(file);
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw Error(ErrorCode::NoInput, header.string() + ": data file " + file.string() + " is missing");
  return file;
}

// More data files than any image has slices: a header naming more is refused before they are looked for.
constexpr long long kMaxDataFiles = 1 << 20;

// Both MetaIO and teem hand a file name pattern of the header to sprintf: it must hold one integer
// conversion and nothing else sprintf would read.
bool is_file_pattern(const std::string& pattern) {
  static const std::regex one_integer(R"(^([^%]|%%)*%0?[0-9]{0,3}[diu]([^%]|%%)*$)");
  return std::regex_match(pattern, one_integer);
}

std::string pattern_name(const std::string& pattern, long long number) {
  char name[4096];
  std::snprintf(name, sizeof name, pattern.c_str(), static_cast<int>(number));  // NOLINT: checked by is_file_pattern
  return name;
}

// MetaImage (.mha, .mhd) as MetaIO reads it, checked before ITK sees the file. MetaIO prints its complaints
// on std::cerr and goes on: a DimSize it cannot parse or a NaN spacing leaves its stream failed, so five
// lines follow ("ElementType required and not defined", ...); a missing slice file of a LIST or pattern is
// left zero; a compressed stream cut short is inflated as far as it goes (241 of 895 voxels meshed, no
// word). Where the voxels are, as the header says:
struct MetaImageLayout {
  std::vector<fs::path> data_files;  // the header file itself for LOCAL data
  bool local = false;
  std::uint64_t local_offset = 0;    // LOCAL: where the data starts, after the ElementDataFile line
  std::int64_t header_size = 0;      // HeaderSize: bytes skipped in each data file; -1: the data ends the file
  bool binary = true, compressed = false;
  bool big_endian = false;                       // ElementByteOrderMSB (or BinaryDataByteOrderMSB)
  std::optional<std::uint64_t> compressed_size;  // CompressedDataSize: bytes of the stream in each data file
};

MetaImageLayout read_metaimage_header(const fs::path& path) {
  const std::string source = path.string();
  constexpr std::size_t kMaxLine = 499;  // MetaIO reads names and values into 500-character buffers
  constexpr std::uint64_t kMaxHeaderBytes = 1 << 20;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::NoInput, source + ": cannot open file");
  MetaImageLayout layout;
  int dims = 0;
  std::vector<long long> size;
  bool has_type = false;
  std::string data_file;
  std::string line;
  std::uint64_t read = 0;
  for (int number = 1; data_file.empty() && read < kMaxHeaderBytes && read_header_line(in, kMaxLine, line, read); ++number) {
    const std::string where = source + ": MetaImage header line " + std::to_string(number);
    if (line.size() > kMaxLine) throw Error(ErrorCode::BadData, where + " is longer than " + std::to_string(kMaxLine) + " characters");
    if (std::any_of(line.begin(), line.end(), [](unsigned char c) { return c < 0x20 && c != '\t' && c != '\r'; }))
      throw Error(ErrorCode::BadData, where + " holds control characters: not a MetaImage header");
    if (trimmed_field(line).empty()) continue;
    // MetaIO ends a name at '=' or ':' and skips every '=', ':' and blank after it; an empty value would
    // make it read the next line as the value.
    const auto separator = line.find_first_of("=:");
    if (separator == std::string::npos) throw Error(ErrorCode::BadData, where + " is not a \"Name = value\" field");
    const std::string key = trimmed_field(line.substr(0, separator));
    // MetaIO copies a name into a 255-character field record with strcpy: a longer one overflowed it
    // (glibc aborted: "buffer overflow detected"; found by the metaimage fuzz target).
    if (separator > 254) throw Error(ErrorCode::BadData, where + " has a field name of " + std::to_string(separator) + " characters; MetaImage names have at most 254");
    const auto value_at = line.find_first_not_of("=: \t\r", separator);
    const std::string value = value_at == std::string::npos ? std::string() : trimmed_field(line.substr(value_at));
    const auto refuse = [&](const std::string& why) { throw Error(ErrorCode::BadData, where + " (" + key + " = " + value + "): " + why); };
    if (value.empty()) refuse("no value");
    std::vector<std::string> words;
    {
      std::istringstream w(value);
      for (std::string word; w >> word;) words.push_back(word);
    }
    const auto integer = [](const std::string& word, long long low, long long high) {
      const bool digits = !word.empty() && word.size() <= 10 &&
                          std::all_of(word.begin() + (word[0] == '-'), word.end(), [](char d) { return d >= '0' && d <= '9'; }) &&
                          word != "-";
      return digits && std::stoll(word) >= low && std::stoll(word) <= high;
    };
    const auto counted = [&](std::size_t count, const char* what) {
      if (dims == 0) refuse("comes before NDims");
      if (words.size() != count) refuse("needs " + std::to_string(count) + " " + what + " (NDims = " + std::to_string(dims) + ")");
    };
    const auto numbers = [&](std::size_t count) {
      counted(count, "numbers");
      for (const std::string& word : words) {
        char* end = nullptr;
        const double v = std::strtod(word.c_str(), &end);
        if (*end != '\0' || !std::isfinite(v)) refuse(word + " is not a finite number");
      }
    };
    if (key == "NDims") {
      if (words.size() != 1 || !integer(words[0], 1, 10)) refuse("is not a number of dimensions (1 to 10)");
      dims = static_cast<int>(std::stoll(words[0]));
    } else if (key == "DimSize") {
      counted(static_cast<std::size_t>(dims), "sizes");
      for (const std::string& word : words) {
        if (!integer(word, 1, std::numeric_limits<std::int32_t>::max())) refuse(word + " is not a size (1 to 2147483647 voxels)");
        size.push_back(std::stoll(word));
      }
    } else if (key == "ElementSpacing" || key == "ElementSize" || key == "Offset" || key == "Position" || key == "Origin" ||
               key == "CenterOfRotation") {
      numbers(static_cast<std::size_t>(dims));
    } else if (key == "TransformMatrix" || key == "Rotation" || key == "Orientation") {
      numbers(static_cast<std::size_t>(dims * dims));
    } else if (key == "ElementNumberOfChannels") {
      if (words.size() != 1 || !integer(words[0], 1, 1 << 16)) refuse("is not a number of channels");
    } else if (key == "HeaderSize") {
      if (words.size() != 1 || !integer(words[0], -1, std::numeric_limits<std::int32_t>::max()))
        refuse("is not a header size (bytes to skip, or -1: the data ends the file)");
      layout.header_size = std::stoll(words[0]);
    } else if (key == "CompressedDataSize") {
      if (words.size() != 1 || !std::all_of(words[0].begin(), words[0].end(), [](char d) { return d >= '0' && d <= '9'; }) || words[0].size() > 18)
        refuse("is not a number of bytes");
      layout.compressed_size = std::stoull(words[0]);
    } else if (key == "CompressedData" || key == "BinaryData") {
      // MetaIO's own test: the first character.
      (key == "CompressedData" ? layout.compressed : layout.binary) = value[0] == 'T' || value[0] == 't' || value[0] == '1';
    } else if (key == "ElementByteOrderMSB" || key == "BinaryDataByteOrderMSB") {
      layout.big_endian = value[0] == 'T' || value[0] == 't' || value[0] == '1';
    } else if (key == "ElementType") {
      has_type = true;
    } else if (key == "ElementDataFile") {
      data_file = value;
      layout.local_offset = read;
    }
  }
  if (data_file.empty()) throw Error(ErrorCode::BadData, source + ": MetaImage header has no ElementDataFile line (it must end the header)");
  if (dims == 0 || size.empty() || !has_type)
    throw Error(ErrorCode::BadData, source + ": MetaImage header lacks " + (dims == 0 ? "NDims" : size.empty() ? "DimSize" : "ElementType"));

  if (data_file == "LOCAL" || data_file == "Local" || data_file == "local") {
    layout.local = true;
    layout.data_files.push_back(path);
  } else if (data_file.compare(0, 4, "LIST") == 0) {
    // The names follow, one per line, each file holding `file_dims` dimensions (default: all but the last).
    std::istringstream words(data_file);
    std::string list;
    double given = 0;
    words >> list >> given;
    int file_dims = static_cast<int>(given);
    if (file_dims <= 0 || file_dims > dims) file_dims = dims - 1;
    long long files = 1;
    for (int a = file_dims; a < dims; ++a) {
      files *= size[static_cast<std::size_t>(a)];
      if (files > kMaxDataFiles)
        throw Error(ErrorCode::BadData, source + ": ElementDataFile = " + data_file + " would need more than " + std::to_string(kMaxDataFiles) + " data files");
    }
    std::string name;
    while (static_cast<long long>(layout.data_files.size()) < files && std::getline(in, name))
      if (!trimmed_field(name).empty()) layout.data_files.push_back(existing_data_file(path, trimmed_field(name)));
    if (static_cast<long long>(layout.data_files.size()) < files)
      throw Error(ErrorCode::BadData, source + ": ElementDataFile = LIST names " + std::to_string(layout.data_files.size()) + " data files, the image needs " +
                                          std::to_string(files));
  } else if (data_file.find('%') != std::string::npos) {
    // "pattern first last step": MetaIO's defaults and its reading of the numbers, except that a step that is
    // not positive is refused (MetaIO divided by a step of 0, and its loop never ended for a negative one).
    std::vector<std::string> w;
    {
      std::istringstream words(data_file);
      for (std::string word; words >> word;) w.push_back(word);
    }
    const long long slices = size.back();
    if (slices > kMaxDataFiles)
      throw Error(ErrorCode::BadData, source + ": ElementDataFile = " + data_file + " would need more than " + std::to_string(kMaxDataFiles) + " data files");
    std::string pattern = w[0];
    std::vector<std::string> n(w.begin() + 1, w.end());
    if (w.size() >= 5) {
      for (std::size_t i = 1; i + 3 < w.size(); ++i) pattern += " " + w[i];
      n.assign(w.end() - 3, w.end());
    }
    for (const std::string& number : n)
      if (number.empty() || number.size() > 9 || !std::all_of(number.begin() + (number[0] == '-'), number.end(), [](char d) { return d >= '0' && d <= '9'; }))
        throw Error(ErrorCode::BadData, source + ": ElementDataFile = " + data_file + ": " + number + " is not a slice number");
    if (!is_file_pattern(pattern))
      throw Error(ErrorCode::BadData, source + ": ElementDataFile = " + data_file + ": " + pattern + " is not a file name pattern with one integer conversion (%d, %03d)");
    long long first = 1, last = slices, step = 1;
    if (n.size() >= 1) first = std::stoll(n[0]), last = first + slices - 1;
    if (n.size() >= 2) last = std::stoll(n[1]), step = (last - first) / slices;
    if (n.size() >= 3) step = std::stoll(n[2]);
    if (step <= 0) throw Error(ErrorCode::BadData, source + ": ElementDataFile = " + data_file + ": the step between slice numbers must be positive");
    last = std::min(last, first + (slices - 1) * step);
    for (long long number = first; number <= last; number += step) layout.data_files.push_back(existing_data_file(path, pattern_name(pattern, number)));
    if (static_cast<long long>(layout.data_files.size()) < slices)
      throw Error(ErrorCode::BadData, source + ": ElementDataFile = " + data_file + " names " + std::to_string(layout.data_files.size()) +
                                          " slice files, the image has " + std::to_string(slices) + " slices");
  } else {
    // MetaIO also tries the name with .gz and .Z, and then inflates it.
    const fs::path file = fs::path(data_file).is_absolute() ? fs::path(data_file) : path.parent_path() / data_file;
    std::error_code ec;
    for (const char* extension : {".gz", ".Z"})
      if (layout.data_files.empty() && !fs::is_regular_file(file, ec) && fs::is_regular_file(file.string() + extension, ec)) {
        layout.data_files.push_back(file.string() + extension);
        layout.compressed = true;
      }
    if (layout.data_files.empty()) layout.data_files.push_back(existing_data_file(path, data_file));
  }
  return layout;
}

// Inflates `length` bytes of `file` from `offset` (zlib or gzip framing, as MetaIO takes them), keeping
// none of it: the stream must hold `needed_bytes` and end with its checksum. MetaIO inflated a stream cut
// short as far as it went and left the rest of the image zero, without a word, and never looked at the
// checksum. A stream that goes on well past the image (MetaIO reads only its start) is not followed to its end.
void check_deflate_stream(const std::string& source, const fs::path& file, std::uint64_t offset, std::uint64_t length, std::uint64_t needed_bytes) {
  constexpr std::uint64_t kPastTheImageBytes = 1 << 20;
  std::ifstream in(file, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(offset));
  z_stream z{};
  if (inflateInit2(&z, 15 + 32) != Z_OK) throw Error(ErrorCode::Temporary, source + ": out of memory for zlib");
  const std::unique_ptr<z_stream, int (*)(z_streamp)> end(&z, inflateEnd);
  std::vector<unsigned char> input(1 << 16), output(1 << 18);
  std::uint64_t produced = 0, left = length;
  int status = Z_OK;
  while (status == Z_OK && produced < needed_bytes + kPastTheImageBytes) {
    if (z.avail_in == 0) {
      in.read(reinterpret_cast<char*>(input.data()), static_cast<std::streamsize>(std::min<std::uint64_t>(left, input.size())));
      const auto got = static_cast<std::uint64_t>(in.gcount());
      if (got == 0) break;
      left -= got;
      z.next_in = input.data();
      z.avail_in = static_cast<uInt>(got);
    }
    z.next_out = output.data();
    z.avail_out = static_cast<uInt>(output.size());
    status = inflate(&z, Z_NO_FLUSH);
    produced += output.size() - z.avail_out;
    if (status == Z_BUF_ERROR) status = Z_OK;  // no progress possible without more input
  }
  if (status == Z_STREAM_END && produced >= needed_bytes) return;
  if (status == Z_OK && produced >= needed_bytes + kPastTheImageBytes) return;
  const std::string data = file.string() == source ? std::string() : " (data file " + file.string() + ")";
  const std::string of = std::to_string(produced) + " of the " + std::to_string(needed_bytes) + " bytes of voxels the header announces";
  if (status != Z_OK && status != Z_STREAM_END)
    throw Error(ErrorCode::BadData, source + ": compressed data is corrupt" + data + " (zlib: " + (z.msg ? z.msg : "error " + std::to_string(status)) + ")");
  if (status == Z_STREAM_END) throw Error(ErrorCode::BadData, source + ": compressed data holds only " + of + data);
  throw Error(ErrorCode::BadData, source + ": compressed data ends early" + data + ": it inflates to " + of +
                                      (produced >= needed_bytes ? ", and its end and checksum are missing" : ""));
}

// Before the voxel buffer is allocated: does every data file hold its share of the `needed_bytes`?
void check_metaimage_payload(const fs::path& path, const MetaImageLayout& layout, std::uint64_t needed_bytes, std::size_t voxel_width) {
  const std::string source = path.string();
  const std::uint64_t per_file = needed_bytes / layout.data_files.size();
  for (const fs::path& file : layout.data_files) {
    std::error_code ec;
    const std::uint64_t size = fs::file_size(file, ec);
    if (ec) throw Error(ErrorCode::NoInput, source + ": cannot read data file " + file.string());
    const std::uint64_t start = layout.header_size > 0 ? static_cast<std::uint64_t>(layout.header_size) : layout.local ? layout.local_offset : 0;
    if (!layout.compressed) {
      // HeaderSize -1: the data are the last bytes of the file, so all of it may be data.
      const std::uint64_t offset = layout.header_size == -1 ? (layout.local ? layout.local_offset : 0) : start;
      const std::uint64_t stored = size > offset ? size - offset : 0;
      check_stored_bytes(per_file, stored, layout.binary ? StoredAs::Raw : StoredAs::Text, voxel_width, source);
      continue;
    }
    if (!layout.compressed_size) {
      // MetaIO then takes the whole file as the stream: for LOCAL data, the header too.
      if (layout.local) throw Error(ErrorCode::BadData, source + ": CompressedData = True with LOCAL data needs a CompressedDataSize");
      check_deflate_stream(source, file, 0, size, per_file);
      continue;
    }
    const std::uint64_t stored = size > start ? size - start : 0;
    if (stored < *layout.compressed_size)
      throw Error(ErrorCode::BadData, source + ": truncated file: the header announces " + std::to_string(*layout.compressed_size) +
                                          " compressed bytes of voxels, the file holds " + std::to_string(stored));
    check_deflate_stream(source, file, start, *layout.compressed_size, per_file);
  }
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

// Where a NRRD file keeps its voxels, as its header says: what check_nrrd_payload compares with the bytes
// that are there.
struct NrrdLayout {
  StoredAs stored_as = StoredAs::Raw;        // the "encoding" field
  std::int64_t byte_skip = 0, line_skip = 0;  // in each data file; byte skip -1: the data ends the file
  std::uint64_t header_bytes = 0;             // where attached data starts
  std::vector<fs::path> data_files;           // "data file": empty when the data follows the header
};

// The fields that say where the voxels are: encoding, byte and line skip, and "data file" in its three forms
// (one name; "LIST", the names following to the end of the header; a printf pattern with first, last and
// step numbers, as teem reads them).
void read_nrrd_layout_field(const fs::path& path, int number, const std::string& line, NrrdLayout& layout, bool& names_follow) {
  const auto colon = line.find(": ");
  if (colon == std::string::npos) return;
  const std::string key = line.substr(0, colon), value = trimmed_field(line.substr(colon + 2));
  const auto refuse = [&](const std::string& why) {
    throw Error(ErrorCode::BadData, path.string() + ": NRRD header line " + std::to_string(number) + " (\"" + key + "\"): " + why);
  };
  if (key == "encoding") {
    std::string e = value;
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
    if (e == "gzip" || e == "gz") layout.stored_as = StoredAs::Deflate;
    else if (e == "hex") layout.stored_as = StoredAs::Hex;
    else if (e == "ascii" || e == "text" || e == "txt") layout.stored_as = StoredAs::Text;
    else if (e == "bzip2" || e == "bz2") refuse("bzip2-compressed data cannot be read (ITK's NRRD reader has no bzip2)");
  } else if (key == "byte skip" || key == "byteskip") {
    layout.byte_skip = std::strtoll(value.c_str(), nullptr, 10);  // check_nrrd_field has refused what is not a number
  } else if (key == "line skip" || key == "lineskip") {
    char* end = nullptr;
    layout.line_skip = std::strtoll(value.c_str(), &end, 10);
    if (value.empty() || *end != '\0' || layout.line_skip < 0) refuse(value + " is not a line skip (0 or more lines)");
  } else if (key == "data file" || key == "datafile") {
    std::istringstream words(value);
    std::vector<std::string> w;
    for (std::string word; words >> word;) w.push_back(word);
    if (!w.empty() && w[0] == "LIST") {
      names_follow = true;
    } else if (w.size() >= 4 && w.size() <= 5 && w[0].find('%') != std::string::npos) {
      if (!is_file_pattern(w[0])) refuse(w[0] + " is not a file name pattern with one integer conversion (%d, %03d)");
      long long first = 0, last = 0, step = 0;
      try {
        first = std::stoll(w[1]), last = std::stoll(w[2]), step = std::stoll(w[3]);
      } catch (const std::exception&) {
        refuse(value + ": the first, last and step numbers of the pattern must be integers");
      }
      constexpr long long kMaxNumber = std::numeric_limits<int>::max();
      if (first < -kMaxNumber || first > kMaxNumber || last < -kMaxNumber || last > kMaxNumber || step == 0 || (last - first) / step < 0 ||
          (last - first) / step >= kMaxDataFiles)
        refuse(value + ": the pattern must name 1 to " + std::to_string(kMaxDataFiles) + " files (first, last, step)");
      for (long long n = first; step > 0 ? n <= last : n >= last; n += step) layout.data_files.push_back(existing_data_file(path, pattern_name(w[0], n)));
    } else {
      layout.data_files.push_back(existing_data_file(path, value));
    }
  }
}

// NRRD: teem formats its parse errors into fixed buffers of about a kilobyte, so a header field line of
// about 950 characters or more ("type:", "kinds:", "units:", "data file:", ... measured) aborted the
// process ("buffer overflow detected"). No valid field needs half that (space directions at full double
// precision: about 250); key/value pairs (":=") and comments are stored whole and are not limited. Read
// before ITK sees the file, without reading a runaway line whole. Returns where the voxels are.
NrrdLayout check_nrrd_header(const fs::path& path) {
  constexpr std::size_t kMaxFieldLine = 512;
  constexpr std::size_t kMaxHeaderBytes = 1 << 20;
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::size_t read = 0;
  NrrdLayout layout;
  bool names_follow = false;  // after "data file: LIST"
  for (int number = 1; in && read < kMaxHeaderBytes; ++number) {
    line.clear();
    char c;
    while (in.get(c) && c != '\n' && line.size() <= kMaxFieldLine) line.push_back(c);
    read += line.size() + 1;
    if (number == 1) {
      if (line.compare(0, 4, "NRRD") != 0) return layout;  // not NRRD: ITK says so
      continue;
    }
    if (names_follow && line.size() <= kMaxFieldLine) {
      if (!trimmed_field(line).empty()) layout.data_files.push_back(existing_data_file(path, trimmed_field(line)));
      continue;
    }
    if (line.empty() || line == "\r") break;  // the end of the header
    if (line.size() <= kMaxFieldLine || line[0] == '#' || line.find(":=") != std::string::npos) {
      if (line.size() > kMaxFieldLine)
        while (in.get(c) && c != '\n') ++read;  // the rest of a long comment or key/value line
      else if (line[0] != '#' && line.find(":=") == std::string::npos) {
        check_nrrd_field(path, number, line);
        read_nrrd_layout_field(path, number, line, layout, names_follow);
      }
      continue;
    }
    const std::string field = line.substr(0, std::min<std::size_t>(line.find(':'), 40));
    throw Error(ErrorCode::BadData, path.string() + ": NRRD header line " + std::to_string(number) + " (\"" + field + "\") is longer than " +
                                        std::to_string(kMaxFieldLine) + " characters: not a valid field");
  }
  layout.header_bytes = read;
  return layout;
}

// Before the voxel buffer is allocated: can the data the header points to hold `needed_bytes`? teem
// allocated all of it first (7.9 GB for a header claiming 2000^3 voxels over 8 KB) and only then found the
// file short. Each data file loses its byte and line skips (one byte at least per skipped line); a
// compressed byte skip counts decompressed bytes, so it is left out, which only makes the bound looser.
void check_nrrd_payload(const fs::path& path, const NrrdLayout& layout, std::uint64_t needed_bytes, std::size_t voxel_width) {
  std::uint64_t stored = 0;
  const auto add = [&](const fs::path& file, std::uint64_t offset) {
    std::error_code ec;
    const std::uint64_t size = fs::file_size(file, ec);
    if (ec) throw Error(ErrorCode::NoInput, path.string() + ": cannot read data file " + file.string());
    if (layout.stored_as == StoredAs::Raw && layout.byte_skip > 0) offset += static_cast<std::uint64_t>(layout.byte_skip);
    offset += static_cast<std::uint64_t>(layout.line_skip);
    stored += size > offset ? size - offset : 0;
  };
  if (layout.data_files.empty())
    add(path, layout.header_bytes);
  else
    for (const fs::path& file : layout.data_files) add(file, 0);
  check_stored_bytes(needed_bytes, stored, layout.stored_as, voxel_width, path.string());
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
  std::array<std::int64_t, 8> dim{};    // dim[0..7]: dim[0] is the number of dimensions, then the sizes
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
    for (int i = 0; i < 8; ++i) h.dim[i] = int16(40 + 2 * i);
    h.datatype = int16(70);
    h.bitpix = int16(72);
    for (int i = 0; i < 8; ++i) h.pixdim[i] = real(76 + 4 * i, 4);
    const double offset = real(108, 4);
    // A float beyond 2^64 has no integer value (converting it is undefined): it is an offset past any file.
    h.vox_offset = !(offset > 0) ? 0 : offset < 0x1p64 ? static_cast<std::uint64_t>(offset) : std::numeric_limits<std::uint64_t>::max();
    h.qform_code = int16(252);
    h.sform_code = int16(254);
    for (int i = 0; i < 6; ++i) h.quaternion[i] = real(256 + 4 * i, 4);
    for (int i = 0; i < 12; ++i) h.srow[i] = real(280 + 4 * i, 4);
  } else {
    h.magic = std::string(reinterpret_cast<const char*>(header + 4), strnlen(reinterpret_cast<const char*>(header + 4), 4));
    h.datatype = int16(12);
    h.bitpix = int16(14);
    for (int i = 0; i < 8; ++i) h.dim[i] = static_cast<std::int64_t>(bytes(16 + 8 * i, 8));
    for (int i = 0; i < 8; ++i) h.pixdim[i] = real(104 + 8 * i, 8);
    h.vox_offset = bytes(168, 8);
    h.qform_code = static_cast<std::int32_t>(bytes(344, 4));
    h.sform_code = static_cast<std::int32_t>(bytes(348, 4));
    for (int i = 0; i < 6; ++i) h.quaternion[i] = real(352 + 8 * i, 8);
    for (int i = 0; i < 12; ++i) h.srow[i] = real(400 + 8 * i, 8);
  }
  return h;
}

// What ITK and niftilib would accept in silence, abort on, or print about: a .nii without NIfTI's magic
// (read as Analyze 7.5, whose orientation is undefined), a number of dimensions outside 1 to 7, a size below
// 1 or a voxel type of 0 or 1 (niftilib printed "** ERROR: nifti_convert_nhdr2nim: bad dim[0]" before
// ITK's error; a size of 0 beyond the first axis it made 1 in silence), a bit depth that disagrees with the
// voxel type (3/4 of the buffer left unread for float32 with bitpix 8), a voxel spacing of 0 or NaN
// (silently 1 mm), and a non-finite orientation (sform NaN: vnl aborts the process).
void check_nifti_header(const fs::path& path, const NiftiHeader& h) {
  const std::string source = path.string();
  if (h.magic != (h.version == 1 ? "n+1" : "n+2") && h.magic != (h.version == 1 ? "ni1" : "ni2"))
    throw Error(ErrorCode::BadData, source + ": not a NIfTI file (no NIfTI-" + std::to_string(h.version) + " magic in the header)");
  // A single .nii file ("n+1", "n+2") keeps its voxels after the header and the 4 extension flag bytes;
  // an offset inside the header made niftilib read header bytes as voxels, without a word.
  const std::uint64_t first_voxel_byte = h.version == 1 ? 352 : 544;
  if ((h.magic == "n+1" || h.magic == "n+2") && h.vox_offset < first_voxel_byte)
    throw Error(ErrorCode::BadData, source + ": NIfTI vox_offset " + std::to_string(h.vox_offset) + " lies inside the header (a .nii's voxels start at byte " +
                                        std::to_string(first_voxel_byte) + " or later)");
  if (h.dim[0] < 1 || h.dim[0] > 7)
    throw Error(ErrorCode::BadData, source + ": NIfTI header gives " + std::to_string(h.dim[0]) + " dimensions (dim[0]); it must be 1 to 7");
  for (std::int64_t a = 1; a <= h.dim[0]; ++a)
    if (h.dim[a] < 1)
      throw Error(ErrorCode::BadData, source + ": NIfTI size along axis " + std::to_string(a) + " (dim[" + std::to_string(a) + "]) is " +
                                          std::to_string(h.dim[a]) + "; sizes must be 1 or more");
  static const std::map<int, std::pair<int, const char*>> kBits = {
      {2, {8, "uint8"}},     {4, {16, "int16"}},    {8, {32, "int32"}},     {16, {32, "float32"}},  {64, {64, "float64"}},
      {256, {8, "int8"}},    {512, {16, "uint16"}}, {768, {32, "uint32"}},  {1024, {64, "int64"}}, {1280, {64, "uint64"}}};
  const auto bits = kBits.find(h.datatype);
  // NIfTI's other voxel types (complex, RGB, float128) ITK reads, and volmesh refuses them as not scalar.
  static const std::set<int> kOtherTypes = {32, 128, 1536, 1792, 2048, 2304};
  if (bits == kBits.end() && !kOtherTypes.count(h.datatype))
    throw Error(ErrorCode::BadData, source + ": NIfTI datatype " + std::to_string(h.datatype) + " is not a NIfTI voxel type");
  if (bits != kBits.end() && bits->second.first != h.bitpix)
    throw Error(ErrorCode::BadData, source + ": NIfTI datatype " + std::to_string(h.datatype) + " (" + bits->second.second + ") has " +
                                        std::to_string(bits->second.first) + " bits per voxel, the header says bitpix " + std::to_string(h.bitpix));
  for (std::int64_t a = 1; a <= std::min<std::int64_t>(h.dim[0], 3); ++a)
    if (!(std::isfinite(h.pixdim[a]) && h.pixdim[a] > 0))
      throw Error(ErrorCode::BadData, source + ": voxel spacing (pixdim 1-3) " + to_string(Vec3{h.pixdim[1], h.pixdim[2], h.pixdim[3]}) +
                                          " mm: each must be finite and > 0");
  if (h.qform_code > 0)
    for (const double q : h.quaternion)
      if (!std::isfinite(q)) throw Error(ErrorCode::BadData, source + ": the qform orientation has a non-finite value (NaN or infinite)");
  if (h.sform_code > 0)
    for (const double v : h.srow)
      if (!std::isfinite(v)) throw Error(ErrorCode::BadData, source + ": the sform orientation (srow_x, srow_y, srow_z) has a non-finite value (NaN or infinite)");
  // ITK takes the orientation apart with a single-precision SVD, which did not return on an sform value of
  // -2e38 (its squares overflow; found by the nifti fuzz target, 12 s and counting). No scanner's voxel is
  // larger, or its origin farther, than 1000 km.
  constexpr double kMaxMm = 1e9;
  const auto bounded = [&](const double v, const char* what) {
    if (std::abs(v) <= kMaxMm) return;
    char text[32];
    std::snprintf(text, sizeof text, "%g", v);
    throw Error(ErrorCode::BadData, source + ": the " + what + " holds " + text + " mm; volmesh reads NIfTI geometry up to 1e9 mm in magnitude");
  };
  for (std::int64_t a = 1; a <= std::min<std::int64_t>(h.dim[0], 3); ++a) bounded(h.pixdim[a], "voxel spacing (pixdim 1-3)");
  if (h.qform_code > 0)
    for (int i = 3; i < 6; ++i) bounded(h.quaternion[i], "qform offset (qoffset_x, y, z)");
  if (h.sform_code > 0)
    for (const double v : h.srow) bounded(v, "sform (srow_x, srow_y, srow_z)");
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
  const std::size_t chunk_bytes = (1 << 20) / width * width;
  chunk.resize(chunk_bytes + 1);  // the last read asks for one byte more (gzread_final)
  while (got < needed) {
    const unsigned n = static_cast<unsigned>(std::min<std::uint64_t>(needed - got, chunk_bytes));
    const int r = got + n == needed ? static_cast<int>(gzread_final(in, chunk.data(), n, source)) : gzread(in, chunk.data(), n);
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

// MetaIO writes its complaints straight to std::cerr, and ITK's warnings go there too (itk::OutputWindow's
// default); library code does not print. While an ITK reader runs, std::cerr goes to a buffer, and what the
// library said there becomes the error's one line: a read that went on after a complaint is refused, as
// MetaIO's complaints mean damage ("cannot open slice", then zeros). std::cerr is the process's, so this
// assumes, as the front ends do, that no other thread prints while an image is read.
class LibraryChatter {
 public:
  LibraryChatter() : saved_(std::cerr.rdbuf(buffer_.rdbuf())) {}
  ~LibraryChatter() { std::cerr.rdbuf(saved_); }
  LibraryChatter(const LibraryChatter&) = delete;
  LibraryChatter& operator=(const LibraryChatter&) = delete;
  std::string text() const { return one_line(buffer_.str()); }

 private:
  std::ostringstream buffer_;
  std::streambuf* saved_;
};

// Runs one step of an ITK reader; its exception or its chatter on std::cerr becomes Error(BadData) that
// names the file and the step.
template <class Step>
void run_itk_step(const std::string& source, const std::string& step, Step&& run) {
  LibraryChatter chatter;
  try {
    run();
  } catch (const itk::ExceptionObject& e) {
    const std::string said = chatter.text();
    throw Error(ErrorCode::BadData, source + ": " + step + ": " + (said.empty() ? itk_message(e) : said));
  }
  if (!chatter.text().empty()) throw Error(ErrorCode::BadData, source + ": " + step + ": " + chatter.text());
}

// The ImageIO of `format` with the header of `source` read (size, geometry, voxel type, byte order).
itk::ImageIOBase::Pointer read_header(ImageFormat format, const std::string& source) {
  itk::ImageIOBase::Pointer io = make_io(format);
  bool readable = false;
  run_itk_step(source, "cannot read header", [&] { readable = io->CanReadFile(source.c_str()); });
  if (!readable) throw Error(ErrorCode::BadData, source + ": not a readable " + std::string(format_name(format)) + " file");
  io->SetFileName(source);
  run_itk_step(source, "cannot read header", [&] { io->ReadImageInformation(); });
  return io;
}

}  // namespace

Volume read_itk(const fs::path& path, const ReadOptions& options) {
  const std::string source = path.string();
  const ImageFormat format = image_format(path);
  // The checks of what the libraries would take in silence, mangle or print about come first.
  std::optional<NrrdLayout> nrrd;
  std::optional<MetaImageLayout> metaimage;
  std::optional<NiftiHeader> nifti;
  if (format == ImageFormat::Nrrd) nrrd = check_nrrd_header(path);
  if (format == ImageFormat::MetaImage) metaimage = read_metaimage_header(path);
  if (format == ImageFormat::Nifti) {
    nifti = read_nifti_header(path);
    check_nifti_header(path, *nifti);
  }
  const itk::ImageIOBase::Pointer io = read_header(format, source);
  const ImageGeometry geometry = geometry_of(*io, source);
  const ScalarType type = from_itk(io->GetComponentType(), source);
  geometry.validate(source);
  check_allocation(geometry, type, options.max_bytes, source);

  const std::uint64_t needed_bytes = static_cast<std::uint64_t>(geometry.voxel_count()) * byte_size(type);
  if (nrrd) check_nrrd_payload(path, *nrrd, needed_bytes, byte_size(type));
  if (metaimage) check_metaimage_payload(path, *metaimage, needed_bytes, byte_size(type));
  if (nifti) check_nifti_payload(path, *nifti, static_cast<std::uint64_t>(geometry.voxel_count()));

  Volume volume(geometry, type);
  const unsigned dims = io->GetNumberOfDimensions();
  itk::ImageIORegion region(dims);
  for (unsigned a = 0; a < dims; ++a) {
    region.SetIndex(a, 0);
    region.SetSize(a, static_cast<itk::SizeValueType>(geometry.size[a]));
  }
  io->SetIORegion(region);
  run_itk_step(source, "cannot read voxels (truncated or corrupt file?)", [&] { io->Read(volume.data()); });
  volmesh::check_finite(volume, source);
  return volume;
}

// Reading in slabs: where the voxels of a NRRD or MetaImage file are, when they are one run of bytes (raw
// or deflated) in one file, and the geometry and type ITK reads from the header.
std::optional<SlabPlan> slab_plan(const fs::path& path) {
  const std::string source = path.string();
  const ImageFormat format = image_format(path);
  if (format != ImageFormat::Nrrd && format != ImageFormat::MetaImage) return std::nullopt;
  SlabPlan plan;
  std::int64_t byte_skip = 0;  // NRRD: -1, or bytes (decompressed, for gzip) before the voxels
  std::optional<bool> big_endian;  // MetaImage: from the header (ITK's MetaImageIO leaves its byte order unset)
  if (format == ImageFormat::Nrrd) {
    if (is_segmentation(path)) return std::nullopt;
    const NrrdLayout layout = check_nrrd_header(path);
    if ((layout.stored_as != StoredAs::Raw && layout.stored_as != StoredAs::Deflate) || layout.data_files.size() > 1) return std::nullopt;
    plan.file = layout.data_files.empty() ? path : layout.data_files.front();
    plan.offset = layout.data_files.empty() ? layout.header_bytes : 0;
    plan.deflated = layout.stored_as == StoredAs::Deflate;
    plan.line_skip = layout.line_skip;
    byte_skip = layout.byte_skip;
  } else {
    const MetaImageLayout layout = read_metaimage_header(path);
    if (!layout.binary || layout.data_files.size() != 1) return std::nullopt;
    plan.file = layout.data_files.front();
    plan.deflated = layout.compressed;
    plan.offset = layout.local ? layout.local_offset : 0;
    if (layout.header_size > 0) plan.offset += static_cast<std::uint64_t>(layout.header_size);
    byte_skip = layout.header_size == -1 ? -1 : 0;
    big_endian = layout.big_endian;
  }
  const itk::ImageIOBase::Pointer io = read_header(format, source);
  plan.geometry = geometry_of(*io, source);
  plan.type = from_itk(io->GetComponentType(), source);
  plan.geometry.validate(source);
  const bool big_endian_file = big_endian.value_or(io->GetByteOrder() == itk::IOByteOrderEnum::BigEndian);
  plan.swap = byte_size(plan.type) > 1 && big_endian_file != (itk::ByteSwapper<int>::SystemIsBigEndian());
  const std::uint64_t needed = static_cast<std::uint64_t>(plan.geometry.voxel_count()) * byte_size(plan.type);
  if (byte_skip == -1) {
    // The voxels end the file.
    if (plan.deflated) throw Error(ErrorCode::BadData, source + ": a byte skip of -1 (the data ends the file) needs raw data");
    std::error_code ec;
    const std::uint64_t size = fs::file_size(plan.file, ec);
    if (ec || size < needed) throw Error(ErrorCode::BadData, source + ": data file " + plan.file.string() + " is shorter than the image's " + std::to_string(needed) + " bytes");
    plan.offset = size - needed;
    plan.line_skip = 0;
  } else if (plan.deflated) {
    plan.inflated_skip = static_cast<std::uint64_t>(byte_skip);
  } else {
    plan.raw_skip = static_cast<std::uint64_t>(byte_skip);
  }
  return plan;
}

void read_slabs(const SlabPlan& plan, std::uint64_t max_slab_bytes, const std::string& source,
                const std::function<void(std::int64_t k0, Volume&& slab)>& sink) {
  const auto& size = plan.geometry.size;
  const std::size_t width = byte_size(plan.type);
  const std::uint64_t slice_bytes = static_cast<std::uint64_t>(size[0] * size[1]) * width;
  const std::int64_t depth = std::clamp<std::int64_t>(static_cast<std::int64_t>(max_slab_bytes / std::max<std::uint64_t>(slice_bytes, 1)), 1, size[2]);
  std::ifstream in(plan.file, std::ios::binary);
  if (!in) throw Error(ErrorCode::NoInput, source + ": cannot open data file " + plan.file.string());
  in.seekg(static_cast<std::streamoff>(plan.offset));
  for (std::int64_t line = 0; line < plan.line_skip && in; ++line) in.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
  in.seekg(static_cast<std::streamoff>(plan.raw_skip), std::ios::cur);
  const auto short_data = [&](std::int64_t k0) {
    return Error(ErrorCode::BadData, source + ": data ends at slice " + std::to_string(k0) + " of " + std::to_string(size[2]) + " (truncated file?)");
  };
  // Deflated data: zlib or gzip framing (detected), inflated a block of the file at a time.
  z_stream z{};
  std::vector<unsigned char> compressed;
  if (plan.deflated) {
    if (inflateInit2(&z, 15 + 32) != Z_OK) throw Error(ErrorCode::Internal, source + ": cannot start zlib");
    compressed.resize(1 << 20);
  }
  struct EndZ {
    z_stream* z;
    bool on;
    ~EndZ() {
      if (on) inflateEnd(z);
    }
  } end_z{&z, plan.deflated};
  const auto inflate_into = [&](unsigned char* out, std::uint64_t bytes, std::int64_t k0) {
    z.next_out = out;
    z.avail_out = static_cast<uInt>(bytes);
    while (z.avail_out > 0) {
      if (z.avail_in == 0) {
        in.read(reinterpret_cast<char*>(compressed.data()), static_cast<std::streamsize>(compressed.size()));
        z.next_in = compressed.data();
        z.avail_in = static_cast<uInt>(in.gcount());
        if (z.avail_in == 0) throw short_data(k0);
      }
      const int status = inflate(&z, Z_NO_FLUSH);
      if (status == Z_STREAM_END && z.avail_out > 0) throw short_data(k0);
      if (status != Z_OK && status != Z_STREAM_END)
        throw Error(ErrorCode::BadData, source + ": compressed data is corrupt at slice " + std::to_string(k0) + " (zlib: " + (z.msg ? z.msg : "error") + ")");
    }
  };
  if (plan.deflated && plan.inflated_skip > 0) {
    std::vector<unsigned char> skipped(std::min<std::uint64_t>(plan.inflated_skip, 1 << 20));
    for (std::uint64_t left = plan.inflated_skip; left > 0;) {
      const std::uint64_t n = std::min<std::uint64_t>(left, skipped.size());
      inflate_into(skipped.data(), n, 0);
      left -= n;
    }
  }
  for (std::int64_t k0 = 0; k0 < size[2]; k0 += depth) {
    ImageGeometry g = plan.geometry;
    g.size[2] = std::min(depth, size[2] - k0);
    g.origin_mm = plan.geometry.index_to_world({0, 0, static_cast<double>(k0)});
    Volume slab(g, plan.type);
    const std::uint64_t bytes = static_cast<std::uint64_t>(g.voxel_count()) * width;
    auto* out = static_cast<unsigned char*>(slab.data());
    if (plan.deflated) {
      inflate_into(out, bytes, k0);
    } else {
      in.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(bytes));
      if (static_cast<std::uint64_t>(in.gcount()) != bytes) throw short_data(k0 + static_cast<std::int64_t>(static_cast<std::uint64_t>(in.gcount()) / slice_bytes));
    }
    if (plan.swap)
      for (std::uint64_t b = 0; b < bytes; b += width) std::reverse(out + b, out + b + width);
    sink(k0, std::move(slab));
  }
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
    kRows(0x0028, 0x0010), kColumns(0x0028, 0x0011), kPosition(0x0020, 0x0032), kOrientation(0x0020, 0x0037),
    kPixelSpacing(0x0028, 0x0030), kSamplesPerPixel(0x0028, 0x0002), kBitsAllocated(0x0028, 0x0100),
    kFrames(0x0028, 0x0008), kPixelData(0x7fe0, 0x0010);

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

std::string tag_value(const gdcm::Scanner& scanner, const std::string& file, const gdcm::Tag& tag) {
  const char* value = scanner.GetValue(file.c_str(), tag);
  return value ? trimmed(value) : std::string();
}

// The files of a folder, and those of them that look like DICOM and whose elements all fit the file
// (check_dicom_lengths: our own code, which a damaged file reaches before GDCM does).
struct DicomFolder {
  std::vector<std::string> files;
  std::vector<std::string> candidates;
};

DicomFolder dicom_files(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw Error(ErrorCode::NoInput, folder.string() + ": no such folder");
  gdcm::Directory directory;
  directory.Load(folder.string(), false);
  DicomFolder listed;
  listed.files = directory.GetFilenames();
  for (const std::string& file : listed.files)
    if (check_dicom_lengths(file)) listed.candidates.push_back(file);
  return listed;
}

void scan_folder(const fs::path& folder, const DicomFolder& listed, ScannedFolder& scanned) {
  const std::string source = folder.string();
  for (const gdcm::Tag& tag : {kSeriesUid, kDescription, kModality, kRows, kColumns, kPosition, kOrientation, kPixelSpacing,
                               kSamplesPerPixel, kBitsAllocated, kFrames})
    scanned.scanner.AddTag(tag);
  if (!scanned.scanner.Scan(listed.candidates))
    throw Error(ErrorCode::BadData, source + ": cannot scan the folder for DICOM files");
  for (const std::string& file : listed.files) {
    if (!scanned.scanner.IsKey(file.c_str())) continue;
    // Objects without pixel rows (structured reports, presentation states, key-object selections) share
    // the folder with the images but are no slice of any volume.
    const char* uid = scanned.scanner.GetValue(file.c_str(), kSeriesUid);
    if (uid && !tag_value(scanned.scanner, file, kRows).empty()) scanned.files_by_uid[trimmed(uid)].push_back(file);
  }
  if (scanned.files_by_uid.empty())
    throw Error(ErrorCode::BadData, source + ": folder holds no DICOM image file with a SeriesInstanceUID");
  // Sorted by name, so that what is checked first (and named in a message) does not depend on the file system.
  for (auto& [uid, files] : scanned.files_by_uid) std::sort(files.begin(), files.end());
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

// Every slice holds all its pixels: GDCM reads a PixelData element cut short without a word, and ITK fills
// the rest with zeros. Checked for native (uncompressed) transfer syntaxes, where the length is known; a
// cut compressed stream fails in the decoder.
void check_pixel_data(const gdcm::Scanner& scanner, const std::string& file, std::int64_t columns, std::int64_t rows) {
  gdcm::Reader reader;
  reader.SetFileName(file.c_str());
  if (!reader.ReadUpToTag(kPixelData, {kPixelData}))
    throw Error(ErrorCode::BadData, file + ": DICOM file ends before its pixel data");
  const gdcm::TransferSyntax& syntax = reader.GetFile().GetHeader().GetDataSetTransferSyntax();
  if (syntax.IsEncapsulated()) return;
  const auto number = [&](const gdcm::Tag& tag, std::int64_t fallback) {
    const std::string text = tag_value(scanner, file, tag);
    return text.empty() ? fallback : std::strtoll(text.c_str(), nullptr, 10);
  };
  const std::int64_t bits = number(kBitsAllocated, 16), samples = number(kSamplesPerPixel, 1), frames = number(kFrames, 1);
  const std::uint64_t needed = static_cast<std::uint64_t>(columns * rows) * static_cast<std::uint64_t>(std::max<std::int64_t>(samples, 1)) *
                               static_cast<std::uint64_t>(std::max<std::int64_t>(frames, 1)) * static_cast<std::uint64_t>((std::max<std::int64_t>(bits, 1) + 7) / 8);
  // The reader stops at the start of the element's value, having skipped it.
  std::error_code ec;
  const std::uint64_t size = fs::file_size(file, ec);
  const std::uint64_t start = reader.GetStreamCurrentPosition();
  if (ec || size < start + needed)
    throw Error(ErrorCode::BadData, file + ": pixel data cut short: " + std::to_string(needed) + " bytes needed for " + std::to_string(columns) +
                                        "x" + std::to_string(rows) + " pixels, " + std::to_string(size > start ? size - start : 0) + " in the file");
}

// ITK's series reader warns on stderr that the slices are uneven, which a resampled series is by design.
struct QuietItk {
  bool was = itk::Object::GetGlobalWarningDisplay();
  QuietItk() { itk::Object::GlobalWarningDisplayOff(); }
  ~QuietItk() { itk::Object::SetGlobalWarningDisplay(was); }
};

// The series' pixels, slice k from files[k]. A regular stack keeps ITK's geometry (its position, orientation
// and spacing, as read before these checks existed); an irregular one is resampled onto stack.grid.
template <class T>
Volume read_series_as(const std::vector<std::string>& files, const std::string& source, const ReadOptions& options,
                      ScalarType type, const DicomStack& stack) {
  using Image = itk::Image<T, 3>;
  auto reader = itk::ImageSeriesReader<Image>::New();
  auto io = itk::GDCMImageIO::New();
  reader->SetImageIO(io);
  reader->SetFileNames(files);
  const QuietItk quiet;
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
  if (!stack.irregular.empty()) {
    g.spacing_mm = {1, 1, 1};  // the pixels only: the grid is stack.grid
    check_allocation(stack.grid, ScalarType::Float32, options.max_bytes, source);
  }
  g.validate(source);
  check_allocation(g, type, options.max_bytes, source);
  try {
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    throw Error(ErrorCode::BadData, source + ": cannot read DICOM series: " + itk_message(e));
  }
  const T* pixels = reader->GetOutput()->GetBufferPointer();
  Volume volume(g, std::vector<T>(pixels, pixels + g.voxel_count()));
  return stack.irregular.empty() ? volume : resample_stack(stack, volume);
}

Volume read_dicom_series_here(const fs::path& folder, const DicomFolder& listed, const ReadOptions& options, ReadNotes* notes) {
  const std::string source = folder.string();
  ScannedFolder scanned;
  scan_folder(folder, listed, scanned);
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
  const std::int64_t columns = std::strtoll(cols0.c_str(), nullptr, 10), rows = std::strtoll(rows0.c_str(), nullptr, 10);
  if (columns < 1 || rows < 1)
    throw Error(ErrorCode::BadData, unsorted.front() + ": Columns (0028,0011) \"" + cols0 + "\" and Rows (0028,0010) \"" + rows0 + "\" must be >= 1");

  // The patient's geometry comes first: a missing, duplicate or sheared slice is found before any voxel
  // is read, and named.
  std::vector<DicomSliceTags> tags;
  for (const std::string& file : unsorted)
    tags.push_back({file, tag_value(scanned.scanner, file, kPosition), tag_value(scanned.scanner, file, kOrientation),
                    tag_value(scanned.scanner, file, kPixelSpacing)});
  const DicomStack stack = dicom_stack(tags, columns, rows, source);
  if (!stack.irregular.empty() && !options.dicom_resample)
    throw Error(ErrorCode::BadData, source + ": " + stack.irregular + "; --dicom-resample reads the series onto a regular grid");
  if (!stack.irregular.empty() && notes) notes->resampled = stack.irregular;
  std::vector<std::string> files;
  for (const std::size_t i : stack.order) files.push_back(unsorted[i]);
  for (const std::string& file : files) check_pixel_data(scanned.scanner, file, columns, rows);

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
    case ScalarType::UInt8: return read_series_as<std::uint8_t>(files, source, options, type, stack);
    case ScalarType::Int8: return read_series_as<std::int8_t>(files, source, options, type, stack);
    case ScalarType::UInt16: return read_series_as<std::uint16_t>(files, source, options, type, stack);
    case ScalarType::Int16: return read_series_as<std::int16_t>(files, source, options, type, stack);
    case ScalarType::UInt32: return read_series_as<std::uint32_t>(files, source, options, type, stack);
    case ScalarType::Int32: return read_series_as<std::int32_t>(files, source, options, type, stack);
    case ScalarType::Float32: return read_series_as<float>(files, source, options, type, stack);
    case ScalarType::Float64: return read_series_as<double>(files, source, options, type, stack);
  }
  throw Error(ErrorCode::Internal, source + ": unhandled DICOM pixel type");
}

// What a child reading a series writes to its pipe: 'V', the voxel type, the geometry, the notes and then
// the voxels straight from the volume; or 'E', the error's code and message; or 'M' for out of memory.
void send_bytes(int fd, const void* data, std::size_t size) {
  if (!write_exact(fd, data, size)) throw Error(ErrorCode::Internal, "the DICOM reading process could not write its answer");
}
template <class T>
void send(int fd, const T& value) {
  send_bytes(fd, &value, sizeof value);
}
void send_text(int fd, const std::string& text) {
  send(fd, static_cast<std::uint64_t>(text.size()));
  send_bytes(fd, text.data(), text.size());
}

void send_volume(int fd, const Volume& volume, const ReadNotes& notes) {
  send(fd, 'V');
  send(fd, volume.type());
  send(fd, volume.geometry());
  send_text(fd, notes.resampled);
  std::visit([&](const auto& voxels) { send_bytes(fd, voxels.data(), voxels.size() * sizeof voxels[0]); }, volume.storage());
}

void send_error(int fd, const Error& e) {
  send(fd, 'E');
  send(fd, e.code());
  send_text(fd, e.what());
}

// What the parent made of the answer: the volume, or the child's error, or its running out of memory.
struct SeriesAnswer {
  Volume volume;
  ReadNotes notes;
  std::optional<Error> error;
  bool out_of_memory = false;
};

template <class T>
bool take(int fd, T& value) {
  return read_exact(fd, &value, sizeof value);
}
bool take_text(int fd, std::string& text) {
  std::uint64_t size = 0;
  if (!take(fd, size) || size > (std::uint64_t{1} << 20)) return false;
  text.resize(size);
  return read_exact(fd, text.data(), text.size());
}

// Reads the answer as it comes: the voxels go straight into the volume, allocated once at its size.
bool receive_series(int fd, SeriesAnswer& answer) {
  char tag = 0;
  if (!take(fd, tag)) return false;
  if (tag == 'M') return answer.out_of_memory = true;
  if (tag == 'E') {
    ErrorCode code{};
    std::string message;
    if (!take(fd, code) || !take_text(fd, message)) return false;
    answer.error.emplace(code, message);
    return true;
  }
  ScalarType type{};
  ImageGeometry g;
  if (tag != 'V' || !take(fd, type) || !take(fd, g) || !take_text(fd, answer.notes.resampled)) return false;
  answer.volume = Volume(g, type);
  return std::visit([&](auto& voxels) { return read_exact(fd, voxels.data(), voxels.size() * sizeof voxels[0]); }, answer.volume.storage());
}

// After GDCM stopped the process reading a series: the first file of the folder it also stops on when
// reading that file alone, header and pixels (empty if none does, or the folder holds too many to try).
std::string file_gdcm_stops_on(const DicomFolder& listed) {
  std::vector<std::string> files = listed.candidates;
  if (files.size() > 10000) return {};
  std::sort(files.begin(), files.end());
  for (const std::string& file : files) {
    const ChildOutcome alone = run_in_child(
        [&](int) {
          gdcm::ImageReader reader;
          reader.SetFileName(file.c_str());
          reader.Read();
        },
        [](int) { return true; });
    if (!alone.completed) return file;
  }
  return {};
}

}  // namespace

// GDCM fails assertions (and so aborts the process) on damage it does not expect, in many places (the
// dicom fuzz target found one after another: a preamble with nothing after it, a retired Recognition Code
// holding a UID, ...), and Debian builds it with assertions. So a series is read in a child process: a
// damaged file costs the child, not the caller, and becomes one error line naming the file.
// The files' own structure is checked here, before the fork, so that a damaged element is refused (and
// seen by the dicom fuzz target's coverage) without a child.
Volume read_dicom_series(const fs::path& folder, const ReadOptions& options, ReadNotes* notes) {
  const DicomFolder listed = dicom_files(folder);
  SeriesAnswer answer;
  const ChildOutcome child = run_in_child(
      [&](int fd) {
        try {
          ReadNotes child_notes;
          const Volume volume = read_dicom_series_here(folder, listed, options, &child_notes);
          send_volume(fd, volume, child_notes);
        } catch (const Error& e) {
          send_error(fd, e);
        } catch (const std::bad_alloc&) {
          send(fd, 'M');
        }
      },
      [&](int fd) { return receive_series(fd, answer); });
  if (child.completed) {
    if (answer.out_of_memory) throw std::bad_alloc();
    if (answer.error) throw *answer.error;
    if (notes) notes->resampled = answer.notes.resampled;
    return std::move(answer.volume);
  }
  const std::string how = child.signal == SIGABRT ? std::string("aborted")
                        : child.signal != 0        ? "stopped with signal " + std::to_string(child.signal)
                                                   : "failed (exit status " + std::to_string(child.exit_status) + ")";
  if (stopped_by_sanitizer(child.stderr_end))
    throw Error(ErrorCode::Internal, folder.string() + ": internal error reading the DICOM series: " + failure_message(child.stderr_end));
  const std::string culprit = file_gdcm_stops_on(listed);
  const std::string what = child.stderr_end.empty() ? std::string() : ": " + failure_message(child.stderr_end);
  throw Error(ErrorCode::BadData, (culprit.empty() ? folder.string() + ": a damaged DICOM file in the folder" : culprit + ": damaged DICOM file") +
                                      ": GDCM (the DICOM library) " + how + " reading it" + what);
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
void write_series_as(const Volume& volume, const VoxelBuffer<T>& voxels, const fs::path& folder,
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
  check_input_file(folder);
  detail::ScannedFolder scanned;
  detail::scan_folder(folder, detail::dicom_files(folder), scanned);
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
  if (const auto* v = std::get_if<VoxelBuffer<std::int16_t>>(&volume.storage()))
    detail::write_series_as(volume, *v, out.temporary(), options);
  else if (const auto* u = std::get_if<VoxelBuffer<std::uint16_t>>(&volume.storage()))
    detail::write_series_as(volume, *u, out.temporary(), options);
  else
    throw Error(ErrorCode::InvalidArgument, target + ": DICOM series are written from int16 or uint16 voxels, not " +
                                                std::string(to_string(volume.type())));
  out.commit();
}

}  // namespace volmesh
