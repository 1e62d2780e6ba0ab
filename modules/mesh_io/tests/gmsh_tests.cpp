// The Gmsh MSH writer and reader: exact round trips in every format written, files in the layouts other
// tools write (sparse node tags, 2.2 binary, untagged elements), and malformed files failing with
// Error(BadData) naming the file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "../src/formats.hpp"
#include "test_support.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/mesh/primitives.hpp"
#include "volmesh/mesh_io/mesh_io.hpp"

namespace volmesh {
namespace {

namespace fs = std::filesystem;

using test::expect_same_faces;
using test::kBoxNames;
using test::read_bytes;
using test::TempFolder;
using test::two_label_box;
using test::write_bytes;

std::vector<std::tuple<std::array<VertexId, 4>, MeshLabel>> sorted_tets(const TetMesh& mesh) {
  std::vector<std::tuple<std::array<VertexId, 4>, MeshLabel>> tets;
  for (const Tet& t : mesh.tets) tets.emplace_back(t.v, t.label);
  std::sort(tets.begin(), tets.end());
  return tets;
}

// Local, not shared with formats_tests: MSH stores tets per volume entity, so their order does not survive and
// they are compared as sorted lists, where the other formats must keep the order.
void expect_same_mesh(const TetMesh& read, const TetMesh& written) {
  ASSERT_EQ(read.points.size(), written.points.size());
  for (std::size_t i = 0; i < read.points.size(); ++i) ASSERT_EQ(read.points[i], written.points[i]) << "point " << i;
  EXPECT_EQ(sorted_tets(read), sorted_tets(written));
  expect_same_faces(read.faces, derive_faces(written));
}

// The message of the Error(BadData) that reading `path` throws ("" if it does not throw that).
std::string bad_data_message(const fs::path& path) {
  try {
    read_mesh(path);
  } catch (const Error& e) {
    if (e.code() == ErrorCode::BadData) return e.what();
    return std::string("wrong code: ") + e.what();
  }
  return "";
}

// Local, not shared with vtu_tests' expect_bad_data: this one also requires "path: " and a message part.
void expect_bad_data(const fs::path& path, const std::string& expected_part) {
  const std::string message = bad_data_message(path);
  EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << message;
  EXPECT_NE(message.find(expected_part), std::string::npos) << message;
}

constexpr MeshFormat kMshFormats[] = {MeshFormat::Msh41Ascii, MeshFormat::Msh41Binary, MeshFormat::Msh22Ascii};

TEST(GmshRoundTrip, TwoLabelBoxIsExactInEveryFormat) {
  TempFolder folder;
  const TetMesh box = two_label_box();
  for (MeshFormat format : kMshFormats) {
    SCOPED_TRACE(std::string(to_string(format)));
    const fs::path path = folder / ("box_" + std::string(to_string(format)) + ".msh");
    write_mesh(box, path, format, kBoxNames);
    expect_same_mesh(read_mesh(path), box);
  }
}

TEST(GmshRoundTrip, BallIsExactInEveryFormat) {
  TempFolder folder;
  // Coordinates from the cube-to-sphere map have full 53-bit mantissas: a lossy decimal would show here.
  const TetMesh ball = make_ball_mesh({0.1, -20.3, 7.7}, 12.5, 4);
  for (MeshFormat format : kMshFormats) {
    SCOPED_TRACE(std::string(to_string(format)));
    const fs::path path = folder / ("ball_" + std::string(to_string(format)) + ".msh");
    write_mesh(ball, path, format);
    expect_same_mesh(read_mesh(path), ball);
  }
}

TEST(GmshWriter, PhysicalGroupsAreNamedAfterLabelsAndPairs) {
  TempFolder folder;
  const fs::path path = folder / "box.msh";
  write_mesh(two_label_box(), path, kBoxNames);
  const std::string text = read_bytes(path);
  // face_label_pairs order: (3, 0), (3, 7), (7, 0).
  for (const char* line : {"\n5\n", "\n2 1 \"bone_outside\"\n", "\n2 2 \"bone_brain\"\n", "\n2 3 \"brain_outside\"\n",
                           "\n3 3 \"bone\"\n", "\n3 7 \"brain\"\n"})
    EXPECT_NE(text.find(line), std::string::npos) << line;
}

TEST(GmshWriter, VolumesAreBoundedByTheirSurfacesWithOutwardSigns) {
  TempFolder folder;
  const fs::path path = folder / "box.msh";
  write_mesh(two_label_box(), path, kBoxNames);
  const std::string text = read_bytes(path);
  // Volume 3 (x in [0, 1]) has surfaces 1 = (3, 0) and 2 = (3, 7) with normals pointing out of it; volume 7 has
  // surface 2 pointing in, and 3 = (7, 0) out.
  EXPECT_NE(text.find("\n3 0 0 0 1 1 1 1 3 2 1 2\n"), std::string::npos) << text.substr(0, 800);
  EXPECT_NE(text.find("\n7 1 0 0 2 1 1 1 7 2 -2 3\n"), std::string::npos) << text.substr(0, 800);
}

TEST(GmshWriter, ReportsAFailedWriteNamingTheTarget) {
  try {
    detail::write_msh(two_label_box(), "/dev/full", MeshFormat::Msh41Ascii, kBoxNames, "target.msh");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::CannotCreateOutput);
    EXPECT_EQ(std::string(e.what()).rfind("target.msh: ", 0), 0u) << e.what();
  }
}

TEST(GmshWriter, RefusesLabelsThatCannotBePhysicalTags) {
  TempFolder folder;
  TetMesh box = two_label_box();
  for (Tet& t : box.tets) t.label = 0;
  const fs::path path = folder / "zero.msh";
  try {
    write_mesh(box, path);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
    EXPECT_EQ(std::string(e.what()).rfind(path.string() + ": tet label 0", 0), 0u) << e.what();
  }
  // Nothing is left behind: the dispatcher's temporary is removed.
  EXPECT_FALSE(fs::exists(path));
}

// Gmsh and other tools number nodes as they please: sparse tags, several blocks, parametric coordinates,
// point and line elements, and a volume with no physical group (its tets take the entity tag).
TEST(GmshReader, ReadsSparseNodeTagsAndEntitiesWithoutPhysicalGroups) {
  TempFolder folder;
  const fs::path path = folder / "sparse.msh";
  write_bytes(path,
       "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
       "$PhysicalNames\n1\n3 42 \"tissue with spaces\"\n$EndPhysicalNames\n"
       "$Entities\n1 0 1 2\n"
       "1 0 0 0 0\n"
       "9 0 0 0 1 1 0 0 0\n"
       "5 0 0 0 1 1 1 1 42 1 9\n"
       "6 0 0 -1 1 1 0 0 1 -9\n"
       "$EndEntities\n"
       "$Nodes\n3 5 10 50\n"
       "0 1 0 1\n30\n0 1 0\n"
       "2 9 1 2\n10\n20\n0 0 0 0.5 0.5\n1 0 0 0.25 0.25\n"
       "3 5 0 2\n40\n50\n0 0 1\n0 0 -1\n"
       "$EndNodes\n"
       "$Elements\n4 4 100 400\n"
       "0 1 15 1\n100 30\n"
       "2 9 2 1\n200 10 20 30\n"
       "3 5 4 1\n300 10 20 30 40\n"
       "3 6 4 1\n400 10 30 20 50\n"
       "$EndElements\n");
  const TetMesh mesh = read_mesh(path);
  ASSERT_EQ(mesh.points.size(), 5u);
  // Vertex ids follow the tags, whatever the order of the blocks: 10, 20, 30, 40, 50 become 0..4.
  EXPECT_EQ(mesh.points[0], (Vec3{0, 0, 0}));
  EXPECT_EQ(mesh.points[1], (Vec3{1, 0, 0}));
  EXPECT_EQ(mesh.points[2], (Vec3{0, 1, 0}));
  EXPECT_EQ(mesh.points[3], (Vec3{0, 0, 1}));
  EXPECT_EQ(mesh.points[4], (Vec3{0, 0, -1}));
  ASSERT_EQ(mesh.tets.size(), 2u);
  EXPECT_EQ(mesh.tets[0].v, (std::array<VertexId, 4>{0, 1, 2, 3}));
  EXPECT_EQ(mesh.tets[0].label, 42);
  EXPECT_EQ(mesh.tets[1].v, (std::array<VertexId, 4>{0, 2, 1, 4}));
  EXPECT_EQ(mesh.tets[1].label, 6);
  // Two tets sharing the face (0, 1, 2): 6 boundary faces and the interface between labels 6 and 42.
  EXPECT_EQ(mesh.faces.size(), 7u);
  EXPECT_EQ(mesh.faces.size(), derive_faces(mesh).size());
}

TEST(GmshReader, Reads22WithSparseTagsAndElementaryTagsWhenNoPhysical) {
  TempFolder folder;
  const fs::path path = folder / "old.msh";
  write_bytes(path,
       "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"
       "$Nodes\n5\n7 0 0 0\n3 1 0 0\n11 0 1 0\n2 0 0 1\n8 1 1 1\n$EndNodes\n"
       "$Elements\n4\n"
       "1 15 2 0 1 7\n"
       "5 2 2 4 4 7 3 11\n"
       "9 4 2 12 1 7 3 11 2\n"
       "10 4 2 0 5 3 11 2 8\n"
       "$EndElements\n");
  const TetMesh mesh = read_mesh(path);
  ASSERT_EQ(mesh.points.size(), 5u);
  // Tags 2, 3, 7, 8, 11 become 0..4.
  EXPECT_EQ(mesh.points[0], (Vec3{0, 0, 1}));
  EXPECT_EQ(mesh.points[4], (Vec3{0, 1, 0}));
  ASSERT_EQ(mesh.tets.size(), 2u);
  EXPECT_EQ(mesh.tets[0].v, (std::array<VertexId, 4>{2, 1, 4, 0}));
  EXPECT_EQ(mesh.tets[0].label, 12);
  EXPECT_EQ(mesh.tets[1].label, 5);
}

// MSH 2.2 binary: text counts, then (type, count, tags) headers and int fields in the host's byte order.
TEST(GmshReader, Reads22Binary) {
  TempFolder folder;
  const fs::path path = folder / "bin.msh";
  std::string bytes = "$MeshFormat\n2.2 1 8\n";
  const auto put_int = [&](std::int32_t v) { bytes.append(reinterpret_cast<const char*>(&v), 4); };
  const auto put_double = [&](double v) { bytes.append(reinterpret_cast<const char*>(&v), 8); };
  put_int(1);
  bytes += "\n$EndMeshFormat\n$Nodes\n4\n";
  const double xyz[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 0.1}};
  for (int i = 0; i < 4; ++i) {
    put_int(100 + i);
    for (double c : xyz[i]) put_double(c);
  }
  bytes += "\n$EndNodes\n$Elements\n1\n";
  for (std::int32_t v : {4, 1, 2, 1, 9, 77, 100, 101, 102, 103}) put_int(v);
  bytes += "\n$EndElements\n";
  write_bytes(path, bytes);
  const TetMesh mesh = read_mesh(path);
  ASSERT_EQ(mesh.points.size(), 4u);
  EXPECT_EQ(mesh.points[3], (Vec3{0, 0, 0.1}));
  ASSERT_EQ(mesh.tets.size(), 1u);
  EXPECT_EQ(mesh.tets[0].v, (std::array<VertexId, 4>{0, 1, 2, 3}));
  EXPECT_EQ(mesh.tets[0].label, 9);
  EXPECT_EQ(mesh.faces.size(), 4u);
}

