#include <gtest/gtest.h>
#include <sys/resource.h>
#include <zlib.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <tuple>

#include "volmesh/core/error.hpp"
#include "volmesh/image/filters.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/image/summary.hpp"

#include "dicom_tags.hpp"
#include "file_size_limit.hpp"
#include "sanitizers.hpp"

namespace volmesh {
namespace {

namespace fs = std::filesystem;

const fs::path kTestData = VOLMESH_TESTDATA_DIR;

fs::path fresh_folder(const std::string& name) {
  const fs::path folder = fs::temp_directory_path() / ("volmesh_image_tests_" + name);
  fs::remove_all(folder);
  fs::create_directories(folder);
  return folder;
}

// Rotated, anisotropic, offset: the geometry every reader test uses (architecture.md, convention 3).
ImageGeometry test_geometry() {
  ImageGeometry g;
  g.size = {7, 5, 4};
  g.spacing_mm = {0.75, 1.5, 2.25};
  g.origin_mm = {-10.5, 20.25, 3.125};
  g.direction = rotation({1, -2, 0.5}, 0.6);
  return g;
}

template <class T>
Volume ramp(const ImageGeometry& g, double scale, double offset) {
  std::vector<T> v(static_cast<std::size_t>(g.voxel_count()));
  for (std::size_t n = 0; n < v.size(); ++n) v[n] = static_cast<T>(offset + scale * static_cast<double>(n % 97));
  return Volume(g, std::move(v));
}

void expect_same_geometry(const ImageGeometry& a, const ImageGeometry& b, double tol) {
  EXPECT_EQ(a.size, b.size);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(a.spacing_mm[i], b.spacing_mm[i], tol) << "spacing " << i;
    EXPECT_NEAR(a.origin_mm[i], b.origin_mm[i], tol) << "origin " << i;
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(a.direction.m[i][j], b.direction.m[i][j], tol) << "direction " << i << j;
  }
}

void expect_same_voxels(const Volume& a, const Volume& b) {
  ASSERT_EQ(a.type(), b.type());
  ASSERT_EQ(a.voxel_count(), b.voxel_count());
  EXPECT_TRUE(a.storage() == b.storage());
}

// Expects `f` to throw Error with `code`, a message starting with `path` and containing `fragment`.
template <class F>
void expect_error(F&& f, ErrorCode code, const std::string& path, const std::string& fragment) {
  try {
    f();
    ADD_FAILURE() << path << ": no error; expected one about: " << fragment;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.code(), code) << what;
    EXPECT_EQ(what.rfind(path, 0), 0u) << "message does not start with the path: " << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "message is not one line: " << what;
  }
}

void write_text(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// `data` deflated in memory, framed by `window_bits` as zlib takes it (15: a zlib stream, 15 + 16: gzip).
std::string deflated(const std::string& data, int window_bits) {
  z_stream z{};
  deflateInit2(&z, 6, Z_DEFLATED, window_bits, 8, Z_DEFAULT_STRATEGY);
  std::string out(deflateBound(&z, static_cast<uLong>(data.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = static_cast<uInt>(data.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

// ------------------------------------------------------------------------------------------ round trips

class RoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(RoundTrip, GeometryAndVoxelsSurvive) {
  const fs::path folder = fresh_folder(std::string("roundtrip") + std::to_string(std::hash<std::string>{}(GetParam())));
  const fs::path path = folder / (std::string("image") + GetParam());
  for (const Volume& original : {ramp<float>(test_geometry(), 0.37, -5.0), ramp<std::int16_t>(test_geometry(), 11, -400),
                                 ramp<std::uint8_t>(test_geometry(), 2, 0)}) {
    write_volume(original, path);
    const Volume back = read_volume(path);
    expect_same_geometry(back.geometry(), original.geometry(), 1e-6);
    expect_same_voxels(back, original);
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(folder), fs::directory_iterator()), 1) << "temporary left behind";
}

INSTANTIATE_TEST_SUITE_P(Formats, RoundTrip, ::testing::Values(".nrrd", ".nii", ".nii.gz", ".mha", ".inr", ".inr.gz"),
                         [](const auto& info) {
                           std::string name = info.param + 1;
                           for (char& c : name)
                             if (c == '.') c = '_';
                           return name;
                         });

// A borrowed volume (the Python module's numpy arrays) reads the lender's memory in place, keeps it alive,
// and never writes into it: the first edit copies.
TEST(Volume, BorrowedVoxelsAreReadInPlaceAndCopiedOnWrite) {
  ImageGeometry g;
  g.size = {4, 5, 6};
  g.spacing_mm = {0.5, 1, 2};
  auto lender = std::make_shared<std::vector<std::int16_t>>(120);
  for (std::size_t n = 0; n < lender->size(); ++n) (*lender)[n] = static_cast<std::int16_t>(n * 3);
  const std::int16_t* memory = lender->data();
  Volume v = Volume::borrow(g, memory, lender);
  std::weak_ptr<std::vector<std::int16_t>> alive = lender;
  lender.reset();
  ASSERT_FALSE(alive.expired()) << "the volume keeps its lender alive";
  EXPECT_TRUE(v.borrowed());
  EXPECT_EQ(v.type(), ScalarType::Int16);
  EXPECT_EQ(static_cast<const Volume&>(v).data(), memory);
  EXPECT_EQ(v.value(v.linear_index(3, 2, 1)), 3 * (3 + 4 * (2 + 5 * 1)));
  EXPECT_EQ(gaussian_smooth(v, 1.0).geometry().size, g.size);  // filters read it through ITK without a copy
  EXPECT_TRUE(v.borrowed());
  std::get<VoxelBuffer<std::int16_t>>(v.storage())[5] = -1;
  EXPECT_FALSE(v.borrowed());
  EXPECT_TRUE(alive.expired()) << "an owned copy no longer needs the lender";
  EXPECT_EQ(v.value(5), -1);
  EXPECT_EQ(v.value(6), 18);
}

TEST(DicomSeries, RoundTripKeepsGeometryAndHounsfieldUnits) {
  const fs::path folder = fresh_folder("dicom_roundtrip") / "series";
  const Volume original = ramp<std::int16_t>(test_geometry(), 13, -1000);  // HU from -1000 up
  DicomWriteOptions options;
  options.series_description = "round trip";
  options.rescale_intercept = -1024;  // stored values are HU + 1024: reading must apply the rescale
  write_dicom_series(original, folder, options);
  EXPECT_EQ(std::distance(fs::directory_iterator(folder), fs::directory_iterator()), test_geometry().size[2]);

  const auto series = list_dicom_series(folder);
  ASSERT_EQ(series.size(), 1u);
  EXPECT_EQ(series[0].slice_count, test_geometry().size[2]);
  EXPECT_EQ(series[0].modality, "CT");
  EXPECT_EQ(series[0].description, "round trip");

  const Volume back = read_volume(folder);
  expect_same_geometry(back.geometry(), original.geometry(), 1e-6);
  ASSERT_EQ(back.voxel_count(), original.voxel_count());
  for (std::int64_t n = 0; n < original.voxel_count(); ++n) ASSERT_EQ(back.value(n), original.value(n)) << "voxel " << n;
}

// ------------------------------------------------------------------------------- DICOM geometry
// A series is a stack of slices, each placed by its own tags. Damaged or unusual stacks are made by
// rewriting the tags of a regular series, the way a scanner or an anonymiser would have left them.

// A 32 x 24 x 6 series (rotated, anisotropic) whose voxel values are linear in the index: 10 i + 3 j + 100 k.
ImageGeometry stack_geometry() {
  ImageGeometry g = test_geometry();
  g.size = {32, 24, 6};
  return g;
}

Volume linear_stack(const ImageGeometry& g) {
  std::vector<std::int16_t> v(static_cast<std::size_t>(g.voxel_count()));
  std::size_t n = 0;
  for (std::int64_t k = 0; k < g.size[2]; ++k)
    for (std::int64_t j = 0; j < g.size[1]; ++j)
      for (std::int64_t i = 0; i < g.size[0]; ++i) v[n++] = static_cast<std::int16_t>(10 * i + 3 * j + 100 * k);
  return Volume(g, std::move(v));
}

fs::path write_stack(const std::string& name) {
  const fs::path folder = fresh_folder(name) / "series";
  write_dicom_series(linear_stack(stack_geometry()), folder);
  return folder;
}

fs::path slice_file(const fs::path& folder, int k) {
  return folder / ("slice" + std::to_string(100000 + k).substr(1) + ".dcm");
}

std::string ds_list(std::initializer_list<double> values) {
  std::ostringstream s;
  s.precision(10);
  for (const double v : values) s << (s.tellp() > 0 ? "\\" : "") << v;
  return s.str();
}

std::string position_text(Vec3 p) { return ds_list({p.x, p.y, p.z}); }

void set_tag(const fs::path& file, std::uint16_t group, std::uint16_t element, const std::string& value) {
  ASSERT_TRUE(test_support::set_dicom_tag(file, group, element, value)) << file;
}

void set_position(const fs::path& file, Vec3 p) { set_tag(file, 0x0020, 0x0032, position_text(p)); }

Vec3 slice_origin(int k) { return stack_geometry().index_to_world({0, 0, static_cast<double>(k)}); }

TEST(DicomGeometry, MissingSliceIsRefusedNamingItsNeighbours) {
  const fs::path folder = write_stack("dicom_missing");
  fs::remove(slice_file(folder, 3));
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, folder.string(), "1 slice missing between");
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, folder.string(), "slice00002.dcm");
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, folder.string(), "slice00004.dcm");
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, folder.string(), "2.25 mm apart");
}

TEST(DicomGeometry, UnevenSliceSpacingIsRefused) {
  const fs::path folder = write_stack("dicom_uneven");
  const Vec3 normal = stack_geometry().direction.column(2);
  set_position(slice_file(folder, 3), slice_origin(3) + 0.6 * normal);
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, folder.string(), "uneven slice spacing");
}

TEST(DicomGeometry, DuplicatePositionIsRefusedEvenWhenResampling) {
  const fs::path folder = write_stack("dicom_duplicate");
  set_position(slice_file(folder, 3), slice_origin(2));
  ReadOptions resample;
  resample.dicom_resample = true;
  for (const ReadOptions& options : {ReadOptions{}, resample})
    for (const std::string& fragment : {std::string("are at the same position"), slice_file(folder, 2).string(), slice_file(folder, 3).string()})
      expect_error([&] { read_volume(folder, options); }, ErrorCode::BadData, folder.string(), fragment);
}

