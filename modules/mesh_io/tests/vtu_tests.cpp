// The VTU and legacy VTK writers, the VTU reader (through VTK) and the quality report (SVG and JSON).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <vtkCellData.h>
#include <vtkFieldData.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPolyDataReader.h>
#include <vtkStringArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridReader.h>

#include <filesystem>
#include <regex>
#include <string>
#include <tuple>

#include "test_support.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/mesh/check.hpp"
#include "volmesh/mesh/primitives.hpp"
#include "volmesh/mesh/quality.hpp"
#include "volmesh/mesh_io/mesh_io.hpp"
#include "volmesh/mesh_io/report.hpp"

namespace volmesh {
namespace {

namespace fs = std::filesystem;

using test::expect_no_temporaries;
using test::expect_same_faces;
using test::read_bytes;
using test::TempFolder;
using test::two_label_box;
using test::write_bytes;

// The BadData error of reading `path`, whose message must start with the path and hold each of `says`.
// Local, not shared with gmsh_tests' expect_bad_data, which also requires "path: " and one message part.
void expect_bad_data(const fs::path& path, std::initializer_list<std::string> says = {}) {
  try {
    read_mesh(path);
    FAIL() << path << " was read without error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::BadData) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind(path.string(), 0), 0u) << e.what();
    for (const std::string& part : says) EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

void expect_round_trip(const TetMesh& mesh, const fs::path& folder) {
  const fs::path file = folder / "mesh.vtu";
  write_mesh(mesh, file);
  EXPECT_TRUE(fs::exists(folder / "mesh.faces.vtu"));
  expect_no_temporaries(folder);

  const TetMesh back = read_mesh(file);
  ASSERT_EQ(back.points.size(), mesh.points.size());
  for (std::size_t i = 0; i < mesh.points.size(); ++i) {
    EXPECT_EQ(back.points[i].x, mesh.points[i].x) << "point " << i;
    EXPECT_EQ(back.points[i].y, mesh.points[i].y) << "point " << i;
    EXPECT_EQ(back.points[i].z, mesh.points[i].z) << "point " << i;
  }
  ASSERT_EQ(back.tets.size(), mesh.tets.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    EXPECT_EQ(back.tets[t].v, mesh.tets[t].v) << "tet " << t;
    EXPECT_EQ(back.tets[t].label, mesh.tets[t].label) << "tet " << t;
  }
  expect_same_faces(back.faces, derive_faces(mesh));
}

TEST(Vtu, BoxWithTwoLabelsRoundTripsExactly) {
  TempFolder folder;
  expect_round_trip(two_label_box(), folder.path());
}

TEST(Vtu, BallRoundTripsExactly) {
  TempFolder folder;
  expect_round_trip(make_ball_mesh({10.25, -3.5, 7}, 2.5, 4), folder.path());
}

// meshio 5.0 could read no .vtu volmesh wrote: it refuses VTK's String arrays (meshio issue #1370), which the
// field data SPACE = "LPS" was. The default files hold none (3D Slicer takes them as LPS by default); the tets'
// file names its tissues with int field arrays (label, 3), meshio's form of Gmsh's physical names.
TEST(Vtu, FilesNameTheirArraysAndHoldNoStringArray) {
  TempFolder folder;
  MeshWriteOptions names;
  names.label_names[3] = "cortex";  // label 7 unnamed
  write_mesh(two_label_box(), folder.path() / "box.vtu", names);
  // The XML header is text before the appended binary block, so the array names can be read directly.
  const std::string mesh = read_bytes(folder.path() / "box.vtu");
  EXPECT_NE(mesh.find("Name=\"Label\""), std::string::npos);
  EXPECT_NE(mesh.find("Name=\"MinDihedral\""), std::string::npos);
  const std::string faces = read_bytes(folder.path() / "box.faces.vtu");
  EXPECT_NE(faces.find("Name=\"LabelPair\""), std::string::npos);
  EXPECT_NE(faces.find("NumberOfComponents=\"2\""), std::string::npos);
  for (const std::string* file : {&mesh, &faces}) {
    const std::string head = file->substr(0, file->find("<AppendedData"));
    EXPECT_EQ(head.find("type=\"String\""), std::string::npos) << head;
    EXPECT_EQ(head.find("SPACE"), std::string::npos) << head;
  }
  EXPECT_EQ(faces.find("<FieldData"), std::string::npos);
  EXPECT_NE(mesh.find("<DataArray type=\"Int32\" Name=\"cortex\" NumberOfTuples=\"2\""), std::string::npos);
  EXPECT_NE(mesh.find("<DataArray type=\"Int32\" Name=\"label_7\" NumberOfTuples=\"2\""), std::string::npos);
  vtkNew<vtkXMLUnstructuredGridReader> reader;
  reader->SetFileName((folder.path() / "box.vtu").c_str());
  reader->Update();
  auto* cortex = vtkIntArray::SafeDownCast(reader->GetOutput()->GetFieldData()->GetArray("cortex"));
  ASSERT_NE(cortex, nullptr);
  EXPECT_EQ(cortex->GetValue(0), 3);
  EXPECT_EQ(cortex->GetValue(1), 3);
}

// The SPACE field as 3D Slicer reads it from a .vtu (vtkMRMLModelStorageNode::GetCoordinateSystemFromFieldData:
// a vtkStringArray named SPACE whose first value holds "LPS"), in both files of the vtu-slicer variant.
TEST(Vtu, SlicerVariantSaysLpsWhereSlicerReadsIt) {
  TempFolder folder;
  const TetMesh box = two_label_box();
  write_mesh(box, folder.path() / "box.vtu", MeshFormat::VtuSlicer);
  for (const char* name : {"box.vtu", "box.faces.vtu"}) {
    vtkNew<vtkXMLUnstructuredGridReader> reader;
    reader->SetFileName((folder.path() / name).c_str());
    reader->Update();
    auto* space = vtkStringArray::SafeDownCast(reader->GetOutput()->GetFieldData()->GetAbstractArray("SPACE"));
    ASSERT_NE(space, nullptr) << name << ": no string array SPACE in the field data";
    ASSERT_EQ(space->GetNumberOfValues(), 1) << name;
    EXPECT_EQ(space->GetValue(0), "LPS") << name;
  }
  // volmesh reads it, as it reads the .vtu files written before the default dropped SPACE.
  const TetMesh back = read_mesh(folder.path() / "box.vtu");
  ASSERT_EQ(back.tets.size(), box.tets.size());
  for (std::size_t t = 0; t < box.tets.size(); ++t) EXPECT_EQ(back.tets[t].label, box.tets[t].label) << "tet " << t;
  expect_same_faces(back.faces, derive_faces(box));
}

TEST(Vtu, SlicerVariantIsAFormatOfItsOwnWithTheVtuExtension) {
  EXPECT_EQ(parse_mesh_format("vtu-slicer"), MeshFormat::VtuSlicer);
  EXPECT_EQ(to_string(MeshFormat::VtuSlicer), "vtu-slicer");
  EXPECT_EQ(extension_of(MeshFormat::VtuSlicer), ".vtu");
  EXPECT_EQ(mesh_format_for("a.vtu"), MeshFormat::Vtu);
}

// meshio 5.0 failed on the legacy file too: on its field data string (it knows no "string" type) and, in file
// version 5.1, on the Label cell data (it reads 5.1's "int" as 64-bit). Version 4.2, SPACE=LPS in the header,
// which Slicer reads as vtkMRMLModelStorageNode does: a vtkPolyDataReader asked IsFilePolyData, then GetHeader.
TEST(VtkLegacy, Version42WithSpaceLpsInTheHeaderAndNoFieldData) {
  TempFolder folder;
  const TetMesh box = two_label_box();
  const fs::path path = folder.path() / "box.vtk";
  write_mesh(box, path);
  const std::string bytes = read_bytes(path);
  EXPECT_EQ(bytes.rfind("# vtk DataFile Version 4.2\n", 0), 0u) << bytes.substr(0, 40);
  EXPECT_EQ(bytes.find("string"), std::string::npos);

  vtkNew<vtkPolyDataReader> slicer;
  slicer->SetFileName(path.c_str());
  EXPECT_FALSE(slicer->IsFilePolyData());
  ASSERT_NE(slicer->GetHeader(), nullptr);
  EXPECT_NE(std::string(slicer->GetHeader()).find("SPACE=LPS"), std::string::npos) << slicer->GetHeader();

  vtkNew<vtkUnstructuredGridReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  ASSERT_EQ(grid->GetNumberOfCells(), static_cast<vtkIdType>(box.tets.size()));
  EXPECT_EQ(grid->GetFieldData()->GetNumberOfArrays(), 0);
  auto* labels = vtkIntArray::SafeDownCast(grid->GetCellData()->GetArray("Label"));
  ASSERT_NE(labels, nullptr) << "no Int32 cell data Label";
  for (std::size_t t = 0; t < box.tets.size(); ++t) EXPECT_EQ(labels->GetValue(static_cast<vtkIdType>(t)), box.tets[t].label) << "tet " << t;
  EXPECT_NE(grid->GetCellData()->GetArray("MinDihedral"), nullptr);
}

TEST(Vtu, ReaderFallsBackToOtherToolsLabelNames) {
  TempFolder folder;
  const TetMesh box = two_label_box();
  write_mesh(box, folder.path() / "box.vtu");
  const std::string bytes = read_bytes(folder.path() / "box.vtu");
  const std::string label = "Name=\"Label\"";
  ASSERT_NE(bytes.find(label), std::string::npos);
  // Appended-data offsets count from the start of the binary block, so renaming an array in the header is safe.
  std::string renamed = bytes;
  renamed.replace(renamed.find(label), label.size(), "Name=\"MaterialIds\"");
  write_bytes(folder.path() / "materials.vtu", renamed);
  const TetMesh materials = read_mesh(folder.path() / "materials.vtu");
  ASSERT_EQ(materials.tets.size(), box.tets.size());
  for (std::size_t t = 0; t < box.tets.size(); ++t) EXPECT_EQ(materials.tets[t].label, box.tets[t].label);

  std::string unlabeled = bytes;
  unlabeled.replace(unlabeled.find(label), label.size(), "Name=\"Tissue\"");
  write_bytes(folder.path() / "unlabeled.vtu", unlabeled);
  for (const Tet& t : read_mesh(folder.path() / "unlabeled.vtu").tets) EXPECT_EQ(t.label, 1);
}

TEST(Vtu, TruncatedFileIsBadData) {
  TempFolder folder;
  write_mesh(two_label_box(), folder.path() / "box.vtu");
  const std::string bytes = read_bytes(folder.path() / "box.vtu");
  for (std::size_t keep : {bytes.size() / 4, bytes.size() / 2, bytes.size() - 40}) {
    const fs::path cut = folder.path() / ("cut_" + std::to_string(keep) + ".vtu");
    write_bytes(cut, bytes.substr(0, keep));
    expect_bad_data(cut);
  }
}

// VTK sized a buffer from a corrupt compression header and threw std::length_error through read_mesh.
TEST(Vtu, CorruptCompressedDataIsBadData) {
  TempFolder folder;
  write_mesh(two_label_box(), folder.path() / "box.vtu");
  std::string bytes = read_bytes(folder.path() / "box.vtu");
  const std::size_t data = bytes.find("<AppendedData");
  ASSERT_NE(data, std::string::npos);
  for (std::size_t i = data + 100; i < bytes.size() - 100; ++i) bytes[i] = static_cast<char>(bytes[i] ^ 0x5a);
  write_bytes(folder.path() / "corrupt.vtu", bytes);
  expect_bad_data(folder.path() / "corrupt.vtu");
}

// An 8 KB .vtu whose block header claimed 2^32 + 1 compressed blocks made VTK allocate and fill 32 GB
// (found by the vtu fuzz target): the header is checked against the file first, without VTK.
TEST(Vtu, BlockHeaderClaimingMoreThanTheFileIsRefusedBeforeVtkReadsIt) {
  TempFolder folder;
  write_mesh(two_label_box(), folder.path() / "box.vtu");
  const std::string bytes = read_bytes(folder.path() / "box.vtu");
  const std::size_t start = bytes.find('_', bytes.find("<AppendedData")) + 1;
  ASSERT_NE(bytes.find("header_type=\"UInt64\""), std::string::npos);
  ASSERT_NE(bytes.find("compressor="), std::string::npos);
  // The first appended array (offset 0): its number of blocks, then one block's stored size.
  for (const auto& [word, name] : {std::pair{0, "blocks"}, std::pair{3, "block size"}}) {
    std::string damaged = bytes;
    for (int b = 0; b < 8; ++b) damaged[start + 8 * word + b] = b == 4 ? '\x01' : b == 0 ? '\x01' : '\0';  // 2^32 + 1
    const fs::path path = folder.path() / (std::string("claims_") + (word ? "size" : "blocks") + ".vtu");
    write_bytes(path, damaged);
    SCOPED_TRACE(name);
    expect_bad_data(path, {word ? "compressed blocks are longer than the file" : "claims 4294967297 compressed blocks"});
  }
}

// A piece claiming more cells (or points) than its arrays hold made VTK read past their buffers (SIGSEGV in
// vtkXMLDataParser::ReadBlock, found by the vtu fuzz target): every appended array's length is checked
// against its piece's counts first.
TEST(Vtu, PieceClaimingMoreCellsOrPointsThanItsArraysHoldIsRefused) {
  TempFolder folder;
  write_mesh(two_label_box(), folder.path() / "box.vtu");
  const std::string bytes = read_bytes(folder.path() / "box.vtu");
  // VTK pads attribute values with spaces after the closing quote.
  const std::regex piece("NumberOfPoints=\"([0-9]+)\" +NumberOfCells=\"([0-9]+)\"");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(bytes, m, piece)) << "no <Piece> counts in the file volmesh wrote";
  const unsigned long points = std::stoul(m[1].str()), cells = std::stoul(m[2].str());
  for (const auto& [p, c, array] : {std::tuple{points + 1, cells, "Points"}, std::tuple{points, cells * 8 + 1, "Label"}}) {
    std::string damaged = bytes;
    damaged.replace(static_cast<std::size_t>(m.position(0)), static_cast<std::size_t>(m.length(0)),
                    "NumberOfPoints=\"" + std::to_string(p) + "\" NumberOfCells=\"" + std::to_string(c) + "\"");
    const fs::path path = folder.path() / (std::string("claims_") + array + ".vtu");
    write_bytes(path, damaged);
    expect_bad_data(path, {std::string("appended array \"") + array + "\" holds"});
  }
}

// An array without a type VTK knows made VTK dereference a null array (SIGSEGV in
// vtkXMLReader::ReadXMLInformation; found by the vtu fuzz target, which turned "type" into "vype").
TEST(Vtu, ArrayWithoutAKnownTypeIsRefused) {
  TempFolder folder;
  write_mesh(two_label_box(), folder.path() / "box.vtu", MeshFormat::VtuSlicer);
  const std::string bytes = read_bytes(folder.path() / "box.vtu");
  const std::size_t space = bytes.find("<Array type=\"String\" Name=\"SPACE\"");
  ASSERT_NE(space, std::string::npos) << "no SPACE field in the vtu-slicer file volmesh wrote";
  for (const std::string& replacement : {std::string("<Array vype=\"String\""), std::string("<Array type=\"Strong\"")}) {
    std::string damaged = bytes;
    damaged.replace(space, std::string("<Array type=\"String\"").size(), replacement);
    write_bytes(folder.path() / "untyped.vtu", damaged);
    SCOPED_TRACE(replacement);
    expect_bad_data(folder.path() / "untyped.vtu", {"array \"SPACE\" has type", "not a VTK array type"});
  }
}

// VTK allocates a block's uncompressed size before inflating it: a block claiming 2^40 bytes from a few
// compressed ones ran it out of memory (found by the vtu fuzz target).
TEST(Vtu, BlockClaimingMoreThanItsCompressorCanExpandToIsRefused) {
  TempFolder folder;
  write_mesh(two_label_box(), folder.path() / "box.vtu");
  std::string bytes = read_bytes(folder.path() / "box.vtu");
  const std::size_t start = bytes.find('_', bytes.find("<AppendedData")) + 1;
  // The first appended array (offset 0): one block; its size 2^40, the last block full (0).
  ASSERT_EQ(bytes[start], '\x01');
  for (int b = 0; b < 8; ++b) {
    bytes[start + 8 + b] = b == 5 ? '\x01' : '\0';
    bytes[start + 16 + b] = '\0';
  }
  write_bytes(folder.path() / "inflated.vtu", bytes);
  expect_bad_data(folder.path() / "inflated.vtu", {"claims 1099511627776 bytes from", "more than vtkZLibDataCompressor can expand them to"});
}

// Bytes between the <AppendedData> tag and its '_' made VTK start its offsets elsewhere and read a block
// header out of the data: it allocated 12 TB (found by the vtu fuzz target).
TEST(Vtu, BytesBeforeTheAppendedDataMarkerAreRefused) {
  TempFolder folder;
  write_mesh(two_label_box(), folder.path() / "box.vtu");
  std::string bytes = read_bytes(folder.path() / "box.vtu");
  const std::size_t tag_end = bytes.find('>', bytes.find("<AppendedData"));
  ASSERT_EQ(bytes.find_first_not_of(" \n", tag_end + 1), bytes.find('_', tag_end)) << "VTK wrote something before '_'";
  bytes.insert(tag_end + 1, "\n  File ty");
  write_bytes(folder.path() / "shifted.vtu", bytes);
  expect_bad_data(folder.path() / "shifted.vtu", {"does not start with '_'"});
}

TEST(Vtu, GarbageFileIsBadData) {
  TempFolder folder;
  std::string noise;
  unsigned state = 12345;
  for (int i = 0; i < 4096; ++i) {
    state = state * 1103515245u + 12345u;
    noise += static_cast<char>(state >> 24);
  }
  write_bytes(folder.path() / "noise.vtu", noise);
  expect_bad_data(folder.path() / "noise.vtu");
  write_bytes(folder.path() / "empty.vtu", "");
  expect_bad_data(folder.path() / "empty.vtu");
  write_bytes(folder.path() / "other.vtu",
              "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\"><PolyData/></VTKFile>\n");
  expect_bad_data(folder.path() / "other.vtu");
}

TEST(Vtu, FileWithoutTetrahedraIsBadData) {
  TempFolder folder;
  write_mesh(two_label_box(), folder.path() / "box.vtu");
  // The faces file is a valid grid of triangles only.
  const fs::path faces = folder.path() / "box.faces.vtu";
  expect_bad_data(faces, {"no tetrahedra"});
}

TEST(Vtu, MissingFolderIsCannotCreateOutput) {
  TempFolder folder;
  try {
    write_mesh(two_label_box(), folder.path() / "absent" / "box.vtu");
    FAIL() << "wrote into a missing folder";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::CannotCreateOutput) << e.what();
  }
}

TEST(Report, JsonHasEveryFigure) {
  const TetMesh box = two_label_box();
  const QualityReport quality = quality_report(box);
  const MeshCheck check = check_mesh(box);
  const nlohmann::json j = nlohmann::json::parse(quality_json(quality, check));
  EXPECT_EQ(j["quality"]["tets"].get<std::int64_t>(), static_cast<std::int64_t>(box.tets.size()));
  EXPECT_NEAR(j["quality"]["min_dihedral_deg"].get<double>(), quality.min_dihedral_deg, 1e-9);
  for (const char* name : {"min_dihedral_deg", "max_dihedral_deg", "radius_ratio"}) {
    const auto& h = j["quality"]["histograms"][name];
    std::int64_t total = 0;
    for (const auto& c : h["counts"]) total += c.get<std::int64_t>();
    EXPECT_EQ(total, static_cast<std::int64_t>(box.tets.size())) << name;
    EXPECT_LT(h["lo"].get<double>(), h["hi"].get<double>()) << name;
  }
  EXPECT_NEAR(j["quality"]["histograms"]["radius_ratio"]["hi"].get<double>(), 1.0 / 3.0, 1e-15);
  EXPECT_TRUE(j["check"]["ok"].get<bool>());
  EXPECT_EQ(j["check"]["inverted_tets"].get<int>(), 0);
  EXPECT_TRUE(j["check"]["findings"].empty());
  // Each label is half of the 2 x 1 x 1 box.
  for (const char* label : {"3", "7"}) {
    const auto& t = j["check"]["labels"][label];
    EXPECT_NEAR(t["volume_mm3"].get<double>(), 1.0, 1e-12) << label;
    EXPECT_NEAR(t["boundary_area_mm2"].get<double>(), 6.0, 1e-12) << label;
    EXPECT_EQ(t["tets"].get<std::int64_t>(), static_cast<std::int64_t>(box.tets.size() / 2)) << label;
    EXPECT_EQ(t["components"].get<int>(), 1) << label;
    EXPECT_EQ(t["euler_characteristic"].get<int>(), 2) << label;
  }
}

TEST(Report, JsonListsFindingsOfABrokenMesh) {
  TetMesh box = two_label_box();
  std::swap(box.tets[0].v[2], box.tets[0].v[3]);
  const nlohmann::json j = nlohmann::json::parse(quality_json(quality_report(box), check_mesh(box)));
  EXPECT_FALSE(j["check"]["ok"].get<bool>());
  EXPECT_EQ(j["check"]["inverted_tets"].get<int>(), 1);
  EXPECT_FALSE(j["check"]["findings"].empty());
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++n;
  return n;
}

TEST(Report, SvgIsAStandaloneDocumentWithTwoHistograms) {
  const QualityReport quality = quality_report(make_ball_mesh({0, 0, 0}, 1, 4));
  const std::string svg = quality_svg(quality, "ball <R=1> & \"more\"");
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("<svg xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos);
  ASSERT_GE(svg.size(), 7u);
  EXPECT_EQ(svg.substr(svg.find_last_not_of('\n') - 5, 6), "</svg>");
  EXPECT_EQ(count(svg, "<rect class=\"bar\""), quality.min_dihedral.counts.size() + quality.radius_ratio.counts.size());
  // Every element opened is closed (self-closing ones aside).
  EXPECT_EQ(count(svg, "<text"), count(svg, "</text>"));
  EXPECT_EQ(count(svg, "<g>"), 2u);
  EXPECT_EQ(count(svg, "</g>"), 2u);
  // The title is escaped, and the summary figures are there.
  EXPECT_NE(svg.find("ball &lt;R=1&gt; &amp; &quot;more&quot;"), std::string::npos);
  EXPECT_EQ(svg.find("<R=1>"), std::string::npos);
  EXPECT_NE(svg.find(std::to_string(quality.tets) + " tets"), std::string::npos);
  EXPECT_NE(svg.find("tets &lt; 10"), std::string::npos);
}

TEST(Report, RadiusRatioBarsHaveUnitArea) {
  // Kuhn's tets are congruent: one bin holds every tet, so its density is 1 / bin width = 50 / (1/3) = 150.
  const QualityReport quality = quality_report(two_label_box());
  const std::string svg = quality_svg(quality, "box");
  EXPECT_NE(svg.find(">150</text>"), std::string::npos);
  // The y axis ends at 150 (ticks every 50), so that bar, and only it, is as high as the plot (290 units).
  EXPECT_EQ(count(svg, "height=\"290.00\""), 1u);
}

TEST(Report, SvgOfAnEmptyReportHasNoNaN) {
  const std::string svg = quality_svg(QualityReport{}, "empty");
  // Not inside a word ("dominant-baseline"): a number printed as nan or inf.
  EXPECT_FALSE(std::regex_search(svg, std::regex("(^|[^a-z])-?(nan|inf)", std::regex::icase)));
  EXPECT_EQ(count(svg, "<rect class=\"bar\""),
            QualityReport{}.min_dihedral.counts.size() + QualityReport{}.radius_ratio.counts.size());
}

TEST(Report, TextFileIsWrittenAtomically) {
  TempFolder folder;
  const fs::path file = folder.path() / "report.json";
  write_text_file(file, "{\"a\": 1}\n");
  write_text_file(file, "{\"a\": 2}\n");
  EXPECT_EQ(read_bytes(file), "{\"a\": 2}\n");
  expect_no_temporaries(folder.path());
  try {
    write_text_file(folder.path() / "absent" / "report.json", "x");
    FAIL() << "wrote into a missing folder";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::CannotCreateOutput);
    EXPECT_NE(std::string(e.what()).find("report.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace volmesh