TEST(GmshReader, TruncatedFilesAreBadDataNamingTheFile) {
  TempFolder folder;
  for (MeshFormat format : kMshFormats) {
    SCOPED_TRACE(std::string(to_string(format)));
    const fs::path whole = folder / "whole.msh", cut = folder / "cut.msh";
    write_mesh(two_label_box(), whole, format, kBoxNames);
    const std::string bytes = read_bytes(whole);
    write_bytes(cut, bytes.substr(0, bytes.size() / 2));
    expect_bad_data(cut, "");
  }
}

TEST(GmshReader, GarbageIsNotAnMshFile) {
  TempFolder folder;
  const fs::path path = folder / "garbage.msh";
  write_bytes(path, "solid cube\n  facet normal 0 0 1\n\x01\x02\xff");
  expect_bad_data(path, "not a Gmsh MSH file");
  write_bytes(path, "");
  expect_bad_data(path, "not a Gmsh MSH file");
}

TEST(GmshReader, MissingEndElementsIsBadData) {
  TempFolder folder;
  const fs::path path = folder / "noend.msh";
  write_mesh(two_label_box(), path, kBoxNames);
  std::string text = read_bytes(path);
  text.erase(text.find("$EndElements"));
  write_bytes(path, text);
  expect_bad_data(path, "$EndElements");
}