TEST(DicomGeometry, AllSlicesAtOnePositionAreRefused) {
  const fs::path folder = write_stack("dicom_flat");
  for (int k = 0; k < 6; ++k) set_position(slice_file(folder, k), slice_origin(0));
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, folder.string(), "all 6 slices are at one position");
}

// Gantry tilt: each slice shifted along its column direction by k dz tan(15 deg), orientation unchanged.
void tilt(const fs::path& folder, double angle_deg) {
  const ImageGeometry g = stack_geometry();
  const Vec3 column = g.direction.column(1);
  for (int k = 0; k < 6; ++k)
    set_position(slice_file(folder, k), slice_origin(k) + (k * g.spacing_mm.z * std::tan(angle_deg * kPi / 180)) * column);
}

TEST(DicomGeometry, GantryTiltIsRefused) {
  const fs::path folder = write_stack("dicom_tilt");
  tilt(folder, 15);
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, folder.string(), "gantry tilt 15 deg");
}

TEST(DicomGeometry, OrientationChangingWithinTheSeriesIsRefused) {
  const fs::path folder = write_stack("dicom_orientation");
  const Mat3 turned = rotation({0, 0, 1}, 0.1) * stack_geometry().direction;
  const Vec3 r = turned.column(0), c = turned.column(1);
  set_tag(slice_file(folder, 4), 0x0020, 0x0037, ds_list({r.x, r.y, r.z, c.x, c.y, c.z}));
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, slice_file(folder, 4).string(), "the orientation changes within the series");
}

// ITK read a non-orthogonal or all-zero orientation as the identity, without a word.
TEST(DicomGeometry, OrientationThatIsNotTwoOrthogonalUnitVectorsIsRefused) {
  for (const char* orientation : {"1\\0\\0\\0.6\\0.8\\0", "0\\0\\0\\0\\0\\0", "1\\0\\0\\0\\1", "1\\0\\0\\0\\1\\nan"}) {
    const fs::path folder = write_stack("dicom_axes");
    for (int k = 0; k < 6; ++k) set_tag(slice_file(folder, k), 0x0020, 0x0037, orientation);
    try {
      read_volume(folder);
      ADD_FAILURE() << orientation << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::BadData) << e.what();
      EXPECT_NE(std::string(e.what()).find("ImageOrientationPatient (0020,0037)"), std::string::npos) << e.what();
    }
  }
}

TEST(DicomGeometry, PixelSpacingThatIsNotPositiveIsRefused) {
  for (const char* spacing : {"0\\0", "-1\\1", "1"}) {
    const fs::path folder = write_stack("dicom_spacing");
    for (int k = 0; k < 6; ++k) set_tag(slice_file(folder, k), 0x0028, 0x0030, spacing);
    expect_error([&] { read_volume(folder); }, ErrorCode::BadData, slice_file(folder, 0).string(), "PixelSpacing (0028,0030)");
  }
}

std::string file_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Where the 4-byte length of the last PixelData element (7fe0,0010) of `bytes` is, implicit or explicit VR.
std::size_t pixel_data_length_at(const std::string& bytes) {
  const std::size_t at = bytes.rfind(std::string("\xe0\x7f\x10\x00", 4));
  EXPECT_NE(at, std::string::npos);
  return at + (bytes.compare(at + 4, 2, "OW") == 0 || bytes.compare(at + 4, 2, "OB") == 0 ? 8 : 4);
}

void set_u32(std::string& bytes, std::size_t at, std::uint32_t value) {
  for (int b = 0; b < 4; ++b) bytes[at + b] = static_cast<char>(value >> (8 * b) & 0xff);
}

// GDCM read a slice whose PixelData lacks its last bytes, and ITK filled them with zeros: refused whether
// the element's length still says what is missing or was rewritten to what is left.
TEST(DicomGeometry, TruncatedPixelDataIsRefused) {
  const fs::path folder = write_stack("dicom_truncated");
  const fs::path cut = slice_file(folder, 2);
  fs::resize_file(cut, fs::file_size(cut) - 300);
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, cut.string(), "damaged DICOM file: element (7fe0,0010)");
  std::string bytes = file_bytes(cut);
  const std::size_t length_at = pixel_data_length_at(bytes);
  set_u32(bytes, length_at, static_cast<std::uint32_t>(bytes.size() - length_at - 4));
  std::ofstream(cut, std::ios::binary | std::ios::trunc) << bytes;
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, cut.string(), "pixel data cut short");
}

// A structured report (no pixels) beside a series made the folder hold "two series", and alone it failed
// as a slice without pixel data: it is no image, and not counted as one.
TEST(DicomGeometry, ObjectsWithoutPixelsAreNotSlices) {
  const fs::path folder = write_stack("dicom_report");
  const fs::path report = folder / "report.dcm";
  fs::copy_file(slice_file(folder, 0), report);
  ASSERT_TRUE(test_support::remove_dicom_tags(report, {gdcm::Tag(0x0028, 0x0010), gdcm::Tag(0x0028, 0x0011), gdcm::Tag(0x7fe0, 0x0010)}));
  set_tag(report, 0x0020, 0x000e, "1.2.826.0.1.3680043.2.1125.99");
  set_tag(report, 0x0008, 0x0060, "SR");
  expect_same_voxels(read_volume(folder), linear_stack(stack_geometry()));
  for (int k = 0; k < 6; ++k) fs::remove(slice_file(folder, k));
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, folder.string(), "holds no DICOM image file");
}

// GDCM allocated and zero-filled the length an element claims before finding the file too short: a 3 KB
// slice claiming 2.7 GB of pixel data took 2.7 GB (found by the dicom fuzz target).
TEST(DicomGeometry, ElementLongerThanTheFileIsRefusedBeforeGdcmReadsIt) {
  const fs::path folder = write_stack("dicom_long_element");
  const fs::path file = slice_file(folder, 1);
  std::string bytes = file_bytes(file);
  set_u32(bytes, pixel_data_length_at(bytes), 0xa4000000);  // 2751463424 bytes
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, file.string(), "damaged DICOM file: element (7fe0,0010)");
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, file.string(), "claims 2751463424 bytes");
}

// GDCM failed an assertion (an abort) on a slice that ends with its DICM preamble, or a few bytes after it
// (found by the dicom fuzz target: 128 bytes, then "DICM").
TEST(DicomGeometry, SliceEndingAfterItsPreambleIsRefused) {
  const fs::path folder = write_stack("dicom_preamble_only");
  const fs::path file = slice_file(folder, 2);
  const std::string preamble = file_bytes(file).substr(0, 132);
  ASSERT_EQ(preamble.substr(128), "DICM");
  for (const std::string& bytes : {preamble, preamble + std::string("\x02\x00\x00\x00UL", 6)}) {
    std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
    expect_error([&] { read_volume(folder); }, ErrorCode::BadData, file.string(), "damaged DICOM file: the element at byte 132 is missing");
  }
}

// GDCM fails assertions (an abort of the whole process) on damage it does not expect; the dicom fuzz
// target found one after another. One: the tag of the SOP Instance UID (0008,0018) turned into the retired
// Recognition Code (0008,0010), which GDCM asserts is "ACR-NEMA". The series is read in a child process,
// so it is one error naming the slice, and the caller lives on.
TEST(DicomGeometry, SliceGdcmAbortsOnIsRefusedNamingIt) {
  const fs::path folder = write_stack("dicom_gdcm_abort");
  const fs::path file = slice_file(folder, 3);
  std::string bytes = file_bytes(file);
  const std::size_t uid = bytes.find(std::string("\x08\x00\x18\x00", 4));  // implicit VR: the tag, then its length
  ASSERT_NE(uid, std::string::npos) << "no SOP Instance UID in the slice GDCM wrote";
  bytes[uid + 2] = '\x10';
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, file.string(), "GDCM (the DICOM library) aborted reading it: assertion");
  // The other slices are still read as before, without it.
  fs::remove(file);
  ReadOptions resample;
  resample.dicom_resample = true;
  EXPECT_EQ(read_volume(folder, resample).geometry().size[2], 6);
}

// Resampled, a tilted stack is the same linear field on an orthogonal grid: every grid point inside two
// slices' footprints has the value the sheared stack puts there.
TEST(DicomGeometry, TiltedSeriesIsResampledOntoAnOrthogonalGridOnRequest) {
  const fs::path folder = write_stack("dicom_tilt_resample");
  tilt(folder, 15);
  ReadOptions options;
  options.dicom_resample = true;
  ReadNotes notes;
  const Volume v = read_volume(folder, options, &notes);
  EXPECT_NE(notes.resampled.find("gantry tilt 15 deg"), std::string::npos) << notes.resampled;
  const ImageGeometry s = stack_geometry(), g = v.geometry();
  EXPECT_EQ(v.type(), ScalarType::Float32);
  expect_same_geometry(ImageGeometry{g.size, s.spacing_mm, g.origin_mm, s.direction}, g, 1e-6);  // axes and steps kept
  EXPECT_EQ(g.size[0], 32);
  EXPECT_EQ(g.size[2], 6);
  const double shift = s.spacing_mm.z * std::tan(15 * kPi / 180);
  EXPECT_EQ(g.size[1], 24 + static_cast<std::int64_t>(std::ceil(5 * shift / s.spacing_mm.y - 1e-6)));
  const Vec3 r = s.direction.column(0), c = s.direction.column(1), n = s.direction.column(2);
  const Vec3 axis = slice_origin(1) + shift * c - slice_origin(0);  // from one slice's first pixel to the next's
  std::int64_t checked = 0;
  for (std::int64_t k = 0; k < g.size[2]; ++k)
    for (std::int64_t j = 0; j < g.size[1]; ++j)
      for (std::int64_t i = 0; i < g.size[0]; ++i) {
        const Vec3 p = g.index_to_world({static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)});
        const double kappa = dot(p - slice_origin(0), n) / s.spacing_mm.z;
        const Vec3 base = slice_origin(0) + kappa * axis;
        const double u = dot(p - base, r) / s.spacing_mm.x, w = dot(p - base, c) / s.spacing_mm.y;
        // Inside both neighbouring slices' footprints: the interpolation is exact for a linear field.
        const double below = w + (kappa - std::floor(kappa)) * shift / s.spacing_mm.y, above = below - shift / s.spacing_mm.y;
        if (u < 0 || u > 31 || std::min(below, above) < -1e-9 || std::max(below, above) > 23 + 1e-9) continue;
        ++checked;
        ASSERT_NEAR(v.value(v.linear_index(i, j, k)), 10 * u + 3 * w + 100 * kappa, 1e-3) << i << " " << j << " " << k;
      }
  EXPECT_GT(checked, 6 * 32 * 10);
}

