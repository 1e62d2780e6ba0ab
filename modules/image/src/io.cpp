// Format dispatch and the checks every reader shares. No ITK here: the ITK back end is itk_io.cpp.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

#include "io_detail.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/core/input_file.hpp"

namespace volmesh {

namespace fs = std::filesystem;

namespace {

std::string lower_name(const fs::path& path) {
  std::string name = path.filename().string();
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
  return name;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string human_bytes(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (bytes >= 1024 && u < 6) {
    bytes /= 1024;
    ++u;
  }
  std::ostringstream s;
  s.precision(3);
  s << bytes << ' ' << units[u];
  return s.str();
}

}  // namespace

std::string_view format_name(ImageFormat format) noexcept {
  switch (format) {
    case ImageFormat::Nrrd: return "NRRD";
    case ImageFormat::Nifti: return "NIfTI";
    case ImageFormat::MetaImage: return "MetaImage";
    case ImageFormat::Inr: return "INRIMAGE-4";
    case ImageFormat::DicomSeries: return "DICOM";
  }
  return "unknown";
}

ImageFormat image_format(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return ImageFormat::DicomSeries;
  const std::string name = lower_name(path);
  if (ends_with(name, ".nrrd") || ends_with(name, ".nhdr")) return ImageFormat::Nrrd;
  if (ends_with(name, ".nii") || ends_with(name, ".nii.gz")) return ImageFormat::Nifti;
  if (ends_with(name, ".mha") || ends_with(name, ".mhd")) return ImageFormat::MetaImage;
  if (ends_with(name, ".inr") || ends_with(name, ".inr.gz")) return ImageFormat::Inr;
  throw Error(ErrorCode::BadData, path.string() +
                                      ": unknown image format (expected .nrrd .nhdr .nii .nii.gz .mha .mhd .inr "
                                      ".inr.gz, or a DICOM folder)");
}

Volume read_volume(const fs::path& path, const ReadOptions& options, ReadNotes* notes) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(ErrorCode::NoInput, path.string() + ": no such file or folder");
  check_input_file(path);
  const ImageFormat format = image_format(path);
  const bool segmentation = format == ImageFormat::Nrrd && detail::is_segmentation(path);
  if (!options.segments.empty() && !segmentation)
    throw Error(ErrorCode::InvalidArgument, "segments", "applies to 3D Slicer segmentations (.seg.nrrd); " + path.string() + " is not one");
  if (notes) *notes = ReadNotes();
  switch (format) {
    case ImageFormat::Inr: return detail::read_inr(path, options);
    case ImageFormat::DicomSeries: return detail::read_dicom_series(path, options, notes);
    case ImageFormat::Nrrd:
      if (segmentation) return detail::read_segmentation(path, options, notes);
      return detail::read_itk(path, options);
    case ImageFormat::Nifti:
    case ImageFormat::MetaImage: return detail::read_itk(path, options);
  }
  throw Error(ErrorCode::Internal, path.string() + ": unhandled image format");
}

std::uint64_t physical_memory_bytes() noexcept {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page_size = ::sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page_size > 0 ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page_size) : std::uint64_t{1} << 34;
}

std::optional<SlabbedImage> slab_readable(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(ErrorCode::NoInput, path.string() + ": no such file or folder");
  check_input_file(path);
  const std::optional<detail::SlabPlan> plan = detail::slab_plan(path);
  if (!plan) return std::nullopt;
  return SlabbedImage{plan->geometry, plan->type};
}

void read_volume_slabs(const fs::path& path, std::uint64_t max_slab_bytes, const std::function<void(std::int64_t k0, Volume&& slab)>& sink) {
  check_input_file(path);
  const std::optional<detail::SlabPlan> plan = detail::slab_plan(path);
  if (!plan) throw Error(ErrorCode::InvalidArgument, path.string() + ": cannot be read in slabs (NRRD and MetaImage files with their voxels in one file can)");
  detail::read_slabs(*plan, max_slab_bytes, path.string(), sink);
}