TEST(GmshReader, UnknownNodeIsBadDataNamingTheNode) {
  TempFolder folder;
  for (MeshFormat format : {MeshFormat::Msh41Ascii, MeshFormat::Msh22Ascii}) {
    SCOPED_TRACE(std::string(to_string(format)));
    const fs::path path = folder / "unknown.msh";
    write_mesh(two_label_box(), path, format, kBoxNames);
    std::string text = read_bytes(path);
    // The last element's last node.
    const std::size_t end = text.rfind("\n$EndElements"), start = text.rfind(' ', end) + 1;
    text.replace(start, end - start, "999999");
    write_bytes(path, text);
    expect_bad_data(path, "references node 999999");
    expect_bad_data(path, "$Elements, line ");
  }
}

TEST(GmshReader, CountsLargerThanTheDataAreBadData) {
  TempFolder folder;
  const fs::path path = folder / "counts.msh";
  const std::string head = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 ";
  write_bytes(path, head + "18446744073709551615 1 4\n3 1 0 4\n1\n2\n3\n4\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n$EndNodes\n");
  expect_bad_data(path, "larger than what follows");
  write_bytes(path, head + "5 1 5\n3 1 0 5\n1\n2\n3\n4\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n$EndNodes\n");
  expect_bad_data(path, "larger than what follows");
  write_bytes(path, head + "3 1 3\n3 1 0 3\n1\n2\n3\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n$EndNodes\n");
  expect_bad_data(path, "expected $EndNodes");
}