// A missing slice, resampled: the grid keeps the series' slice distance and the gap is interpolated.
TEST(DicomGeometry, MissingSliceIsInterpolatedOnRequest) {
  const fs::path folder = write_stack("dicom_missing_resample");
  fs::remove(slice_file(folder, 3));
  ReadOptions options;
  options.dicom_resample = true;
  ReadNotes notes;
  const Volume v = read_volume(folder, options, &notes);
  EXPECT_NE(notes.resampled.find("1 slice missing"), std::string::npos) << notes.resampled;
  expect_same_geometry(v.geometry(), stack_geometry(), 1e-6);
  const Volume original = linear_stack(stack_geometry());
  for (std::int64_t n = 0; n < v.voxel_count(); ++n) ASSERT_NEAR(v.value(n), original.value(n), 1e-3) << "voxel " << n;
}

// The checks leave a regular series as it was read before them.
TEST(DicomGeometry, RegularSeriesIsReadUnchanged) {
  const fs::path folder = write_stack("dicom_regular");
  ReadNotes notes;
  const Volume v = read_volume(folder, {}, &notes);
  EXPECT_TRUE(notes.resampled.empty());
  expect_same_geometry(v.geometry(), stack_geometry(), 1e-6);
  expect_same_voxels(v, linear_stack(stack_geometry()));
}

// ----------------------------------------------------------------------------------------- real data

// ------------------------------------------------------------------ reading in slabs (issue 19)

// The slabs of a file, put back together: the image read_volume reads, slab by slab in order.
Volume from_slabs(const fs::path& path, std::uint64_t slab_bytes) {
  const std::optional<SlabbedImage> image = slab_readable(path);
  if (!image) throw Error(ErrorCode::Internal, path.string() + ": not slab-readable");
  Volume whole(image->geometry, image->type);
  std::int64_t next = 0;
  const std::size_t slice = static_cast<std::size_t>(image->geometry.size[0] * image->geometry.size[1]) * byte_size(image->type);
  read_volume_slabs(path, slab_bytes, [&](std::int64_t k0, const Volume& slab) {
    EXPECT_EQ(k0, next) << "slabs out of order";
    EXPECT_LE(static_cast<std::uint64_t>(slab.voxel_count()) * byte_size(slab.type()), std::max<std::uint64_t>(slab_bytes, slice));
    EXPECT_EQ(slab.geometry().spacing_mm, image->geometry.spacing_mm);
    const Vec3 first = slab.geometry().index_to_world({0, 0, 0}), expected = image->geometry.index_to_world({0, 0, static_cast<double>(k0)});
    EXPECT_LT(norm(first - expected), 1e-9) << "slab at k = " << k0 << " is not where the image has it";
    std::memcpy(static_cast<unsigned char*>(whole.data()) + static_cast<std::size_t>(k0) * slice, slab.data(),
                static_cast<std::size_t>(slab.voxel_count()) * byte_size(slab.type()));
    next = k0 + slab.geometry().size[2];
  });
  EXPECT_EQ(next, image->geometry.size[2]);
  return whole;
}

// A header for `voxels` of int16 written by hand: the layouts ITK's writers do not produce (big-endian,
// detached with byte and line skips, data ending the file).
std::string int16_bytes(const Volume& v, bool big_endian) {
  const auto& voxels = std::get<VoxelBuffer<std::int16_t>>(v.storage());
  std::string out;
  for (const std::int16_t x : voxels) {
    const auto u = static_cast<std::uint16_t>(x);
    const char lo = static_cast<char>(u & 0xff), hi = static_cast<char>(u >> 8);
    out += big_endian ? std::string{hi, lo} : std::string{lo, hi};
  }
  return out;
}

TEST(Slabs, EveryLayoutReadsTheVoxelsReadVolumeReads) {
  const fs::path folder = fresh_folder("slabs");
  ImageGeometry g = test_geometry();
  g.size = {9, 6, 11};
  const Volume v = ramp<std::int16_t>(g, -37, 900);
  std::vector<fs::path> files = {folder / "itk.nrrd", folder / "itk.mha"};
  write_volume(v, files[0]);
  write_volume(v, files[1]);
  // Hand-written headers, geometry by the identity (the orientation is the ITK writers' concern above).
  const std::string sizes = "9 6 11";
  write_text(folder / "big.nrrd", "NRRD0004\ntype: short\ndimension: 3\nsizes: " + sizes +
                                       "\nspacings: 0.75 1.5 2.25\nendian: big\nencoding: raw\n\n" + int16_bytes(v, true));
  write_text(folder / "detached.raw", "skip this line\nXYZ" + int16_bytes(v, false));
  write_text(folder / "detached.nhdr", "NRRD0004\ntype: short\ndimension: 3\nsizes: " + sizes +
                                            "\nspacings: 0.75 1.5 2.25\nendian: little\nencoding: raw\nline skip: 1\nbyte skip: 3\ndata file: detached.raw\n\n");
  write_text(folder / "local.mha", "ObjectType = Image\nNDims = 3\nDimSize = " + sizes +
                                        "\nElementSpacing = 0.75 1.5 2.25\nElementType = MET_SHORT\nBinaryData = True\nElementByteOrderMSB = True\n"
                                        "ElementDataFile = LOCAL\n" + int16_bytes(v, true));
  write_text(folder / "tail.raw", "some leading bytes" + int16_bytes(v, false));
  write_text(folder / "tail.mhd", "ObjectType = Image\nNDims = 3\nDimSize = " + sizes +
                                       "\nElementSpacing = 0.75 1.5 2.25\nElementType = MET_SHORT\nHeaderSize = -1\nElementDataFile = tail.raw\n");
  for (const char* name : {"big.nrrd", "detached.nhdr", "local.mha", "tail.mhd"}) files.push_back(folder / name);
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.filename().string());
    const Volume whole = read_volume(file);
    expect_same_voxels(whole, v);
    for (const std::uint64_t slab_bytes : {std::uint64_t{1}, std::uint64_t{9 * 6 * 2 * 4}, std::uint64_t{1} << 30}) {
      const Volume slabs = from_slabs(file, slab_bytes);
      expect_same_voxels(slabs, whole);
      expect_same_geometry(slabs.geometry(), whole.geometry(), 1e-12);
    }
  }
  // Text data and NIfTI are read whole.
  write_text(folder / "text.nrrd", "NRRD0004\ntype: short\ndimension: 3\nsizes: 1 1 1\nencoding: ascii\n\n7\n");
  EXPECT_FALSE(slab_readable(folder / "text.nrrd")) << "text data is read whole";
  write_volume(v, folder / "v.nii.gz");
  EXPECT_FALSE(slab_readable(folder / "v.nii.gz")) << "NIfTI is read whole";
}

TEST(Slabs, CompressedStreamsAreInflatedAsTheyGo) {
  const fs::path folder = fresh_folder("slabs_deflate");
  ImageGeometry g = test_geometry();
  g.size = {20, 17, 13};
  const Volume v = ramp<std::int16_t>(g, 11, -400);
  const std::string raw = int16_bytes(v, false);
  const std::string header = "NRRD0004\ntype: short\ndimension: 3\nsizes: 20 17 13\nspacings: 0.75 1.5 2.25\nendian: little\nencoding: gzip\n\n";
  write_text(folder / "gzip.nrrd", header + deflated(raw, 15 + 16));
  const std::string zlib = deflated(raw, 15);
  write_text(folder / "zlib.mha", "ObjectType = Image\nNDims = 3\nDimSize = 20 17 13\nElementSpacing = 0.75 1.5 2.25\nElementType = MET_SHORT\n"
                                      "BinaryData = True\nCompressedData = True\nCompressedDataSize = " + std::to_string(zlib.size()) +
                                      "\nElementDataFile = LOCAL\n" + zlib);
  for (const char* name : {"gzip.nrrd", "zlib.mha"}) {
    SCOPED_TRACE(name);
    expect_same_voxels(from_slabs(folder / name, 20 * 17 * 2 * 3), read_volume(folder / name));
  }
  // Cut short, or damaged in the middle: refused naming the file, after the slabs before the damage.
  const std::string whole = header + deflated(raw, 15 + 16);
  write_text(folder / "cut.nrrd", whole.substr(0, whole.size() / 2));
  std::string damaged = whole;
  for (std::size_t i = header.size() + (whole.size() - header.size()) / 3; i < header.size() + (whole.size() - header.size()) / 3 + 40; ++i) damaged[i] = '\x55';
  write_text(folder / "damaged.nrrd", damaged);
  write_text(folder / "short.mhd", "ObjectType = Image\nNDims = 3\nDimSize = 20 17 13\nElementType = MET_SHORT\nElementDataFile = short.raw\n");
  write_text(folder / "short.raw", raw.substr(0, raw.size() - 100));
  for (const char* name : {"cut.nrrd", "damaged.nrrd", "short.mhd"}) {
    SCOPED_TRACE(name);
    const fs::path file = folder / name;
    std::int64_t delivered = 0;
    expect_error([&] { read_volume_slabs(file, 20 * 17 * 2, [&](std::int64_t, const Volume& slab) { delivered += slab.geometry().size[2]; }); },
                 ErrorCode::BadData, file.string(), "");
    EXPECT_LT(delivered, 13);
  }
}

TEST(RealData, SkullIs64CubedFloat) {
  const Volume skull = read_volume(kTestData / "skull_2.9.inr");
  EXPECT_EQ(skull.type(), ScalarType::Float32);
  EXPECT_EQ(skull.geometry().size, (std::array<std::int64_t, 3>{64, 64, 64}));
  EXPECT_NEAR(skull.geometry().spacing_mm.x, 3.94305, 1e-5);
  EXPECT_NEAR(skull.geometry().spacing_mm.y, 3.94305, 1e-5);
  EXPECT_NEAR(skull.geometry().spacing_mm.z, 3.65079, 1e-5);
  const VolumeSummary s = summarize(skull, VoxelMeaning::Auto);
  EXPECT_FALSE(s.is_label_map);
  EXPECT_LT(s.min, 2.9);
  EXPECT_GT(s.max, 2.9);
  EXPECT_NO_THROW(check_isovalue(skull, 2.9, "skull"));
}