void write_volume(const Volume& volume, const fs::path& path) {
  const std::string name = lower_name(path);
  if (ends_with(name, ".nhdr") || ends_with(name, ".mhd"))
    throw Error(ErrorCode::InvalidArgument,
                path.string() + ": two-file formats cannot be written atomically; use .nrrd or .mha");
  volume.geometry().validate(path.string());
  if (ends_with(name, ".inr")) return detail::write_inr(volume, path, false);
  if (ends_with(name, ".inr.gz")) return detail::write_inr(volume, path, true);
  if (image_format(path) == ImageFormat::DicomSeries)
    throw Error(ErrorCode::InvalidArgument, path.string() + ": is a folder; use write_dicom_series");
  detail::write_itk(volume, path);
}

bool is_segmentation_file(const fs::path& path) { return detail::is_segmentation(path); }

void write_segmentation(const Volume& labels, const std::vector<Segment>& segments, const fs::path& path) {
  detail::write_segmentation(labels, segments, path);
}

namespace detail {

void check_allocation(const ImageGeometry& geometry, ScalarType type, std::uint64_t max_bytes,
                      const std::string& source) {
  if (max_bytes == 0) max_bytes = physical_memory_bytes();
  // In double so that absurd sizes (1e5^3 voxels) cannot overflow the product.
  const double bytes = static_cast<double>(geometry.size[0]) * static_cast<double>(geometry.size[1]) *
                       static_cast<double>(geometry.size[2]) * static_cast<double>(byte_size(type));
  if (!(bytes <= static_cast<double>(max_bytes)))
    throw Error(ErrorCode::BadData, source + ": header claims " + std::to_string(geometry.size[0]) + "x" +
                                        std::to_string(geometry.size[1]) + "x" + std::to_string(geometry.size[2]) +
                                        " voxels of " + std::string(to_string(type)) + " (" + human_bytes(bytes) +
                                        "), more than the " + human_bytes(static_cast<double>(max_bytes)) +
                                        " this machine can hold");
}

void check_stored_bytes(std::uint64_t claimed_bytes, std::uint64_t stored_bytes, StoredAs stored_as,
                        std::size_t voxel_width, const std::string& source) {
  // Deflate's bound with 1 KiB to spare for the stream's own header and trailer; in long double so that no
  // product overflows.
  constexpr long double kDeflateRatio = 1032, kDeflateSlackBytes = 1024;
  const long double stored = static_cast<long double>(stored_bytes);
  long double capacity = stored;
  std::string holds = "the file holds " + std::to_string(stored_bytes);
  switch (stored_as) {
    case StoredAs::Raw: break;
    case StoredAs::Deflate:
      capacity = stored * kDeflateRatio + kDeflateSlackBytes;
      holds = "more than the " + std::to_string(stored_bytes) + " compressed bytes stored can hold (deflate expands at most 1032:1)";
      break;
    case StoredAs::Hex:
      capacity = stored / 2;
      holds = "more than the " + std::to_string(stored_bytes) + " hex digits stored can hold";
      break;
    case StoredAs::Text:
      capacity = std::floor((stored + 1) / 2) * static_cast<long double>(voxel_width);
      holds = "more than the " + std::to_string(stored_bytes) + " characters of numbers stored can hold";
      break;
  }
  if (static_cast<long double>(claimed_bytes) > capacity)
    throw Error(ErrorCode::BadData, source + ": truncated file: the header announces " + std::to_string(claimed_bytes) +
                                        " bytes of voxels, " + holds);
}

std::size_t gzread_final(gzFile file, unsigned char* buffer, std::size_t size, const std::string& source) {
  std::size_t done = 0;
  int got = 0;
  while (done <= size && (got = gzread(file, buffer + done, static_cast<unsigned>(std::min<std::size_t>(size + 1 - done, 1u << 30)))) > 0)
    done += static_cast<std::size_t>(got);
  // A stream cut short is not an error to gzread (the file may still be being written): it returns what
  // came and leaves Z_BUF_ERROR in gzerror. Cut inside the data, the caller says how much is missing.
  int code = Z_OK;
  const char* why = gzerror(file, &code);
  const bool cut = code == Z_BUF_ERROR;
  if ((got >= 0 && !cut) || (cut && done < size)) return std::min(done, size);
  std::string said = why ? why : "read error";
  if (said.rfind(source + ": ", 0) == 0) said.erase(0, source.size() + 2);  // zlib names the file too
  throw Error(ErrorCode::BadData, source + (cut ? ": compressed data ends early: the voxels are there, the end of the stream and its checksum are not"
                                                : ": compressed data is damaged (zlib: " + said + ")"));
}

}  // namespace detail
}  // namespace volmesh
