// 3D Slicer segmentations (.seg.nrrd): files made here with the header fields Slicer writes
// (vtkMRMLSegmentationStorageNode, the segmentations page of Slicer's developer guide), read back into one
// label map with its segment table; the writer's files read back the same.
#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "volmesh/core/error.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/image/summary.hpp"

namespace volmesh {
namespace {

namespace fs = std::filesystem;

fs::path fresh_folder(const std::string& name) {
  const fs::path folder = fs::temp_directory_path() / ("volmesh_seg_tests_" + name);
  fs::remove_all(folder);
  fs::create_directories(folder);
  return folder;
}

// Rotated, anisotropic, offset (architecture.md, convention 3).
ImageGeometry seg_geometry() {
  ImageGeometry g;
  g.size = {12, 10, 8};
  g.spacing_mm = {0.75, 1.5, 2.25};
  g.origin_mm = {-10.5, 20.25, 3.125};
  g.direction = rotation({1, -2, 0.5}, 0.6);
  return g;
}

using Box = std::array<std::int64_t, 6>;  // i0 i1 j0 j1 k0 k1, inclusive

bool in_box(const Box& b, std::int64_t i, std::int64_t j, std::int64_t k) {
  return i >= b[0] && i <= b[1] && j >= b[2] && j <= b[3] && k >= b[4] && k <= b[5];
}

struct TestSegment {
  std::string id, name;
  int layer;
  int value;
  std::array<double, 3> color;
  Box box;  // its voxels, and its SegmentN_Extent
};

// Three named segments: liver and kidney share layer 0, the tumour lies in layer 1 and overlaps the liver
// in 2 x 2 x 2 voxels. The tumour's label value is the liver's (1) unless `tumour_value` says otherwise,
// as Slicer stores a segment alone in its layer.
std::vector<TestSegment> three_segments(int tumour_value = 1) {
  return {{"Segment_1", "liver", 0, 1, {0.8, 0.4, 0.2}, {1, 6, 1, 5, 1, 4}},
          {"Segment_2", "kidney", 0, 2, {0.2, 0.6, 1.0}, {8, 10, 2, 7, 2, 6}},
          {"Segment_3", "tumour", 1, tumour_value, {1.0, 1.0, 0.0}, {5, 7, 4, 6, 3, 5}}};
}

constexpr std::int64_t kOverlapVoxels = 8;  // liver and tumour: i 5..6, j 4..5, k 3..4

std::string vector_text(Vec3 v) {
  std::ostringstream s;
  s.precision(17);
  s << '(' << v.x << ',' << v.y << ',' << v.z << ')';
  return s.str();
}

std::string gzip(const std::string& bytes) {
  z_stream z{};
  EXPECT_EQ(deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&z, bytes.size()) + 64, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  z.avail_in = static_cast<uInt>(bytes.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

// How to make a file: what Slicer writes by default, and the variations the tests need.
struct FileSpec {
  ImageGeometry geometry = seg_geometry();
  std::vector<TestSegment> segments = three_segments();
  int layers = 2;              // 1: a 3-D file
  bool gzip = true;
  bool ras = false;            // space right-anterior-superior (x and y flipped)
  bool big_endian = false;
  std::string type = "unsigned char";
  std::function<void(std::string& header)> edit_header;  // damage, after the header is made
  std::function<void(std::string& data)> edit_data;      // damage to the (encoded) data
};

// The voxels per layer: each segment's box holds its value in its layer; in a 3-D file a later segment
// covers an earlier one. Layer 0 also holds a value of no segment (9) and a kidney value outside the union
// of the layer's extents: Slicer reads both as background.
std::vector<std::int64_t> layer_voxels(const FileSpec& f) {
  const auto& size = f.geometry.size;
  std::vector<std::int64_t> v(static_cast<std::size_t>(f.layers * f.geometry.voxel_count()), 0);
  const auto at = [&](int layer, std::int64_t i, std::int64_t j, std::int64_t k) -> std::int64_t& {
    return v[static_cast<std::size_t>(layer + f.layers * (i + size[0] * (j + size[1] * k)))];
  };
  for (const TestSegment& s : f.segments)
    for (std::int64_t k = s.box[4]; k <= s.box[5]; ++k)
      for (std::int64_t j = s.box[2]; j <= s.box[3]; ++j)
        for (std::int64_t i = s.box[0]; i <= s.box[1]; ++i) at(f.layers == 1 ? 0 : s.layer, i, j, k) = s.value;
  at(0, 9, 1, 1) = 9;
  at(0, 11, 9, 7) = 2;
  return v;
}

fs::path write_seg(const fs::path& path, const FileSpec& f) {
  const ImageGeometry& g = f.geometry;
  const Vec3 flip = f.ras ? Vec3{-1, -1, 1} : Vec3{1, 1, 1};
  const auto flipped = [&](Vec3 v) { return Vec3{flip.x * v.x, flip.y * v.y, flip.z * v.z}; };
  std::ostringstream h;
  h << "NRRD0004\n# Complete NRRD file format specification at:\n# http://teem.sourceforge.net/nrrd/format.html\n";
  h << "type: " << f.type << "\ndimension: " << (f.layers == 1 ? 3 : 4) << "\n";
  h << "space: " << (f.ras ? "right-anterior-superior" : "left-posterior-superior") << "\n";
  h << "sizes: " << (f.layers == 1 ? "" : std::to_string(f.layers) + " ") << g.size[0] << " " << g.size[1] << " " << g.size[2] << "\n";
  h << "space directions: " << (f.layers == 1 ? "" : "none ");
  for (int a = 0; a < 3; ++a) h << (a ? " " : "") << vector_text(flipped(g.spacing_mm[a] * g.direction.column(a)));
  h << "\nkinds: " << (f.layers == 1 ? "" : "list ") << "domain domain domain\n";
  h << "encoding: " << (f.gzip ? "gzip" : "raw") << "\n";
  if (f.type != "unsigned char") h << "endian: " << (f.big_endian ? "big" : "little") << "\n";
  h << "space origin: " << vector_text(flipped(g.origin_mm)) << "\n";
  for (std::size_t n = 0; n < f.segments.size(); ++n) {
    const TestSegment& s = f.segments[n];
    const std::string p = "Segment" + std::to_string(n) + "_";
    h << p << "Color:=" << s.color[0] << " " << s.color[1] << " " << s.color[2] << "\n" << p << "ColorAutoGenerated:=0\n";
    h << p << "Extent:=" << s.box[0] << " " << s.box[1] << " " << s.box[2] << " " << s.box[3] << " " << s.box[4] << " " << s.box[5] << "\n";
    h << p << "ID:=" << s.id << "\n" << p << "LabelValue:=" << s.value << "\n" << p << "Layer:=" << (f.layers == 1 ? 0 : s.layer) << "\n";
    h << p << "Name:=" << s.name << "\n" << p << "NameAutoGenerated:=0\n";
    h << p << "Tags:=TerminologyEntry:Segmentation category and type - 3D Slicer General Anatomy list~SCT^85756007^Tissue~SCT^85756007^Tissue~^^~^^~^^|\n";
  }
  h << "Segmentation_ContainedRepresentationNames:=Binary labelmap|Closed surface|\n";
  h << "Segmentation_ConversionParameters:=Collapse labelmaps|1|Merge the labelmaps into as few shared labelmaps as possible&\n";
  h << "Segmentation_MasterRepresentation:=Binary labelmap\nSegmentation_ReferenceImageExtentOffset:=3 0 7\n\n";
  std::string header = h.str();
  if (f.edit_header) f.edit_header(header);
  const std::size_t width = f.type == "unsigned char" ? 1 : 2;
  std::string data;
  for (const std::int64_t value : layer_voxels(f))
    for (std::size_t b = 0; b < width; ++b) data += static_cast<char>((value >> (8 * (f.big_endian ? width - 1 - b : b))) & 0xff);
  if (f.gzip) data = gzip(data);
  if (f.edit_data) f.edit_data(data);
  std::ofstream(path, std::ios::binary) << header << data;
  return path;
}

// The label the output map must hold at a voxel: the segments holding it (in their layers, within the
// extents), resolved by `rule`; `labels` gives each segment's output label, in file order.
std::int64_t expected_label(const FileSpec& f, std::int64_t i, std::int64_t j, std::int64_t k, OverlapRule rule, const std::vector<std::int64_t>& labels) {
  std::int64_t found = 0;
  for (std::size_t n = 0; n < f.segments.size(); ++n) {
    if (labels[n] == 0 || !in_box(f.segments[n].box, i, j, k)) continue;
    // A 3-D file: a later segment covered an earlier one.
    if (found == 0 || rule == OverlapRule::Last || f.layers == 1) found = labels[n];
  }
  return found;
}

void expect_map(const Volume& v, const FileSpec& f, OverlapRule rule, const std::vector<std::int64_t>& labels) {
  const auto& size = v.geometry().size;
  std::int64_t wrong = 0;
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i)
        wrong += static_cast<std::int64_t>(v.value(v.linear_index(i, j, k))) != expected_label(f, i, j, k, rule, labels);
  EXPECT_EQ(wrong, 0) << "voxels with another label than expected";
}

void expect_geometry(const ImageGeometry& a, const ImageGeometry& b) {
  EXPECT_EQ(a.size, b.size);
  for (int r = 0; r < 3; ++r) {
    EXPECT_NEAR(a.spacing_mm[r], b.spacing_mm[r], 1e-12) << "spacing " << r;
    EXPECT_NEAR(a.origin_mm[r], b.origin_mm[r], 1e-12) << "origin " << r;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(a.direction.m[r][c], b.direction.m[r][c], 1e-12) << "direction " << r << c;
  }
}

template <class F>
void expect_error(F&& f, ErrorCode code, const std::string& path, const std::vector<std::string>& fragments) {
  try {
    f();
    ADD_FAILURE() << path << ": no error; expected one about: " << fragments.front();
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.code(), code) << what;
    EXPECT_NE(what.find(path), std::string::npos) << "message does not name the file: " << what;
    for (const std::string& fragment : fragments) EXPECT_NE(what.find(fragment), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "message is not one line: " << what;
  }
}

ReadOptions with_overlap(OverlapRule rule, std::vector<std::string> names = {}) {
  ReadOptions o;
  o.overlap = rule;
  o.segments = std::move(names);
  return o;
}

// --------------------------------------------------------------------------------------------- reading

TEST(SegNrrd, ThreeDimensionalFileGivesNamesLabelsColoursExtentsAndExactGeometry) {
  FileSpec f;
  f.layers = 1;
  f.segments = three_segments(3);
  const fs::path path = write_seg(fresh_folder("3d") / "case.seg.nrrd", f);
  ReadNotes notes;
  const Volume v = read_volume(path, {}, &notes);
  expect_geometry(v.geometry(), f.geometry);
  EXPECT_EQ(v.type(), ScalarType::UInt8);
  ASSERT_EQ(notes.segments.size(), 3u);
  for (std::size_t n = 0; n < 3; ++n) {
    const Segment& s = notes.segments[n];
    const TestSegment& t = f.segments[n];
    EXPECT_EQ(s.name, t.name);
    EXPECT_EQ(s.id, t.id);
    EXPECT_EQ(s.layer, 0);
    EXPECT_EQ(s.file_label, t.value);
    EXPECT_EQ(s.label, t.value) << "distinct label values are kept";
    for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(s.color_rgb[c], t.color[c]);
    EXPECT_EQ(s.extent, t.box);
  }
  expect_map(v, f, OverlapRule::Refuse, {1, 2, 3});
}

TEST(SegNrrd, LayeredFileDropsTheListAxisAndNumbersCollidingLabelValuesInFileOrder) {
  FileSpec f;
  f.gzip = false;
  const fs::path path = write_seg(fresh_folder("4d") / "case.seg.nrrd", f);
  ReadNotes notes;
  const Volume v = read_volume(path, with_overlap(OverlapRule::First), &notes);
  expect_geometry(v.geometry(), f.geometry);
  ASSERT_EQ(notes.segments.size(), 3u);
  // The liver and the tumour both have label value 1 (in different layers): numbered 1, 2, 3.
  const std::vector<std::string> names = {"liver", "kidney", "tumour"};
  for (std::size_t n = 0; n < 3; ++n) {
    EXPECT_EQ(notes.segments[n].name, names[n]);
    EXPECT_EQ(notes.segments[n].label, static_cast<std::int64_t>(n + 1));
    EXPECT_EQ(notes.segments[n].layer, f.segments[n].layer);
    EXPECT_EQ(notes.segments[n].file_label, f.segments[n].value);
  }
  expect_map(v, f, OverlapRule::First, {1, 2, 3});
}

TEST(SegNrrd, OverlapIsRefusedNamingBothSegmentsUnlessFirstOrLastResolvesIt) {
  const fs::path folder = fresh_folder("overlap");
  FileSpec f;
  const fs::path path = write_seg(folder / "case.seg.nrrd", f);
  expect_error([&] { read_volume(path); }, ErrorCode::BadData, path.string(),
               {"\"liver\" and \"tumour\" overlap", std::to_string(kOverlapVoxels) + " voxels", "voxel (5, 4, 3)"});
  ReadNotes notes;
  const std::map<std::int64_t, std::int64_t> first = label_voxel_counts(read_volume(path, with_overlap(OverlapRule::First), &notes));
  EXPECT_EQ(notes.overlapping_voxels, kOverlapVoxels);
  const std::map<std::int64_t, std::int64_t> last = label_voxel_counts(read_volume(path, with_overlap(OverlapRule::Last)));
  const std::int64_t liver = 6 * 5 * 4, tumour = 3 * 3 * 3;
  EXPECT_EQ(first.at(1), liver) << "first: the liver (segment 0) keeps the shared voxels";
  EXPECT_EQ(first.at(3), tumour - kOverlapVoxels);
  EXPECT_EQ(last.at(1), liver - kOverlapVoxels) << "last: the tumour (segment 2) takes them";
  EXPECT_EQ(last.at(3), tumour);
  EXPECT_EQ(first.at(2), last.at(2));
  expect_map(read_volume(path, with_overlap(OverlapRule::Last)), f, OverlapRule::Last, {1, 2, 3});
}

TEST(SegNrrd, SegmentsAreSelectedByNameAndKeepDistinctLabelValues) {
  const fs::path folder = fresh_folder("select");
  FileSpec f;
  const fs::path path = write_seg(folder / "case.seg.nrrd", f);
  // Liver and kidney do not overlap: no rule needed. Their values 1 and 2 are distinct: kept.
  ReadNotes notes;
  Volume v = read_volume(path, with_overlap(OverlapRule::Refuse, {"kidney", "liver"}), &notes);
  ASSERT_EQ(notes.segments.size(), 2u);
  EXPECT_EQ(notes.segments[0].name, "liver") << "in the file's order";
  EXPECT_EQ(notes.segments[0].label, 1);
  EXPECT_EQ(notes.segments[1].label, 2);
  expect_map(v, f, OverlapRule::Refuse, {1, 2, 0});
  // Kidney (2) and tumour (1): distinct too, so the tumour keeps its value 1.
  v = read_volume(path, with_overlap(OverlapRule::Refuse, {"tumour", "kidney"}), &notes);
  ASSERT_EQ(notes.segments.size(), 2u);
  EXPECT_EQ(notes.segments[1].name, "tumour");
  EXPECT_EQ(notes.segments[1].label, 1);
  expect_map(v, f, OverlapRule::Refuse, {0, 2, 1});
  // An unknown name names the option and lists the file's segments.
  try {
    read_volume(path, with_overlap(OverlapRule::Refuse, {"spleen"}));
    ADD_FAILURE() << "an unknown segment name was taken";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
    EXPECT_EQ(e.parameter(), "segments");
    const std::string what = e.what();
    for (const char* fragment : {"\"spleen\"", "\"liver\", \"kidney\", \"tumour\"", "case.seg.nrrd"}) EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
  // Selecting segments of an image that is not a segmentation is refused.
  const fs::path plain = folder / "plain.nrrd";
  write_volume(Volume(seg_geometry(), ScalarType::UInt8), plain);
  try {
    read_volume(plain, with_overlap(OverlapRule::Refuse, {"liver"}));
    ADD_FAILURE() << "segments of a plain NRRD";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
    EXPECT_EQ(e.parameter(), "segments");
  }
}

TEST(SegNrrd, RasSpaceAndBigEndianShortsReadAsTheLpsLittleEndianFile) {
  const fs::path folder = fresh_folder("ras");
  FileSpec f;
  f.segments = three_segments(300);  // beyond a byte: the map becomes uint16
  f.type = "short";
  f.ras = true;
  f.big_endian = true;
  ReadNotes notes;
  const Volume v = read_volume(write_seg(folder / "ras.seg.nrrd", f), with_overlap(OverlapRule::Last), &notes);
  expect_geometry(v.geometry(), f.geometry);
  EXPECT_EQ(v.type(), ScalarType::UInt16);
  ASSERT_EQ(notes.segments.size(), 3u);
  EXPECT_EQ(notes.segments[2].label, 300);
  expect_map(v, f, OverlapRule::Last, {1, 2, 300});
}

TEST(SegNrrd, RecognisedByItsNameInAnyCaseOrBySegmentFieldsInAPlainNrrd) {
  const fs::path folder = fresh_folder("recognise");
  FileSpec f;
  EXPECT_TRUE(is_segmentation_file(write_seg(folder / "Case.SEG.NRRD", f)));
  const fs::path plain_name = write_seg(folder / "case.nrrd", f);
  EXPECT_TRUE(is_segmentation_file(plain_name));
  ReadNotes notes;
  read_volume(plain_name, with_overlap(OverlapRule::First), &notes);
  EXPECT_EQ(notes.segments.size(), 3u);
  const fs::path plain = folder / "labels.nrrd";
  write_volume(Volume(seg_geometry(), ScalarType::UInt8), plain);
  EXPECT_FALSE(is_segmentation_file(plain));
  EXPECT_FALSE(is_segmentation_file(folder / "missing.nrrd"));
}

TEST(SegNrrd, SegmentationWithoutSegmentFieldsIsItsLabelMap) {
  const fs::path folder = fresh_folder("no_segments");
  FileSpec f;
  f.layers = 1;
  f.segments = three_segments(3);
  f.edit_header = [](std::string& h) {
    std::string kept;
    std::istringstream lines(h);
    for (std::string line; std::getline(lines, line);)
      if (line.rfind("Segment", 0) != 0 || line.rfind("Segmentation_", 0) == 0) kept += line + "\n";
    h = kept;
  };
  ReadNotes notes;
  const Volume v = read_volume(write_seg(folder / "bare.seg.nrrd", f), {}, &notes);
  EXPECT_TRUE(notes.segments.empty());
  // The stored values as they are, the stray 9 and the kidney value outside the extents included.
  const auto counts = label_voxel_counts(v);
  EXPECT_EQ(counts.at(9), 1);
  EXPECT_EQ(counts.at(2), 3 * 6 * 5 + 1);
  expect_geometry(v.geometry(), f.geometry);
}

// ------------------------------------------------------------------------------------ damaged files

struct Damage {
  const char* name;
  std::function<void(FileSpec&)> make;
  std::vector<std::string> fragments;
};

void replace(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
}

std::function<void(FileSpec&)> header_edit(std::string from, std::string to) {
  return [from, to](FileSpec& f) { f.edit_header = [from, to](std::string& h) { replace(h, from, to); }; };
}

const std::vector<Damage>& damages() {
  static const std::vector<Damage> list = {
      {"LayerOutOfRange", header_edit("Segment2_Layer:=1", "Segment2_Layer:=2"), {"Segment2_Layer 2 is out of range", "2 layers"}},
      {"LayerNotANumber", header_edit("Segment2_Layer:=1", "Segment2_Layer:=one"), {"Segment2_Layer \"one\""}},
      {"ColourNotThreeNumbers", header_edit("Segment1_Color:=0.2 0.6 1", "Segment1_Color:=0.2 0.6"), {"Segment1_Color"}},
      {"ColourOutOfRange", header_edit("Segment1_Color:=0.2 0.6 1", "Segment1_Color:=0.2 0.6 255"), {"from 0 to 1"}},
      {"LabelValueZero", header_edit("Segment1_LabelValue:=2", "Segment1_LabelValue:=0"), {"Segment1_LabelValue"}},
      {"LabelValueBeyondTheVoxelType", header_edit("Segment1_LabelValue:=2", "Segment1_LabelValue:=256"), {"256 does not fit", "uint8"}},
      {"TwoSegmentsOneValueInOneLayer", header_edit("Segment1_LabelValue:=2", "Segment1_LabelValue:=1"), {"Segment0 and Segment1", "label value 1 in layer 0"}},
      {"DuplicateId", header_edit("Segment1_ID:=Segment_2", "Segment1_ID:=Segment_1"), {"same ID"}},
      {"EmptyId", header_edit("Segment1_ID:=Segment_2", "Segment1_ID:="), {"Segment1_ID is empty"}},
      {"SegmentWithoutId", header_edit("Segmentation_MasterRepresentation", "Segment7_Name:=stray\nSegmentation_MasterRepresentation"), {"Segment7_Name belongs to no segment"}},
      {"ExtentNotSixNumbers", header_edit("Segment0_Extent:=1 6 1 5 1 4", "Segment0_Extent:=1 6 1 5"), {"Segment0_Extent"}},
      {"NameWithControlByte", header_edit("Segment0_Name:=liver", "Segment0_Name:=liv\ter"), {"control byte"}},
      {"SizesOfAnotherDimension", header_edit("sizes: 2 12 10 8", "sizes: 2 12 10"), {"3 sizes for dimension 4"}},
      {"SizeNotANumber", header_edit("sizes: 2 12 10 8", "sizes: 2 12 -10 8"), {"-10 is not a size"}},
      {"DimensionFive", header_edit("dimension: 4", "dimension: 5"), {"dimension 5"}},
      {"DirectionsOfAnotherCount", header_edit("space directions: none ", "space directions: "), {"3 directions for dimension 4"}},
      {"LayerAxisWithADirection", header_edit("space directions: none ", "space directions: (1,0,0) "), {"must be \"none\""}},
      {"DirectionNotAVector", header_edit("space directions: none (", "space directions: none (nan,"), {"is not a vector"}},
      {"LayerAxisLast", header_edit("kinds: list domain domain domain", "kinds: domain domain domain list"), {"must be its list of layers"}},
      {"UnknownSpace", header_edit("space: left-posterior-superior", "space: scanner-xyz"), {"space \"scanner-xyz\""}},
      {"OriginNotAVector", header_edit("space origin: (", "space origin: ["), {"space origin"}},
      {"FloatVoxels", header_edit("type: unsigned char", "type: float"), {"voxel type float", "integer labels"}},
      {"AsciiEncoding", header_edit("encoding: gzip", "encoding: ascii"), {"encoding \"ascii\""}},
      {"DetachedData", header_edit("encoding: gzip", "encoding: gzip\ndata file: case.raw.gz"), {"another file"}},
      {"FieldTwice", header_edit("encoding: gzip", "encoding: gzip\nencoding: raw"), {"\"encoding\" given twice"}},
      {"NoType", header_edit("type: unsigned char\n", ""), {"no \"type\" field"}},
      {"ShortsWithoutEndian", [](FileSpec& f) { f.type = "short"; f.edit_header = [](std::string& h) { replace(h, "endian: little\n", ""); }; }, {"no \"endian\" field"}},
      {"NotNrrd", header_edit("NRRD0004", "NRRX0004"), {"not a NRRD file"}},
      {"GarbageLine", header_edit("encoding: gzip", "encoding: gzip\nthis is not a field"), {"neither a field"}},
      {"MoreLayersThanSegments", header_edit("sizes: 2 12 10 8", "sizes: 4 12 10 8"), {"4 layers for 3 segments"}},
      {"LegacyLayout", header_edit("Segmentation_MasterRepresentation", "Segmentation_Extent:=0 11 0 9 0 7\nSegmentation_MasterRepresentation"), {"before 4.11"}},
      {"NoBlankLine", [](FileSpec& f) { f.edit_header = [](std::string& h) { h.resize(h.size() - 1); }; f.edit_data = [](std::string& d) { d.clear(); }; }, {"ends without the blank line"}},
      {"TruncatedRaw", [](FileSpec& f) { f.gzip = false; f.edit_data = [](std::string& d) { d.resize(d.size() - 100); }; }, {"truncated file"}},
      {"TruncatedGzip", [](FileSpec& f) { f.edit_data = [](std::string& d) { d.resize(d.size() / 2); }; }, {}},
      {"GzipChecksumCut", [](FileSpec& f) { f.edit_data = [](std::string& d) { d.resize(d.size() - 4); }; }, {"compressed data ends early"}},
      {"DamagedGzip", [](FileSpec& f) { f.edit_data = [](std::string& d) { for (std::size_t at = 20; at < d.size() - 8; at += 7) d[at] = static_cast<char>(d[at] ^ 0x5a); }; }, {"compressed data"}},
      {"GzipSaidRawStored", [](FileSpec& f) { f.gzip = false; f.edit_header = [](std::string& h) { replace(h, "encoding: raw", "encoding: gzip"); }; }, {"not a gzip stream"}},
  };
  return list;
}

class DamagedSegNrrd : public ::testing::TestWithParam<std::size_t> {};

TEST_P(DamagedSegNrrd, IsRefusedInOneLineNamingTheFile) {
  const Damage& d = damages()[GetParam()];
  FileSpec f;
  d.make(f);
  const fs::path path = write_seg(fresh_folder(std::string("damage_") + d.name) / "case.seg.nrrd", f);
  std::vector<std::string> fragments = d.fragments;
  if (fragments.empty()) fragments.push_back(path.string());
  expect_error([&] { read_volume(path, with_overlap(OverlapRule::First)); }, ErrorCode::BadData, path.string(), fragments);
}

INSTANTIATE_TEST_SUITE_P(Headers, DamagedSegNrrd, ::testing::Range<std::size_t>(0, damages().size()),
                         [](const auto& info) { return std::string(damages()[info.param].name); });

// --------------------------------------------------------------------------------------------- writing

TEST(SegNrrd, WrittenSegmentationReadsBackWithItsNamesColoursExtentsAndGeometry) {
  const fs::path folder = fresh_folder("write");
  const ImageGeometry g = seg_geometry();
  std::vector<std::int16_t> voxels(static_cast<std::size_t>(g.voxel_count()), 0);
  const auto set = [&](const Box& b, std::int16_t value) {
    for (std::int64_t k = b[4]; k <= b[5]; ++k)
      for (std::int64_t j = b[2]; j <= b[3]; ++j)
        for (std::int64_t i = b[0]; i <= b[1]; ++i) voxels[static_cast<std::size_t>(i + g.size[0] * (j + g.size[1] * k))] = value;
  };
  set({0, 4, 2, 9, 0, 3}, 3);
  set({6, 11, 0, 2, 5, 7}, 7);
  set({10, 11, 8, 9, 0, 0}, 5);  // a label of no segment: written as background
  const Volume labels(g, voxels);
  Segment bone, fat;
  bone.id = "bone";
  bone.name = "cortical bone";
  bone.label = 3;
  bone.color_rgb = {0.9, 0.85, 0.7};
  fat.id = "Segment_7";
  fat.name = "fat\\pad";  // a backslash, which NRRD key/value pairs escape
  fat.label = 7;
  fat.color_rgb = {1, 1, 0};
  const fs::path path = folder / "out.seg.nrrd";
  write_segmentation(labels, {bone, fat}, path);
  EXPECT_EQ(std::distance(fs::directory_iterator(folder), fs::directory_iterator()), 1) << "temporary left behind";

  std::ifstream in(path, std::ios::binary);
  std::string header, line;
  while (std::getline(in, line) && !line.empty()) header += line + "\n";
  for (const char* field : {"space: left-posterior-superior", "kinds: domain domain domain", "encoding: gzip", "Segment0_LabelValue:=3", "Segment1_Layer:=0",
                            "Segment0_Extent:=0 4 2 9 0 3", "Segment1_Name:=fat\\\\pad", "Segmentation_ReferenceImageExtentOffset:=0 0 0",
                            "Segmentation_MasterRepresentation:=Binary labelmap"})
    EXPECT_NE(header.find(field), std::string::npos) << field << " not in\n" << header;

  ReadNotes notes;
  const Volume back = read_volume(path, {}, &notes);
  expect_geometry(back.geometry(), g);
  ASSERT_EQ(notes.segments.size(), 2u);
  EXPECT_EQ(notes.segments[0].name, "cortical bone");
  EXPECT_EQ(notes.segments[0].id, "bone");
  EXPECT_EQ(notes.segments[1].name, "fat\\pad");
  EXPECT_EQ(notes.segments[0].label, 3);
  EXPECT_EQ(notes.segments[1].label, 7);
  EXPECT_EQ(notes.segments[0].extent, (Box{0, 4, 2, 9, 0, 3}));
  EXPECT_EQ(notes.segments[1].extent, (Box{6, 11, 0, 2, 5, 7}));
  for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(notes.segments[0].color_rgb[c], bone.color_rgb[c]);
  std::int64_t differ = 0;
  for (std::int64_t n = 0; n < back.voxel_count(); ++n) {
    const double want = labels.value(n) == 5 ? 0 : labels.value(n);
    differ += back.value(n) != want;
  }
  EXPECT_EQ(differ, 0);
}

TEST(SegNrrd, WriterRefusesWhatASegmentationCannotHold) {
  const fs::path folder = fresh_folder("write_refused");
  const ImageGeometry g = seg_geometry();
  Segment s;
  s.id = "a";
  s.name = "a";
  s.label = 1;
  const fs::path path = folder / "x.seg.nrrd";
  expect_error([&] { write_segmentation(Volume(g, ScalarType::Float32), {s}, path); }, ErrorCode::InvalidArgument, path.string(), {"floating-point"});
  expect_error([&] { write_segmentation(Volume(g, ScalarType::UInt8), {s, s}, path); }, ErrorCode::InvalidArgument, path.string(), {"two segments have label 1"});
  Segment unnamed = s;
  unnamed.id.clear();
  expect_error([&] { write_segmentation(Volume(g, ScalarType::UInt8), {unnamed}, path); }, ErrorCode::InvalidArgument, path.string(), {"no ID"});
  EXPECT_TRUE(fs::is_empty(folder)) << "a refused write left a file";
}

}  // namespace
}  // namespace volmesh