TEST(RealData, LiverIsUint8WithFiveLabels) {
  const Volume liver = read_volume(kTestData / "liver.inr.gz");
  EXPECT_EQ(liver.type(), ScalarType::UInt8);
  EXPECT_EQ(liver.geometry().size, (std::array<std::int64_t, 3>{438, 353, 165}));
  EXPECT_NEAR(liver.geometry().spacing_mm.x, 0.617188, 1e-6);
  EXPECT_NEAR(liver.geometry().spacing_mm.z, 1.33333, 1e-5);
  const VolumeSummary s = summarize(liver, VoxelMeaning::Auto);
  ASSERT_TRUE(s.is_label_map);
  std::vector<std::int64_t> values;
  std::int64_t total = 0;
  for (const LabelInfo& l : s.labels) {
    values.push_back(l.value);
    total += l.voxels;
    if (l.value != 0) {
      EXPECT_GE(l.components, 1) << "label " << l.value;
    }
  }
  EXPECT_EQ(values, (std::vector<std::int64_t>{0, 84, 85, 127, 255}));
  EXPECT_EQ(total, liver.voxel_count());
}

// ----------------------------------------------------------------------------------------- bad input

TEST(BadInput, MissingFile) {
  expect_error([] { read_volume("/nonexistent/scan.nrrd"); }, ErrorCode::NoInput, "/nonexistent/scan.nrrd", "no such file");
}

TEST(BadInput, UnknownExtension) {
  const fs::path path = fresh_folder("ext") / "scan.xyz";
  write_text(path, "hello");
  expect_error([&] { read_volume(path); }, ErrorCode::BadData, path.string(), "unknown image format");
}

TEST(BadInput, TruncatedInr) {
  const fs::path path = fresh_folder("trunc_inr") / "cut.inr";
  write_volume(ramp<float>(test_geometry(), 1, 0), path);
  fs::resize_file(path, fs::file_size(path) - 10);
  expect_error([&] { read_volume(path); }, ErrorCode::BadData, path.string(), "truncated");
}

TEST(BadInput, TruncatedInrGz) {
  const fs::path folder = fresh_folder("trunc_inrgz");
  const fs::path path = folder / "cut.inr.gz";
  write_volume(ramp<float>(test_geometry(), 1, 0), path);
  fs::resize_file(path, fs::file_size(path) / 2);
  expect_error([&] { read_volume(path); }, ErrorCode::BadData, path.string(), "truncated");
}

class TruncatedItk : public ::testing::TestWithParam<const char*> {};

TEST_P(TruncatedItk, IsRefused) {
  const fs::path path = fresh_folder(std::string("trunc") + (GetParam() + 1)) / (std::string("cut") + GetParam());
  ImageGeometry g = test_geometry();
  g.size = {40, 40, 40};
  // Uncompressed so the cut removes voxels, not just a compressed tail. NRRD and MHA written by ITK are
  // compressed; hand-write their headers instead.
  const Volume v = ramp<float>(g, 1, 0);
  std::string header;
  if (std::string(GetParam()) == ".nrrd")
    header = "NRRD0004\ntype: float\ndimension: 3\nsizes: 40 40 40\nencoding: raw\nendian: little\n\n";
  else
    header = "ObjectType = Image\nNDims = 3\nDimSize = 40 40 40\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n";
  std::ofstream out(path, std::ios::binary);
  out << header;
  out.write(static_cast<const char*>(v.data()), 40 * 40 * 20 * 4);  // half of the voxels
  out.close();
  expect_error([&] { read_volume(path); }, ErrorCode::BadData, path.string(), "truncated file");
}

INSTANTIATE_TEST_SUITE_P(Formats, TruncatedItk, ::testing::Values(".nrrd", ".mha"),
                         [](const auto& info) { return std::string(info.param + 1); });

TEST(BadInput, TruncatedNifti) {
  const fs::path path = fresh_folder("trunc_nii") / "cut.nii";
  ImageGeometry g = test_geometry();
  g.size = {40, 40, 40};
  write_volume(ramp<float>(g, 1, 0), path);
  fs::resize_file(path, fs::file_size(path) / 2);
  expect_error([&] { read_volume(path); }, ErrorCode::BadData, path.string(), "truncated file");
  const fs::path gz = path.parent_path() / "cut.nii.gz";
  write_volume(ramp<float>(g, 1, 0), gz);
  fs::resize_file(gz, fs::file_size(gz) / 2);
  expect_error([&] { read_volume(gz); }, ErrorCode::BadData, gz.string(), "truncated file");
}

TEST(BadInput, TruncatedCompressedMetaImage) {
  const fs::path path = fresh_folder("trunc_mha_gz") / "cut.mha";
  ImageGeometry g = test_geometry();
  g.size = {40, 40, 40};
  write_volume(ramp<float>(g, 1, 0), path);  // ITK compresses
  fs::resize_file(path, fs::file_size(path) - 100);
  expect_error([&] { read_volume(path); }, ErrorCode::BadData, path.string(), "truncated file");
}

TEST(BadInput, AbsurdSizeRefusedBeforeAllocating) {
  const fs::path folder = fresh_folder("absurd");
  const fs::path inr = folder / "huge.inr";
  std::string header = "#INRIMAGE-4#{\nXDIM=100000\nYDIM=100000\nZDIM=100000\nVDIM=1\nTYPE=float\nPIXSIZE=32 bits\nCPU=decm\nVX=1\nVY=1\nVZ=1\n";
  header.append(256 - header.size() - 4, '\n');
  write_text(inr, header + "##}\n");
  expect_error([&] { read_volume(inr); }, ErrorCode::BadData, inr.string(), "100000x100000x100000");
  const fs::path nrrd = folder / "huge.nrrd";
  write_text(nrrd, "NRRD0004\ntype: float\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\nendian: little\n\n");
  expect_error([&] { read_volume(nrrd); }, ErrorCode::BadData, nrrd.string(), "more than");
}

TEST(BadInput, ZeroAndNegativeSpacing) {
  const fs::path folder = fresh_folder("spacing");
  for (const char* vx : {"0", "-2.5"}) {
    const fs::path inr = folder / (std::string("s") + vx + ".inr");
    std::string header = std::string("#INRIMAGE-4#{\nXDIM=2\nYDIM=2\nZDIM=2\nVDIM=1\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nCPU=decm\nVX=") + vx + "\nVY=1\nVZ=1\n";
    header.append(256 - header.size() - 4, '\n');
    write_text(inr, header + "##}\n" + std::string(8, '\1'));
    expect_error([&] { read_volume(inr); }, ErrorCode::BadData, inr.string(), "spacing");
    const fs::path nrrd = folder / (std::string("s") + vx + ".nrrd");
    write_text(nrrd, std::string("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: 1 ") + vx +
                         " 1\nencoding: raw\n\n" + std::string(8, '\1'));
    expect_error([&] { read_volume(nrrd); }, ErrorCode::BadData, nrrd.string(), "spacing");
  }
}

// teem formats its parse errors into buffers of about a kilobyte: an overlong field line aborted the
// process ("buffer overflow detected"). Each such field is refused in one line; a long comment or
// key/value pair is read as before.
TEST(BadInput, OverlongNrrdFieldLineIsRefusedNotACrash) {
  const fs::path folder = fresh_folder("nrrd_long");
  const std::string x(975, 'x'), body(8, '\1');
  const std::map<std::string, std::string> fields = {{"type", "type: " + x},
                                                     {"kinds", "kinds: " + x + " domain domain"},
                                                     {"units", "units: \"" + x + "\" \"mm\" \"mm\""},
                                                     {"datafile", "data file: " + x}};
  for (const auto& [name, line] : fields) {
    const fs::path path = folder / (name + ".nrrd");
    const std::string type = name == "type" ? "" : "type: uchar\n";
    write_text(path, "NRRD0004\n" + type + "dimension: 3\nsizes: 2 2 2\n" + line + "\nencoding: raw\n\n" + body);
    expect_error([&] { read_volume(path); }, ErrorCode::BadData, path.string(), "is longer than 512 characters");
  }
  const fs::path kept = folder / "comments.nrrd";
  write_text(kept, "NRRD0004\n# " + std::string(5000, 'c') + "\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nnote:=" + std::string(5000, 'v') +
                       "\nencoding: raw\n\n" + body);
  EXPECT_EQ(read_volume(kept).value(7), 1);
}

// NRRD fields that teem and ITK took in silence or mangled, each refused naming the field: sizes that are
// not positive integers (-20: "axis 1 size is zero!"; 2^63 - 1, 23 digits and 2^40 wrapped or skipped the
// memory guard), a NaN spacing (read as 1 mm), a byte skip below -1 (shifted the voxels). -1 and finite
// spacings still read.
TEST(BadInput, NrrdFieldsTheReaderWouldMangleAreRefused) {
  const fs::path folder = fresh_folder("nrrd_fields");
  const std::string body(8, '\1');
  const std::vector<std::pair<std::string, std::string>> bad = {{"sizes: 2 -20 2", "-20 is not a size"},
                                                                {"sizes: 9223372036854775807 1 1", "is not a size"},
                                                                {"sizes: 12345678901234567890123 1 1", "is not a size"},
                                                                {"sizes: 1099511627776 1 1", "is not a size"},
                                                                {"sizes: 2 2 2\nspacings: 1 nan 1", "axis 2 has no finite voxel spacing"},
                                                                {"sizes: 2 2 2\nbyte skip: -5", "-5 is not a byte skip"}};
  int n = 0;
  for (const auto& [fields, says] : bad) {
    const fs::path path = folder / ("bad" + std::to_string(++n) + ".nrrd");
    write_text(path, "NRRD0004\ntype: uchar\ndimension: 3\n" + fields + "\nencoding: raw\n\n" + body);
    expect_error([&] { read_volume(path); }, ErrorCode::BadData, path.string(), says);
  }
  const fs::path good = folder / "good.nrrd";
  write_text(good, "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: 1 0.5 2\nbyte skip: -1\nencoding: raw\n\n" + body);
  EXPECT_EQ(read_volume(good).geometry().spacing_mm.y, 0.5);
}