TEST(GmshReader, UnsupportedVersionAndElementsAreBadData) {
  TempFolder folder;
  const fs::path path = folder / "v.msh";
  write_bytes(path, "$MeshFormat\n4 0 8\n$EndMeshFormat\n");
  expect_bad_data(path, "unsupported MSH version 4");
  write_bytes(path,
       "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n0\n$EndNodes\n$Elements\n1\n1 5 0 1 2 3 4 5 6 7 "
       "8\n$EndElements\n");
  expect_bad_data(path, "element type 5");
  write_bytes(path, "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1\n1 0 0 0\n1 2 3 4\n$EndNodes\n");
  expect_bad_data(path, "$Nodes, line 7");
  write_bytes(path, "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n0\n$EndNodes\n");
  expect_bad_data(path, "no $Elements");
}

// Whatever the damage (cut anywhere, bytes overwritten), reading either succeeds or throws Error(BadData).
TEST(GmshReader, NeverFailsOtherwiseOnDamagedFiles) {
  TempFolder folder;
  const TetMesh mesh = make_box_mesh({0, 0, 0}, {1, 1, 1}, {1, 1, 2}, [](Vec3 c) { return c.z < 0.5 ? 1 : 2; });
  std::mt19937 random(12345);
  for (MeshFormat format : kMshFormats) {
    SCOPED_TRACE(std::string(to_string(format)));
    const fs::path whole = folder / "whole.msh", damaged = folder / "damaged.msh";
    write_mesh(mesh, whole, format);
    const std::string bytes = read_bytes(whole);
    const auto expect_bad_data_or_mesh = [&](const std::string& content) {
      write_bytes(damaged, content);
      try {
        read_mesh(damaged);
      } catch (const Error& e) {
        ASSERT_EQ(e.code(), ErrorCode::BadData) << e.what();
        ASSERT_EQ(std::string(e.what()).rfind(damaged.string() + ": ", 0), 0u) << e.what();
      }
    };
    for (std::size_t n = 0; n < bytes.size(); n += 7) expect_bad_data_or_mesh(bytes.substr(0, n));
    for (int trial = 0; trial < 300; ++trial) {
      std::string copy = bytes;
      for (int k = 0; k < 3; ++k) copy[random() % copy.size()] = static_cast<char>(random() % 256);
      expect_bad_data_or_mesh(copy);
    }
  }
}

}  // namespace
}  // namespace volmesh