// NIfTI headers that niftilib and ITK accept in silence or abort on, each refused in one line: a NaN in the
// sform (vnl aborted the process) or the qform, a spacing of 0 or NaN (read as 1 mm), a bit depth that
// disagrees with the datatype (3/4 of a float32 buffer never read), a .nii without NIfTI's magic (read as
// Analyze 7.5).
TEST(BadInput, DamagedNiftiHeaderIsRefusedNotACrash) {
  const fs::path folder = fresh_folder("nifti_header");
  const fs::path good = folder / "good.nii";
  write_volume(ramp<float>(test_geometry(), 1, 0), good);
  std::string bytes;
  {
    std::ifstream in(good, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto put = [](std::string& b, std::size_t at, const void* value, std::size_t n) { b.replace(at, n, static_cast<const char*>(value), n); };
  const float nan = std::numeric_limits<float>::quiet_NaN(), zero = 0;
  const std::int16_t one = 1, bitpix8 = 8;
  struct Damage {
    const char* name;
    std::function<void(std::string&)> apply;
    const char* says;
  };
  const std::vector<Damage> damages = {
      {"sform_nan", [&](std::string& b) { put(b, 254, &one, 2); put(b, 280 + 12, &nan, 4); }, "sform orientation"},
      {"qform_nan", [&](std::string& b) { put(b, 252, &one, 2); put(b, 256, &nan, 4); }, "qform orientation"},
      {"pixdim_zero", [&](std::string& b) { put(b, 76 + 4 * 2, &zero, 4); }, "voxel spacing"},
      {"pixdim_nan", [&](std::string& b) { put(b, 76 + 4 * 1, &nan, 4); }, "voxel spacing"},
      {"bitpix", [&](std::string& b) { put(b, 72, &bitpix8, 2); }, "bitpix 8"},
      {"magic", [&](std::string& b) { put(b, 344, "xyz", 4); }, "no NIfTI-1 magic"}};
  for (const Damage& d : damages) {
    std::string damaged = bytes;
    d.apply(damaged);
    const fs::path path = folder / (std::string(d.name) + ".nii");
    write_text(path, damaged);
    expect_error([&] { read_volume(path); }, ErrorCode::BadData, path.string(), d.says);
  }
  EXPECT_EQ(read_volume(good).geometry().size, test_geometry().size);
}

// ------------------------------------------------------------------- claims the data cannot hold (row 13)

// In memory: a scratch file shared by the tests raced when ctest ran two of them at once.
std::string gzip_bytes(const std::string& data) { return deflated(data, 15 + 16); }  // windowBits + 16: a gzip wrapper

std::string inr_header(const std::string& dims) {
  std::string header = "#INRIMAGE-4#{\n" + dims + "\nVDIM=1\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nCPU=decm\nVX=1\nVY=1\nVZ=1\n";
  header.append(256 - header.size() - 4, '\n');
  return header + "##}\n";
}

// Reads `path` with its address space capped at 1 GiB and the memory guard set far above what the header
// claims, and exits: 0 when refused as bad data (the error's text on stderr), 3 when a reader allocated the
// claimed 8 GB before finding the data short and died of bad_alloc.
[[noreturn]] void read_with_1_gib_and_exit(const fs::path& path) {
  const rlimit cap{std::uint64_t{1} << 30, std::uint64_t{1} << 30};
  setrlimit(RLIMIT_AS, &cap);
  ReadOptions options;
  options.max_bytes = std::uint64_t{1} << 40;
  try {
    read_volume(path, options);
  } catch (const Error& e) {
    std::cerr << e.what() << std::endl;
    std::_Exit(e.code() == ErrorCode::BadData ? 0 : 1);
  } catch (const std::exception& e) {
    std::cerr << e.what() << std::endl;
    std::_Exit(3);
  }
  std::_Exit(2);
}

// In a child process (a death test), so that the cap and a failure stay there.
void expect_refused_in_1_gib(const fs::path& path, const std::string& says) {
  if (::test_support::kAddressSanitizer) GTEST_SKIP() << "AddressSanitizer's shadow memory does not fit a 1 GiB address space";
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(read_with_1_gib_and_exit(path), ::testing::ExitedWithCode(0), says) << path;
}

// A header claiming 2000^3 uint8 voxels (8 GB) over 8 KB of data, in every encoding and layout: teem and
// the INR reader allocated (and touched) all of it before finding the file short.
TEST(BadInput, HeaderClaimingMoreThanItsDataHoldsIsRefusedBeforeAllocating) {
  const fs::path folder = fresh_folder("claims");
  const std::string data(8192, '\1'), nrrd = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2000 2000 2000\n";
  write_text(folder / "raw.nrrd", nrrd + "encoding: raw\n\n" + data);
  write_text(folder / "gzip.nrrd", nrrd + "encoding: gzip\n\n" + gzip_bytes(data));
  std::string text;
  while (text.size() < data.size()) text += "1 ";
  write_text(folder / "text.nrrd", nrrd + "encoding: ascii\n\n" + text);
  write_text(folder / "hex.nrrd", nrrd + "encoding: hex\n\n" + std::string(16384, '0'));
  write_text(folder / "skipped.nrrd", nrrd + "encoding: raw\nbyte skip: 4096\n\n" + data);
  write_text(folder / "detached.nhdr", nrrd + "encoding: raw\ndata file: detached.raw\n\n");
  write_text(folder / "detached.raw", data);
  write_text(folder / "detached_gzip.nhdr", nrrd + "encoding: gzip\ndata file: detached.raw.gz\n\n");
  write_text(folder / "detached.raw.gz", gzip_bytes(data));
  write_text(folder / "big.inr", inr_header("XDIM=2000\nYDIM=2000\nZDIM=2000") + data);
  write_text(folder / "big.inr.gz", gzip_bytes(inr_header("XDIM=2000\nYDIM=2000\nZDIM=2000") + data));
  const std::string mha = "ObjectType = Image\nNDims = 3\nDimSize = 2000 2000 2000\nElementType = MET_UCHAR\n";
  write_text(folder / "raw.mha", mha + "ElementDataFile = LOCAL\n" + data);
  const std::string zlib_data = gzip_bytes(data);
  write_text(folder / "compressed.mha", mha + "CompressedData = True\nCompressedDataSize = " + std::to_string(zlib_data.size()) +
                                            "\nElementDataFile = LOCAL\n" + zlib_data);
  for (const char* name : {"raw.nrrd", "gzip.nrrd", "text.nrrd", "hex.nrrd", "skipped.nrrd", "detached.nhdr", "detached_gzip.nhdr", "big.inr",
                           "big.inr.gz", "raw.mha"})
    expect_refused_in_1_gib(folder / name, "truncated file: the header announces 8000000000 bytes of voxels");
  expect_refused_in_1_gib(folder / "compressed.mha", "compressed data holds only 8192 of the 8000000000 bytes");
  expect_error([&] { read_volume(folder / "raw.nrrd"); }, ErrorCode::BadData, (folder / "raw.nrrd").string(), "the file holds 8192");
  expect_error([&] { read_volume(folder / "skipped.nrrd"); }, ErrorCode::BadData, (folder / "skipped.nrrd").string(), "the file holds 4096");
  expect_error([&] { read_volume(folder / "gzip.nrrd"); }, ErrorCode::BadData, (folder / "gzip.nrrd").string(), "deflate expands at most 1032:1");
}

// The same layouts with the data that is there still read, voxel for voxel.
TEST(BadInput, DetachedListedAndEncodedDataStillRead) {
  const fs::path folder = fresh_folder("layouts");
  ImageGeometry g;
  g.size = {4, 3, 5};
  const Volume reference = ramp<std::uint8_t>(g, 2, 1);
  const std::string data(static_cast<const char*>(reference.data()), 60);
  std::string hex, text;
  for (unsigned char c : data) {
    const char* digits = "0123456789abcdef";
    hex += {digits[c >> 4], digits[c & 15]};
    text += std::to_string(c) + " ";
  }
  const std::string nrrd = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 3 5\n";
  const std::string mha = "ObjectType = Image\nNDims = 3\nDimSize = 4 3 5\nElementType = MET_UCHAR\n";
  write_text(folder / "all.raw", data);
  write_text(folder / "all.raw.gz", gzip_bytes(data));
  std::string list;
  for (int k = 0; k < 5; ++k) {
    write_text(folder / ("slice" + std::to_string(k + 1) + ".raw"), data.substr(12 * static_cast<std::size_t>(k), 12));
    list += "slice" + std::to_string(k + 1) + ".raw\n";
  }
  write_text(folder / "gzip.nrrd", nrrd + "encoding: gzip\n\n" + gzip_bytes(data));
  write_text(folder / "hex.nrrd", nrrd + "encoding: hex\n\n" + hex + "\n");
  write_text(folder / "text.nrrd", nrrd + "encoding: ascii\n\n" + text + "\n");
  write_text(folder / "skip.nrrd", nrrd + "encoding: raw\nbyte skip: -1\n\n" + "junk" + data);
  write_text(folder / "one.nhdr", nrrd + "encoding: raw\ndata file: all.raw\n\n");
  write_text(folder / "list.nhdr", nrrd + "encoding: raw\ndata file: LIST\n" + list);
  write_text(folder / "pattern.nhdr", nrrd + "encoding: raw\ndata file: slice%d.raw 1 5 1\n\n");
  write_text(folder / "one.mhd", mha + "ElementDataFile = all.raw\n");
  write_text(folder / "gz.mhd", mha + "CompressedData = True\nElementDataFile = all.raw.gz\n");
  write_text(folder / "only.raw.gz", gzip_bytes(data));
  write_text(folder / "gz_fallback.mhd", mha + "ElementDataFile = only.raw\n");  // MetaIO tries .gz
  write_text(folder / "list.mha", mha + "ElementDataFile = LIST\n" + list);
  write_text(folder / "pattern.mha", mha + "ElementDataFile = slice%d.raw 1 5 1\n");
  write_text(folder / "end.mhd", mha + "HeaderSize = -1\nElementDataFile = skip.nrrd\n");
  for (const char* name : {"gzip.nrrd", "hex.nrrd", "text.nrrd", "skip.nrrd", "one.nhdr", "list.nhdr", "pattern.nhdr", "one.mhd", "gz.mhd", "gz_fallback.mhd", "list.mha",
                           "pattern.mha", "end.mhd"}) {
    SCOPED_TRACE(name);
    expect_same_voxels(read_volume(folder / name), reference);
  }
}

// ------------------------------------------------------------------------- cut compressed streams (row 5)

// MetaIO inflated a zlib stream cut short as far as it went and left the rest zero, with exit 0 and no word
// (241 of 895 voxels meshed). The cut is refused whether CompressedDataSize was adjusted to it or not; a
// .nii.gz and an .inr.gz cut in their checksum, and a .nrrd cut at 2/3, are refused too.
TEST(BadInput, CutCompressedStreamIsRefused) {
  const fs::path folder = fresh_folder("cut_streams");
  ImageGeometry g = test_geometry();
  g.size = {30, 30, 30};
  const Volume v = ramp<float>(g, 1, 0);
  write_volume(v, folder / "good.mha");
  const std::string mha = file_bytes(folder / "good.mha");
  const std::size_t data_at = mha.find("ElementDataFile = LOCAL\n") + std::strlen("ElementDataFile = LOCAL\n");
  const std::size_t size_at = mha.find("CompressedDataSize = ");
  ASSERT_NE(size_at, std::string::npos);
  const std::size_t size_end = mha.find('\n', size_at);
  const std::size_t stream = mha.size() - data_at, cut = stream * 2 / 3;
  std::string honest = mha.substr(0, data_at + cut);
  honest.replace(size_at, size_end - size_at, "CompressedDataSize = " + std::to_string(cut));
  write_text(folder / "honest.mha", honest);
  write_text(folder / "claims_more.mha", mha.substr(0, data_at + cut));
  std::string no_size = mha.substr(0, data_at + cut);
  no_size.erase(size_at, size_end - size_at + 1);
  write_text(folder / "no_size.mha", no_size);
  expect_error([&] { read_volume(folder / "honest.mha"); }, ErrorCode::BadData, (folder / "honest.mha").string(), "compressed data ends early");
  expect_error([&] { read_volume(folder / "claims_more.mha"); }, ErrorCode::BadData, (folder / "claims_more.mha").string(), "truncated file");
  expect_error([&] { read_volume(folder / "no_size.mha"); }, ErrorCode::BadData, (folder / "no_size.mha").string(), "needs a CompressedDataSize");
  std::string flipped = mha;
  flipped[data_at + stream / 2] = static_cast<char>(flipped[data_at + stream / 2] ^ 0x55);
  write_text(folder / "flipped.mha", flipped);
  expect_error([&] { read_volume(folder / "flipped.mha"); }, ErrorCode::BadData, (folder / "flipped.mha").string(), "compressed data");
  expect_same_voxels(read_volume(folder / "good.mha"), v);

  for (const char* name : {"checksum_cut.nii.gz", "checksum_cut.inr.gz"}) {
    const fs::path path = folder / name;
    write_volume(v, path);
    fs::resize_file(path, fs::file_size(path) - 8);
    expect_error([&] { read_volume(path); }, ErrorCode::BadData, path.string(), "compressed data ends early");
  }
  const fs::path nrrd = folder / "cut.nrrd";
  write_volume(v, nrrd);  // ITK compresses
  fs::resize_file(nrrd, fs::file_size(nrrd) * 2 / 3);
  expect_error([&] { read_volume(nrrd); }, ErrorCode::BadData, nrrd.string(), "cannot read voxels");
}

// ------------------------------------------------------------------------ missing data files (row 20)

// A data file the header names that is not there is a missing input (exit 66), named; MetaIO printed
// "cannot open slice" and left the slice zero, teem said "couldn't open" (exit 65).
TEST(BadInput, MissingDataFileIsNoInputNamingIt) {
  const fs::path folder = fresh_folder("missing_data");
  write_text(folder / "slice1.raw", std::string(4, '\1'));
  const std::string mha = "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n";
  const std::string nrrd = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n";
  const std::vector<std::pair<std::string, std::string>> headers = {
      {"list.mha", mha + "ElementDataFile = LIST\nslice1.raw\nslice2.raw\n"},
      {"pattern.mha", mha + "ElementDataFile = slice%d.raw 1 2 1\n"},
      {"detached.mhd", mha + "ElementDataFile = detached.raw\n"},
      {"detached.nhdr", nrrd + "data file: detached.raw\n\n"},
      {"list.nhdr", nrrd + "data file: LIST\nslice1.raw\nslice2.raw\n"},
      {"pattern.nhdr", nrrd + "data file: slice%d.raw 1 2 1\n\n"}};
  for (const auto& [name, text] : headers) {
    write_text(folder / name, text);
    const std::string missing = name.find("detached") != std::string::npos ? "detached.raw" : "slice2.raw";
    const fs::path header = folder / name;  // a structured binding cannot be captured in C++17 (clang refuses)
    expect_error([&] { read_volume(header); }, ErrorCode::NoInput, header.string(), "data file " + (folder / missing).string() + " is missing");
  }
}

// ------------------------------------------------------------- library noise instead of one line (row 19)

// Each damaged header is one Error naming the file, and nothing reaches stderr: MetaIO printed five lines
// for a DimSize it could not parse ("ElementType required and not defined", ...), niftilib
// "** ERROR: nifti_convert_nhdr2nim: bad dim[0]".
void expect_quiet_error(const fs::path& path, ErrorCode code, const std::string& fragment) {
  ::testing::internal::CaptureStderr();
  expect_error([&] { read_volume(path); }, code, path.string(), fragment);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "") << path;
}

TEST(BadInput, DamagedMetaImageHeaderIsOneErrorAndNoLibraryOutput) {
  const fs::path folder = fresh_folder("metaimage_header");
  const std::string body(8, '\1');
  const std::vector<std::tuple<std::string, std::string, std::string>> bad = {
      {"dimsize", "NDims = 3\nDimSize = 2 x 2\n", "x is not a size"},
      {"dimsize_short", "NDims = 3\nDimSize = 2 2\n", "needs 3 sizes"},
      {"dimsize_first", "DimSize = 2 2 2\nNDims = 3\n", "comes before NDims"},
      {"spacing_nan", "NDims = 3\nDimSize = 2 2 2\nElementSpacing = nan 1 1\n", "nan is not a finite number"},
      {"offset_nan", "NDims = 3\nDimSize = 2 2 2\nOffset = 0 nan 0\n", "nan is not a finite number"},
      {"matrix_short", "NDims = 3\nDimSize = 2 2 2\nTransformMatrix = 1 0 0 0 1 0\n", "needs 9 numbers"},
      {"empty_value", "NDims = 3\nDimSize =\n2 2 2\n", "no value"},
      {"header_size", "NDims = 3\nDimSize = 2 2 2\nHeaderSize = -5\n", "is not a header size"},
      {"zero_step", "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = s%d.raw 1 2\n", "step between slice numbers must be positive"},
      {"format", "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = s%s.raw 1 2 1\n", "is not a file name pattern"},
      // MetaIO's strcpy of a 300-character name overflowed its 255-character record (found by the fuzz target).
      {"long_name", "NDims = 3\nDimSize = 2 2 2\n" + std::string(300, 'C') + " = 1\n", "field name of 301 characters"}};
  for (const auto& [name, fields, says] : bad) {
    const fs::path path = folder / (name + ".mha");
    const bool has_data_file = fields.find("ElementDataFile") != std::string::npos;
    write_text(path, "ObjectType = Image\n" + fields + (has_data_file ? "" : "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n") + body);
    expect_quiet_error(path, ErrorCode::BadData, says);
  }
  const fs::path no_type = folder / "no_type.mha";
  write_text(no_type, "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementDataFile = LOCAL\n" + body);
  expect_quiet_error(no_type, ErrorCode::BadData, "lacks ElementType");
}

TEST(BadInput, DamagedNiftiHeaderIsOneErrorAndNoLibraryOutput) {
  const fs::path folder = fresh_folder("nifti_quiet");
  const fs::path good = folder / "good.nii";
  write_volume(ramp<float>(test_geometry(), 1, 0), good);
  const std::string bytes = file_bytes(good);
  const auto with = [&](std::size_t at, std::int16_t value) {
    std::string b = bytes;
    b.replace(at, 2, reinterpret_cast<const char*>(&value), 2);
    return b;
  };
  const std::int16_t nine = 9, minus_three = -3, type_three = 3, zero = 0;
  const float inside = 100;
  std::string offset = bytes;
  offset.replace(108, 4, reinterpret_cast<const char*>(&inside), 4);
  std::string magic = bytes;
  magic.replace(344, 4, "xyz", 4);
  // An sform value of -2e38 kept ITK's single-precision SVD of the orientation busy for good (found by the
  // nifti fuzz target); a voxel of 1e12 mm is as far beyond any scanner.
  const auto with_float = [](std::string b, std::size_t at, float value) {
    b.replace(at, 4, reinterpret_cast<const char*>(&value), 4);
    return b;
  };
  const std::int16_t sform_scanner = 1;
  std::string huge_sform = with_float(bytes, 296, -2.04e38f);  // srow_y[0]
  huge_sform.replace(254, 2, reinterpret_cast<const char*>(&sform_scanner), 2);
  const std::vector<std::tuple<std::string, std::string, std::string>> bad = {
      {"sform.nii", huge_sform, "the sform (srow_x, srow_y, srow_z) holds -2.04e+38 mm"},
      {"pixdim.nii", with_float(bytes, 80, 1e12f), "the voxel spacing (pixdim 1-3) holds 1e+12 mm"},
      {"dim0.nii", with(40, nine), "9 dimensions"},        {"dim1.nii", with(42, minus_three), "axis 1 (dim[1]) is -3"},
      {"dim3.nii", with(46, zero), "axis 3 (dim[3]) is 0"}, {"datatype.nii", with(70, type_three), "datatype 3 is not a NIfTI voxel type"},
      {"offset.nii", offset, "vox_offset 100 lies inside the header"}, {"magic.nii", magic, "no NIfTI-1 magic"}};
  for (const auto& [name, damaged, says] : bad) {
    write_text(folder / name, damaged);
    expect_quiet_error(folder / name, ErrorCode::BadData, says);
  }
  const fs::path gz = folder / "magic.nii.gz";
  write_text(gz, gzip_bytes(magic));
  expect_quiet_error(gz, ErrorCode::BadData, "no NIfTI-1 magic");
}

TEST(BadInput, NonOrthonormalDirection) {
  const fs::path path = fresh_folder("direction") / "skew.nrrd";
  write_text(path, "NRRD0004\ntype: uchar\ndimension: 3\nspace: left-posterior-superior\nsizes: 2 2 2\n"
                   "space directions: (1,0,0) (0.5,1,0) (0,0,1)\nencoding: raw\n\n" + std::string(8, '\1'));
  expect_error([&] { read_volume(path); }, ErrorCode::BadData, path.string(), "not orthonormal");
}

TEST(BadInput, NaNVoxels) {
  const fs::path folder = fresh_folder("nan");
  Volume v = ramp<float>(test_geometry(), 1, 0);
  std::get<VoxelBuffer<float>>(v.storage())[17] = std::numeric_limits<float>::quiet_NaN();
  for (const char* ext : {".inr", ".nrrd", ".nii.gz", ".mha"}) {
    const fs::path path = folder / (std::string("nan") + ext);
    write_volume(v, path);
    expect_error([&] { read_volume(path); }, ErrorCode::BadData, path.string(), "NaN");
  }
}

TEST(BadInput, DicomFolderWithSeveralSeriesListsThem) {
  const fs::path folder = fresh_folder("dicom_two");
  DicomWriteOptions a, b;
  a.series_uid = "1.2.826.0.1.3680043.2.1125.1";
  a.series_description = "first";
  b.series_uid = "1.2.826.0.1.3680043.2.1125.2";
  b.series_description = "second";
  write_dicom_series(ramp<std::int16_t>(test_geometry(), 1, 0), folder / "a", a);
  write_dicom_series(ramp<std::int16_t>(test_geometry(), 2, 0), folder / "b", b);
  const fs::path both = folder / "both";
  fs::create_directory(both);
  for (const char* sub : {"a", "b"})
    for (const auto& f : fs::directory_iterator(folder / sub)) fs::rename(f.path(), both / (std::string(sub) + f.path().filename().string()));
  expect_error([&] { read_volume(both); }, ErrorCode::InvalidArgument, both.string(), a.series_uid);
  expect_error([&] { read_volume(both); }, ErrorCode::InvalidArgument, both.string(), b.series_uid);
  ReadOptions pick;
  pick.dicom_series_uid = b.series_uid;
  const Volume chosen = read_volume(both, pick);
  EXPECT_EQ(chosen.value(5), 10);
  pick.dicom_series_uid = "1.2.3.4";
  expect_error([&] { read_volume(both, pick); }, ErrorCode::InvalidArgument, both.string(), "no DICOM series with UID 1.2.3.4");
}

TEST(BadInput, DicomSlicesOfDifferentSizes) {
  const fs::path folder = fresh_folder("dicom_sizes");
  DicomWriteOptions same;
  same.series_uid = "1.2.826.0.1.3680043.2.1125.7";
  ImageGeometry small = test_geometry();
  small.size = {6, 5, 2};
  small.origin_mm = small.index_to_world({0, 0, 4});  // slices continue the first series
  write_dicom_series(ramp<std::int16_t>(test_geometry(), 1, 0), folder / "a", same);
  write_dicom_series(ramp<std::int16_t>(small, 1, 0), folder / "b", same);
  for (const auto& f : fs::directory_iterator(folder / "b")) fs::rename(f.path(), folder / "a" / ("b" + f.path().filename().string()));
  expect_error([&] { read_volume(folder / "a"); }, ErrorCode::BadData, (folder / "a").string(), "slices of different sizes");
}

TEST(BadInput, EmptyFolderIsNotDicom) {
  const fs::path folder = fresh_folder("dicom_empty");
  expect_error([&] { read_volume(folder); }, ErrorCode::BadData, folder.string(), "no DICOM");
}

TEST(BadInput, AllZeroLabelMap) {
  const Volume zero(test_geometry(), ScalarType::UInt8);
  expect_error([&] { check_label_map(zero, "seg.nrrd"); }, ErrorCode::BadData, "seg.nrrd", "empty");
  expect_error([&] { check_label_map(ramp<float>(test_geometry(), 1, 0), "ct.nrrd"); }, ErrorCode::InvalidArgument,
               "ct.nrrd", "not a label map");
}

// A uint32 label of 2^31 or more does not fit the mesh's 32-bit signed labels: it ended as an internal
// error (exit 70, "cannot create std::vector larger than max_size()").
TEST(BadInput, LabelBeyondInt32IsRefused) {
  Volume big(test_geometry(), ScalarType::UInt32);
  std::get<VoxelBuffer<std::uint32_t>>(big.storage())[5] = 3000000000u;
  expect_error([&] { check_label_map(big, "seg.nrrd"); }, ErrorCode::BadData, "seg.nrrd", "label 3000000000 is outside");
  std::get<VoxelBuffer<std::uint32_t>>(big.storage())[5] = 2147483647u;
  check_label_map(big, "seg.nrrd");
}

TEST(BadInput, IsovalueOutsideRange) {
  const Volume v = ramp<float>(test_geometry(), 0.5, 1.0);  // values 1 .. 49
  EXPECT_NO_THROW(check_isovalue(v, 2.9, "ct.nrrd"));
  expect_error([&] { check_isovalue(v, 100, "ct.nrrd"); }, ErrorCode::InvalidArgument, "ct.nrrd", "outside the image's value range [1, 49]");
  expect_error([&] { check_isovalue(v, 1.0, "ct.nrrd"); }, ErrorCode::InvalidArgument, "ct.nrrd", "outside");
}

TEST(BadInput, FailedWriteLeavesNothing) {
  const fs::path folder = fresh_folder("failed_write");
  expect_error([&] { write_volume(ramp<float>(test_geometry(), 1, 0), folder / "out.mhd"); }, ErrorCode::InvalidArgument,
               (folder / "out.mhd").string(), "atomically");
  expect_error([&] { write_volume(ramp<float>(test_geometry(), 1, 0), folder / "missing" / "out.nrrd"); },
               ErrorCode::CannotCreateOutput, (folder / "missing" / "out.nrrd").string(), "does not exist");
  EXPECT_TRUE(fs::is_empty(folder));
}

// Issue 15, row 6: on a full disk `convert` left a short .nii, .nii.gz or .mha with exit 0 (ITK's NIfTI and
// MetaImage writers print the failure on stderr and report success). A file size limit makes writes fail as
// a full disk does (EFBIG, with SIGXFSZ ignored): each writer must throw CannotCreateOutput, print nothing
// and leave nothing.
class FullDisk : public ::testing::TestWithParam<const char*> {};

TEST_P(FullDisk, WriteFailsInOneLineAndLeavesNothing) {
  const fs::path folder = fresh_folder(std::string("full_disk") + std::to_string(std::hash<std::string>{}(GetParam())));
  const fs::path path = folder / (std::string("image") + GetParam());
  ImageGeometry g = test_geometry();
  g.size = {128, 128, 16};
  std::vector<float> noise(static_cast<std::size_t>(g.voxel_count()));
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> uniform(-1000, 1000);
  for (float& v : noise) v = uniform(rng);  // 1 MB that no compression brings under the limit
  const Volume volume(g, std::move(noise));
  testing::internal::CaptureStderr();
  {
    const test_support::FileSizeLimit limit(64 * 1024);
    expect_error([&] { write_volume(volume, path); }, ErrorCode::CannotCreateOutput, path.string(), "write");
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "") << "library text on stderr";
  EXPECT_TRUE(fs::is_empty(folder)) << "a short file or its temporary left behind";
  write_volume(volume, path);
  expect_same_voxels(read_volume(path), volume);
}

INSTANTIATE_TEST_SUITE_P(Formats, FullDisk, ::testing::Values(".nrrd", ".nii", ".nii.gz", ".mha", ".inr", ".inr.gz"),
                         [](const auto& info) {
                           std::string name = info.param + 1;
                           for (char& c : name)
                             if (c == '.') c = '_';
                           return name;
                         });

// ------------------------------------------------------------------------------------------- filters

TEST(Filters, CropKeepsWorldPositionsOfVoxels) {
  const Volume v = ramp<float>(test_geometry(), 1, 0);
  const IndexBox box{{1, 2, 1}, {5, 4, 3}};
  const Volume c = crop(v, box);
  EXPECT_EQ(c.geometry().size, (std::array<std::int64_t, 3>{4, 2, 2}));
  const Vec3 a = c.geometry().index_to_world({1, 1, 1}), b = v.geometry().index_to_world({2, 3, 2});
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], 1e-12);
  EXPECT_EQ(c.value(c.linear_index(1, 1, 1)), v.value(v.linear_index(2, 3, 2)));
}

TEST(Filters, PadSurroundsWithValueAndShiftsOrigin) {
  const Volume v = ramp<std::uint8_t>(test_geometry(), 1, 1);
  const Volume p = pad(v, 2, 0);
  EXPECT_EQ(p.geometry().size, (std::array<std::int64_t, 3>{11, 9, 8}));
  EXPECT_EQ(p.value(0), 0);
  EXPECT_EQ(p.value(p.linear_index(2, 2, 2)), v.value(0));
  const Vec3 a = p.geometry().index_to_world({2, 2, 2});
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], v.geometry().origin_mm[i], 1e-12);
}

TEST(Filters, CropToObjectEnclosesObjectWithMargin) {
  ImageGeometry g = test_geometry();
  g.size = {10, 10, 10};
  Volume v(g, ScalarType::UInt8);
  auto& voxels = std::get<VoxelBuffer<std::uint8_t>>(v.storage());
  voxels[static_cast<std::size_t>(v.linear_index(0, 4, 5))] = 3;  // touches the border at i = 0
  voxels[static_cast<std::size_t>(v.linear_index(2, 6, 5))] = 3;
  const Volume c = crop_to_object(v, 0, true, 1, 0);
  EXPECT_EQ(c.geometry().size, (std::array<std::int64_t, 3>{5, 5, 3}));
  const IndexBox inner = object_box(c, 0, true);
  EXPECT_EQ(inner.lo, (std::array<std::int64_t, 3>{1, 1, 1}));
  expect_error([&] { crop_to_object(Volume(g, ScalarType::UInt8), 0, true, 1, 0); }, ErrorCode::BadData, "crop_to_object", "no voxel");
}

TEST(Filters, GaussianSmoothingPreservesMassAndLowersPeak) {
  ImageGeometry g;
  g.size = {21, 21, 21};
  g.spacing_mm = {1, 1, 2};
  Volume v(g, ScalarType::Float32);
  std::get<VoxelBuffer<float>>(v.storage())[static_cast<std::size_t>(v.linear_index(10, 10, 10))] = 1000;
  const Volume s = gaussian_smooth(v, 1.5);
  EXPECT_EQ(s.type(), ScalarType::Float32);
  double sum = 0, peak = 0;
  for (std::int64_t n = 0; n < s.voxel_count(); ++n) {
    sum += s.value(n);
    peak = std::max(peak, s.value(n));
  }
  EXPECT_NEAR(sum, 1000, 10);
  EXPECT_LT(peak, 100);
  EXPECT_EQ(peak, s.value(s.linear_index(10, 10, 10)));
  // Physical sigma: the spread along z (2 mm voxels) is half as many voxels as along x.
  EXPECT_GT(s.value(s.linear_index(10, 10, 11)), s.value(s.linear_index(12, 10, 10)) * 0.9);
}

TEST(Filters, ResampleCoversSameExtent) {
  const Volume v = ramp<float>(test_geometry(), 1, 0);
  const Volume r = resample(v, {0.375, 0.75, 1.125}, Interpolation::Linear);
  EXPECT_EQ(r.geometry().size, (std::array<std::int64_t, 3>{13, 9, 7}));
  expect_same_geometry(ImageGeometry{r.geometry().size, {0.375, 0.75, 1.125}, v.geometry().origin_mm, v.geometry().direction},
                       r.geometry(), 1e-12);
  EXPECT_NEAR(r.value(r.linear_index(2, 2, 2)), v.value(v.linear_index(1, 1, 1)), 1e-4);
  const Volume labels = resample(ramp<std::uint8_t>(test_geometry(), 1, 0), {0.375, 0.75, 1.125}, Interpolation::Nearest);
  EXPECT_EQ(labels.type(), ScalarType::UInt8);
}

TEST(Filters, ConnectedComponentsPerLabel) {
  ImageGeometry g;
  g.size = {8, 8, 8};
  Volume v(g, ScalarType::UInt16);
  auto& voxels = std::get<VoxelBuffer<std::uint16_t>>(v.storage());
  const auto set = [&](int i, int j, int k, std::uint16_t value) { voxels[static_cast<std::size_t>(v.linear_index(i, j, k))] = value; };
  set(1, 1, 1, 7);
  set(1, 1, 2, 7);  // face neighbour: same component
  set(5, 5, 5, 7);  // a second component of label 7
  set(3, 3, 3, 9);
  set(4, 4, 4, 9);  // only a corner neighbour: two components with 6-connectivity, one with 26
  const Components six = connected_components(v);
  EXPECT_EQ(six.count_per_value.at(7), 2);
  EXPECT_EQ(six.count_per_value.at(9), 2);
  EXPECT_EQ(six.count_per_value.count(0), 0u);
  const Components full = connected_components(v, true);
  EXPECT_EQ(full.count_per_value.at(9), 1);
}

TEST(Filters, ComponentCountsWithoutIdsAreTheSame) {
  ImageGeometry g;
  g.size = {13, 11, 9};
  std::mt19937 random(3);
  std::vector<std::uint8_t> labels(static_cast<std::size_t>(g.voxel_count()));
  for (auto& l : labels) l = static_cast<std::uint8_t>(random() % 100 < 60 ? 0 : 1 + random() % 3);
  const Volume v(g, labels);
  for (const bool full : {false, true}) EXPECT_EQ(component_counts(v, full), connected_components(v, full).count_per_value);
}

// The runs' components against a flood fill from each voxel in scan order (which numbers components the
// same way): equal voxel by voxel, and the runs maximal rows of one value.
TEST(Filters, ComponentRunsAreTheComponentsOfAFloodFill) {
  ImageGeometry g;
  g.size = {17, 12, 9};
  std::mt19937 random(5);
  std::vector<std::uint8_t> labels(static_cast<std::size_t>(g.voxel_count()));
  for (auto& l : labels) l = static_cast<std::uint8_t>(random() % 100 < 50 ? 0 : 1 + random() % 2);
  const Volume v(g, labels);
  const auto& size = g.size;
  for (const bool full : {false, true}) {
    SCOPED_TRACE(full ? "26-connected" : "6-connected");
    std::vector<std::uint32_t> flood(labels.size(), 0);
    std::uint32_t next = 0;
    for (std::size_t start = 0; start < labels.size(); ++start) {
      if (flood[start] != 0) continue;
      flood[start] = ++next;
      std::vector<std::int64_t> stack{static_cast<std::int64_t>(start)};
      while (!stack.empty()) {
        const std::int64_t n = stack.back();
        stack.pop_back();
        const std::int64_t at[3] = {n % size[0], n / size[0] % size[1], n / (size[0] * size[1])};
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              if (std::abs(dx) + std::abs(dy) + std::abs(dz) != 1 && !(full && (dx || dy || dz))) continue;
              const std::int64_t q[3] = {at[0] + dx, at[1] + dy, at[2] + dz};
              if (q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= size[0] || q[1] >= size[1] || q[2] >= size[2]) continue;
              const std::size_t m = static_cast<std::size_t>(v.linear_index(q[0], q[1], q[2]));
              if (flood[m] != 0 || labels[m] != labels[static_cast<std::size_t>(n)]) continue;
              flood[m] = next;
              stack.push_back(static_cast<std::int64_t>(m));
            }
      }
    }
    const ComponentRuns runs = component_runs(v, full);
    EXPECT_EQ(runs.count, next);
    ASSERT_EQ(runs.row_begin.size(), static_cast<std::size_t>(size[1] * size[2]) + 1);
    for (std::size_t row = 0; row + 1 < runs.row_begin.size(); ++row) {
      std::int32_t x = 0;
      for (std::size_t r = runs.row_begin[row]; r < runs.row_begin[row + 1]; ++r) {
        const auto& run = runs.runs[r];
        ASSERT_EQ(run.x0, x) << "the runs must tile the row";
        ASSERT_LT(run.x0, run.x1);
        const std::size_t first = row * static_cast<std::size_t>(size[0]) + static_cast<std::size_t>(run.x0);
        for (std::int32_t i = run.x0; i < run.x1; ++i) {
          EXPECT_EQ(labels[first + static_cast<std::size_t>(i - run.x0)], labels[first]);
          EXPECT_EQ(flood[first + static_cast<std::size_t>(i - run.x0)], run.component);
        }
        if (r > runs.row_begin[row]) {
          EXPECT_NE(labels[first - 1], labels[first]) << "runs must be maximal";
        }
        x = run.x1;
      }
      EXPECT_EQ(x, size[0]);
    }
    const Components ids = connected_components(v, full);
    EXPECT_TRUE(std::equal(flood.begin(), flood.end(), std::get<VoxelBuffer<std::uint32_t>>(ids.ids.storage()).begin()));
  }
}

// A label map with fragments of 1 to 3 voxels inside two large blocks: the fragments take their
// surroundings' label, the blocks and a large third component stay, and what went is counted per label.
TEST(Filters, SmallComponentsTakeTheirNeighboursLabel) {
  ImageGeometry g;
  g.size = {20, 10, 10};
  Volume v(g, ScalarType::UInt16);
  auto& voxels = std::get<VoxelBuffer<std::uint16_t>>(v.storage());
  const auto at = [&](int i, int j, int k) -> std::uint16_t& { return voxels[static_cast<std::size_t>(v.linear_index(i, j, k))]; };
  for (int k = 1; k < 9; ++k)
    for (int j = 1; j < 9; ++j)
      for (int i = 1; i < 19; ++i) at(i, j, k) = i < 10 ? 1 : 2;
  at(4, 4, 4) = 5;                    // one voxel of 5 in block 1
  at(14, 4, 4) = at(15, 4, 4) = 5;    // two voxels of 5 in block 2
  at(4, 6, 6) = 2;                    // one voxel of 2 in block 1
  at(12, 2, 2) = at(12, 3, 2) = at(12, 2, 3) = 1;  // three voxels of 1 in block 2
  for (int k = 6; k < 9; ++k)
    for (int j = 6; j < 9; ++j) at(17, j, k) = 7;  // nine voxels of 7: large enough
  const Volume original = v;
  const auto dropped = drop_small_components(v, 4);
  EXPECT_EQ(at(4, 4, 4), 1);
  EXPECT_EQ(at(14, 4, 4), 2);
  EXPECT_EQ(at(15, 4, 4), 2);
  EXPECT_EQ(at(4, 6, 6), 1);
  EXPECT_EQ(at(12, 3, 2), 2);
  EXPECT_EQ(at(17, 7, 7), 7);
  ASSERT_EQ(dropped.size(), 3u);
  EXPECT_EQ(dropped.at(5).components, 2);
  EXPECT_EQ(dropped.at(5).voxels, 3);
  EXPECT_EQ(dropped.at(2).components, 1);
  EXPECT_EQ(dropped.at(1).components, 1);
  EXPECT_EQ(dropped.at(1).voxels, 3);
  EXPECT_EQ(component_counts(v), (std::map<std::int64_t, int>{{1, 1}, {2, 1}, {7, 1}}));
  // Nothing under the bound, nothing dropped; 0 and 1 drop nothing either.
  Volume same = original;
  EXPECT_TRUE(drop_small_components(same, 1).empty());
  EXPECT_EQ(std::get<VoxelBuffer<std::uint16_t>>(same.storage()), std::get<VoxelBuffer<std::uint16_t>>(original.storage()));
}

// Against a flood fill that visits the 6 or 26 neighbours: the same partition of the voxels, numbered in
// scan order of the first voxel. Random labels make runs that touch in every way, corners included.
TEST(Filters, ConnectedComponentsMatchAFloodFill) {
  ImageGeometry g;
  g.size = {13, 11, 9};
  std::mt19937 random(7);
  std::vector<std::uint8_t> labels(static_cast<std::size_t>(g.voxel_count()));
  for (auto& l : labels) l = static_cast<std::uint8_t>(random() % 100 < 55 ? 0 : 1 + random() % 2);
  const Volume v(g, labels);
  for (const bool full : {false, true}) {
    std::vector<std::uint32_t> reference(labels.size(), 0);
    std::uint32_t next = 0;
    for (std::int64_t start = 0; start < g.voxel_count(); ++start) {
      if (reference[static_cast<std::size_t>(start)]) continue;
      reference[static_cast<std::size_t>(start)] = ++next;
      std::vector<std::int64_t> stack{start};
      while (!stack.empty()) {
        const std::int64_t n = stack.back();
        stack.pop_back();
        const std::int64_t i = n % g.size[0], j = n / g.size[0] % g.size[1], k = n / (g.size[0] * g.size[1]);
        for (int dk = -1; dk <= 1; ++dk)
          for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di) {
              if (std::abs(di) + std::abs(dj) + std::abs(dk) != 1 && !(full && (di || dj || dk))) continue;
              const std::int64_t a = i + di, b = j + dj, c = k + dk;
              if (a < 0 || b < 0 || c < 0 || a >= g.size[0] || b >= g.size[1] || c >= g.size[2]) continue;
              const std::int64_t m = v.linear_index(a, b, c);
              if (reference[static_cast<std::size_t>(m)] || labels[static_cast<std::size_t>(m)] != labels[static_cast<std::size_t>(n)]) continue;
              reference[static_cast<std::size_t>(m)] = next;
              stack.push_back(m);
            }
      }
    }
    const Components components = connected_components(v, full);
    EXPECT_EQ(std::get<VoxelBuffer<std::uint32_t>>(components.ids.storage()), reference) << (full ? "26" : "6") << "-connectivity";
    std::map<std::int64_t, int> counts;
    std::set<std::uint32_t> seen;
    for (std::size_t n = 0; n < labels.size(); ++n)
      if (labels[n] != 0 && seen.insert(reference[n]).second) ++counts[labels[n]];
    EXPECT_EQ(components.count_per_value, counts);
    EXPECT_GT(counts.at(1), full ? 1 : 10);  // the configuration is not trivial
  }
}

}  // namespace
}  // namespace volmesh
