// The hand-written formats: Medit (.mesh, written and read), Abaqus/CalculiX (.inp), STL and PLY surfaces.
// Every file goes through write_mesh / write_surface, so the atomic temporary-and-rename path is exercised.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "file_size_limit.hpp"
#include "test_support.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/mesh/primitives.hpp"
#include "volmesh/mesh_io/mesh_io.hpp"
#include "volmesh/mesh_io/report.hpp"

namespace volmesh {
namespace {

namespace fs = std::filesystem;

using test::expect_no_temporaries;
using test::expect_same_faces;
using test::kBoxNames;
using test::read_bytes;
using test::TempFolder;
using test::two_label_box;
using test::write_bytes;

std::array<VertexId, 3> sorted(std::array<VertexId, 3> v) {
  std::sort(v.begin(), v.end());
  return v;
}

// Local, not shared with gmsh_tests: these formats keep the tets' order, so it is compared, and the faces read
// must be both what was written and what the tets derive.
void expect_same_mesh(const TetMesh& read, const TetMesh& written) {
  ASSERT_EQ(read.points.size(), written.points.size());
  for (std::size_t i = 0; i < read.points.size(); ++i)
    EXPECT_TRUE(read.points[i] == written.points[i]) << "point " << i;
  ASSERT_EQ(read.tets.size(), written.tets.size());
  for (std::size_t i = 0; i < read.tets.size(); ++i) {
    EXPECT_EQ(read.tets[i].v, written.tets[i].v) << "tet " << i;
    EXPECT_EQ(read.tets[i].label, written.tets[i].label) << "tet " << i;
  }
  expect_same_faces(read.faces, derive_faces(read));
  expect_same_faces(read.faces, written.faces);
}

// The message of the Error(BadData) that reading `text` as a Medit file throws ("" if it reads).
std::string medit_error(const TempFolder& folder, const std::string& text) {
  const fs::path path = folder / "bad.mesh";
  write_bytes(path, text);
  try {
    read_mesh(path);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::BadData) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind(path.string() + ": ", 0), 0u) << e.what();
    return e.what();
  }
  return "";
}

TEST(MeditRoundTrip, BoxAndBallAreExact) {
  TempFolder folder;
  // The ball's vertices are on the sphere, so their coordinates need all 17 digits to come back.
  for (const TetMesh& mesh : {two_label_box(), make_ball_mesh({0.1, -0.2, 0.3}, 1.7, 4)}) {
    const fs::path path = folder / "mesh.mesh";
    write_mesh(mesh, path, kBoxNames);
    expect_same_mesh(read_mesh(path), mesh);
  }
  expect_no_temporaries(folder.path());
}

TEST(MeditRoundTrip, TriangleRefsAreThePairIndexListedInComments) {
  TempFolder folder;
  const TetMesh mesh = two_label_box();
  write_mesh(mesh, folder / "box.mesh", kBoxNames);
  const std::string text = read_bytes(folder / "box.mesh");
  // face_label_pairs: (3, 0), (3, 7), (7, 0).
  EXPECT_NE(text.find("# ref 1 = bone_outside"), std::string::npos);
  EXPECT_NE(text.find("# ref 2 = bone_brain"), std::string::npos);
  EXPECT_NE(text.find("# ref 3 = brain_outside"), std::string::npos);
  std::istringstream in(text.substr(text.find("Triangles")));
  std::string keyword;
  std::size_t count = 0;
  in >> keyword >> count;
  ASSERT_EQ(count, mesh.faces.size());
  const std::map<std::array<MeshLabel, 2>, int> ref_of{{{3, 0}, 1}, {{3, 7}, 2}, {{7, 0}, 3}};
  for (const Face& f : mesh.faces) {
    std::size_t a, b, c;
    int ref;
    in >> a >> b >> c >> ref;
    EXPECT_EQ((std::array<VertexId, 3>{VertexId(a - 1), VertexId(b - 1), VertexId(c - 1)}), f.v);
    EXPECT_EQ(ref, ref_of.at({f.inside, f.outside}));
  }
}

TEST(MeditRead, CommentsAnyCaseAnyOrderAndUnknownSections) {
  TempFolder folder;
  // Two tets sharing the face 2-3-4 (1-based), labels 5 and 9; tets before vertices, keywords in odd case,
  // sections volmesh does not use, comments everywhere.
  const std::string text =
      "# written by hand\n"
      "meshversionformatted 1\n"
      "DIMENSION\n3\n"
      "Corners 2\n1 5\n"
      "TETRAHEDRA # two of them\n2\n"
      "1 2 3 4 5\n"
      "2 3 4 5 9   # the second\n"
      "Edges\n2\n1 2 1\n2 3 1\n"
      "Ridges 1 1\n"
      "Triangles 1\n1 2 3 0\n"
      "RequiredVertices 3 1 2 3\n"
      "Vertices\n5\n"
      "0 0 0 1\n1 0 0 1\n0 1 0 1\n0 0 1 1\n"
      "1.0E+00 1 1 2 # scientific notation\n"
      "end\n"
      "anything after End is ignored\n";
  write_bytes(folder / "hand.mesh", text);
  const TetMesh mesh = read_mesh(folder / "hand.mesh");
  ASSERT_EQ(mesh.points.size(), 5u);
  EXPECT_TRUE(mesh.points[4] == (Vec3{1, 1, 1}));
  ASSERT_EQ(mesh.tets.size(), 2u);
  EXPECT_EQ(mesh.tets[0].v, (std::array<VertexId, 4>{0, 1, 2, 3}));
  EXPECT_EQ(mesh.tets[1].v, (std::array<VertexId, 4>{1, 2, 3, 4}));
  EXPECT_EQ(mesh.tets[0].label, 5);
  EXPECT_EQ(mesh.tets[1].label, 9);
  // 3 + 3 outer faces and the shared interface, whatever the Triangles section listed.
  EXPECT_EQ(mesh.faces.size(), 7u);
  expect_same_faces(mesh.faces, derive_faces(mesh));
}

TEST(MeditRead, BadInputNamesFileAndSection) {
  TempFolder folder;
  const std::string head = "MeshVersionFormatted 2\nDimension 3\nVertices\n4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n";
  // A valid file first, so the failures below are the edits' doing.
  EXPECT_EQ(medit_error(folder, head + "Tetrahedra\n1\n1 2 3 4 1\nEnd\n"), "");

  EXPECT_NE(medit_error(folder, head + "Tetrahedra\n2\n1 2 3 4 1\n2 3").find("Tetrahedra"), std::string::npos);
  // Cut inside an entry, after enough blanks that the count alone does not give it away.
  EXPECT_NE(medit_error(folder, head + "Tetrahedra\n2\n1 2 3 4 1\n2 3 4" + std::string(40, ' '))
                .find("Tetrahedra: file ends before entry 2 of 2 (vertex)"),
            std::string::npos);
  EXPECT_NE(medit_error(folder, head + "Tetrahedra\n1000\n1 2 3 4 1\nEnd\n").find("Tetrahedra: entry count 1000"),
            std::string::npos);
  EXPECT_NE(medit_error(folder, head + "Tetrahedra\n1\n1 2 3 5 1\nEnd\n").find("vertex 5 out of range 1..4"),
            std::string::npos);
  EXPECT_NE(medit_error(folder, head + "Tetrahedra\n1\n1 2 3 0 1\nEnd\n").find("(vertex): 0 is out of range"),
            std::string::npos);
  EXPECT_NE(medit_error(folder, head + "Tetrahedra\n1\n1 2 x 4 1\nEnd\n").find("'x' is not an integer"),
            std::string::npos);
  EXPECT_NE(medit_error(folder, "MeshVersionFormatted 2\nVertices\n1\n0 0 0 0\nTetrahedra\n0\nEnd\n").find("Dimension"),
            std::string::npos);
  EXPECT_NE(medit_error(folder, "MeshVersionFormatted 2\nDimension 2\nVertices\n1\n0 0 0\nEnd\n").find("Dimension 2"),
            std::string::npos);
  EXPECT_NE(medit_error(folder, head + "End\n").find("no Tetrahedra"), std::string::npos);
  EXPECT_NE(medit_error(folder, "MeshVersionFormatted 2\nDimension 3\nVertices\n2\n0 0 0 0\n1 nan 0 0\nEnd\n")
                .find("Vertices"),
            std::string::npos);
  // A count too small leaves numbers where the next keyword belongs.
  EXPECT_NE(medit_error(folder, head + "Tetrahedra\n1\n1 2 3 4 1\n1 2 3 4 1\nEnd\n").find("where a keyword belongs"),
            std::string::npos);
  // An unknown section that does not hold a whole number of entries.
  EXPECT_NE(medit_error(folder, head + "Edges\n2\n1 2 0\nTetrahedra\n0\nEnd\n").find("Edges"), std::string::npos);
  EXPECT_NE(medit_error(folder, "this is not\na mesh at all\n"), "");
  EXPECT_NE(medit_error(folder, ""), "");

  // A real file cut in the middle.
  TetMesh box = two_label_box();
  write_mesh(box, folder / "box.mesh");
  const std::string full = read_bytes(folder / "box.mesh");
  const std::string cut = full.substr(0, full.find("Tetrahedra") + (full.size() - full.find("Tetrahedra")) / 2);
  EXPECT_NE(medit_error(folder, cut).find("Tetrahedra"), std::string::npos);
}

// The parts of an .inp file the test checks: nodes, elements with their set, surfaces.
struct Inp {
  std::map<long, Vec3> nodes;
  std::map<long, std::pair<std::array<long, 4>, std::string>> elements;  // id -> nodes, ELSET
  std::map<std::string, std::vector<std::pair<long, int>>> surfaces;     // name -> (element, S number)
};

std::string parameter(const std::string& keyword_line, const std::string& name) {
  const std::size_t at = keyword_line.find(name + "=");
  if (at == std::string::npos) return "";
  const std::size_t start = at + name.size() + 1;
  return keyword_line.substr(start, keyword_line.find(',', start) - start);
}

Inp parse_inp(const fs::path& path) {
  Inp inp;
  std::ifstream in(path);
  std::string line, keyword, set;
  while (std::getline(in, line)) {
    if (line.rfind("**", 0) == 0) continue;
    if (line[0] == '*') {
      keyword = line.substr(0, line.find(','));
      set = keyword == "*ELEMENT" ? parameter(line, "ELSET") : parameter(line, "NAME");
      if (keyword == "*ELEMENT") {
        EXPECT_EQ(parameter(line, "TYPE"), "C3D4");
      } else if (keyword == "*SURFACE") {
        EXPECT_EQ(parameter(line, "TYPE"), "ELEMENT");
      }
      continue;
    }
    for (char& c : line)
      if (c == ',') c = ' ';
    std::istringstream values(line);
    long id;
    if (keyword == "*NODE") {
      Vec3 p;
      values >> id >> p.x >> p.y >> p.z;
      EXPECT_TRUE(inp.nodes.emplace(id, p).second) << "node " << id << " twice";
    } else if (keyword == "*ELEMENT") {
      std::array<long, 4> v;
      values >> id >> v[0] >> v[1] >> v[2] >> v[3];
      EXPECT_TRUE(inp.elements.emplace(id, std::make_pair(v, set)).second) << "element " << id << " twice";
    } else if (keyword == "*SURFACE") {
      std::string face;
      values >> id >> face;
      const bool s_number = face.size() == 2 && face[0] == 'S';
      EXPECT_TRUE(s_number) << line;
      inp.surfaces[set].push_back({id, s_number ? face[1] - '0' : 0});
    }
    EXPECT_FALSE(values.fail()) << line;
  }
  return inp;
}

TEST(AbaqusWrite, EverySurfaceFaceIsTheTriangleOnItsInsideElement) {
  TempFolder folder;
  const TetMesh mesh = two_label_box();
  write_mesh(mesh, folder / "box.inp", kBoxNames);
  expect_no_temporaries(folder.path());
  const Inp inp = parse_inp(folder / "box.inp");

  ASSERT_EQ(inp.nodes.size(), mesh.points.size());
  for (std::size_t i = 0; i < mesh.points.size(); ++i)
    EXPECT_TRUE(inp.nodes.at(long(i) + 1) == mesh.points[i]) << "node " << i + 1;

  // Elements numbered 1..N across the blocks; each tet once, in the set of its label.
  ASSERT_EQ(inp.elements.size(), mesh.tets.size());
  EXPECT_EQ(inp.elements.begin()->first, 1);
  EXPECT_EQ(inp.elements.rbegin()->first, long(mesh.tets.size()));
  std::map<std::array<long, 4>, MeshLabel> label_of_tet;
  for (const Tet& t : mesh.tets)
    label_of_tet[{long(t.v[0]) + 1, long(t.v[1]) + 1, long(t.v[2]) + 1, long(t.v[3]) + 1}] = t.label;
  for (const auto& [id, element] : inp.elements) {
    const auto it = label_of_tet.find(element.first);
    ASSERT_NE(it, label_of_tet.end()) << "element " << id << " is no tet of the mesh";
    EXPECT_EQ(element.second, label_name(kBoxNames, it->second)) << "element " << id;
  }

  // C3D4 faces S1..S4 as node positions (1-based) in the element.
  const int face_nodes[4][3] = {{1, 2, 3}, {1, 4, 2}, {2, 4, 3}, {3, 4, 1}};
  ASSERT_EQ(inp.surfaces.size(), face_label_pairs(mesh).size());
  for (const auto& pair : face_label_pairs(mesh)) {
    const std::string name = pair_name(kBoxNames, pair[0], pair[1]);
    ASSERT_EQ(inp.surfaces.count(name), 1u) << name;
    std::multiset<std::array<VertexId, 3>> expected;
    for (const Face& f : mesh.faces)
      if (f.inside == pair[0] && f.outside == pair[1]) expected.insert(sorted(f.v));
    std::multiset<std::array<VertexId, 3>> found;
    for (const auto& [element_id, s] : inp.surfaces.at(name)) {
      ASSERT_TRUE(s >= 1 && s <= 4) << name;
      const auto& element = inp.elements.at(element_id);
      EXPECT_EQ(element.second, label_name(kBoxNames, pair[0]))
          << name << ": element " << element_id << " is not on the inside";
      std::array<VertexId, 3> v;
      for (int k = 0; k < 3; ++k) v[k] = VertexId(element.first[face_nodes[s - 1][k] - 1] - 1);
      found.insert(sorted(v));
    }
    EXPECT_EQ(found, expected) << name;
  }
}

TEST(AbaqusWrite, TissueNamesBecomeValidSetNames) {
  TempFolder folder;
  const TetMesh mesh = two_label_box();
  write_mesh(mesh, folder / "box.inp", MeshWriteOptions{{{3, "cortical bone"}, {7, "7-brain"}}});
  const std::string text = read_bytes(folder / "box.inp");
  EXPECT_NE(text.find("ELSET=cortical_bone\n"), std::string::npos);
  EXPECT_NE(text.find("ELSET=L7_brain\n"), std::string::npos);
  EXPECT_NE(text.find("NAME=cortical_bone_7_brain\n"), std::string::npos);

  // Abaqus and CalculiX ignore case: two such names would silently become one set.
  try {
    write_mesh(mesh, folder / "clash.inp", MeshWriteOptions{{{3, "Bone"}, {7, "bone"}}});
    ADD_FAILURE() << "no error for names that differ only in case";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
    EXPECT_NE(std::string(e.what()).find("clash.inp"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(folder / "clash.inp"));
  expect_no_temporaries(folder.path());
}

struct StlTriangle {
  std::array<float, 3> normal;
  std::array<std::array<float, 3>, 3> v;
};

std::vector<StlTriangle> read_stl(const fs::path& path) {
  const std::string bytes = read_bytes(path);
  EXPECT_GE(bytes.size(), 84u);
  EXPECT_NE(bytes.rfind("solid", 0), 0u) << "a binary STL header must not start with 'solid'";
  std::uint32_t count;
  std::memcpy(&count, bytes.data() + 80, 4);  // little-endian, as the test hosts are
  EXPECT_EQ(bytes.size(), 84 + 50 * std::size_t{count});
  std::vector<StlTriangle> triangles(count);
  for (std::uint32_t i = 0; i < count && bytes.size() >= 84 + 50 * std::size_t{count}; ++i) {
    std::memcpy(&triangles[i], bytes.data() + 84 + 50 * i, 48);
    std::uint16_t attribute;
    std::memcpy(&attribute, bytes.data() + 84 + 50 * i + 48, 2);
    EXPECT_EQ(attribute, 0);
  }
  return triangles;
}

TEST(StlWrite, BallNormalsPointOutward) {
  TempFolder folder;
  const TetMesh ball = make_ball_mesh({0, 0, 0}, 1.0, 4);
  write_mesh(ball, folder / "ball.stl");
  expect_no_temporaries(folder.path());
  EXPECT_EQ(fs::file_size(folder / "ball.stl"), 84 + 50 * ball.faces.size());
  const std::vector<StlTriangle> triangles = read_stl(folder / "ball.stl");
  ASSERT_EQ(triangles.size(), ball.faces.size());
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    const StlTriangle& t = triangles[i];
    const Vec3 n{t.normal[0], t.normal[1], t.normal[2]};
    const Vec3 centroid{(t.v[0][0] + t.v[1][0] + t.v[2][0]) / 3.0, (t.v[0][1] + t.v[1][1] + t.v[2][1]) / 3.0,
                        (t.v[0][2] + t.v[1][2] + t.v[2][2]) / 3.0};
    EXPECT_NEAR(norm(n), 1, 1e-6) << "triangle " << i;
    EXPECT_GT(dot(n, centroid), 0) << "triangle " << i;
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) EXPECT_EQ(t.v[k][c], static_cast<float>(ball.points[ball.faces[i].v[k]][c]));
  }
}

TEST(StlWrite, OnePairOrAnErrorIfItHasNoFace) {
  TempFolder folder;
  const TetMesh box = two_label_box();
  write_surface(box, folder / "interface.stl", std::array<MeshLabel, 2>{3, 7});
  std::size_t interface_faces = 0;
  for (const Face& f : box.faces) interface_faces += f.inside == 3 && f.outside == 7;
  ASSERT_GT(interface_faces, 0u);
  const std::vector<StlTriangle> triangles = read_stl(folder / "interface.stl");
  ASSERT_EQ(triangles.size(), interface_faces);
  // The interface is the plane x = 1, its normal from bone (3) into brain (7): +x.
  for (const StlTriangle& t : triangles) {
    EXPECT_EQ(t.normal[0], 1.0f);
    for (const auto& v : t.v) EXPECT_EQ(v[0], 1.0f);
  }

  try {
    write_surface(box, folder / "none.stl", std::array<MeshLabel, 2>{7, 3});
    ADD_FAILURE() << "no error for a pair without faces";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
  }
  EXPECT_FALSE(fs::exists(folder / "none.stl"));
  expect_no_temporaries(folder.path());
}

struct Ply {
  std::string header;
  std::vector<Vec3> vertices;
  std::vector<std::array<std::int32_t, 3>> faces;
  std::vector<std::array<std::int32_t, 2>> labels;
};

// The ASCII PLY as written: the header, then a line per vertex ("x y z", read back exactly with from_chars)
// and per face ("3 a b c inside outside").
Ply read_ply(const fs::path& path, std::size_t vertex_count, std::size_t face_count) {
  const std::string bytes = read_bytes(path);
  const std::size_t end = bytes.find("end_header\n");
  Ply ply;
  if (end == std::string::npos) {
    ADD_FAILURE() << "no end_header";
    return ply;
  }
  ply.header = bytes.substr(0, end + 11);
  std::istringstream body(bytes.substr(end + 11));
  std::string line;
  for (std::size_t i = 0; i < vertex_count && std::getline(body, line); ++i) {
    std::istringstream fields(line);
    Vec3 v;
    for (int k = 0; k < 3; ++k) {
      std::string number;
      fields >> number;
      const auto parsed = std::from_chars(number.data(), number.data() + number.size(), v[k]);
      EXPECT_TRUE(parsed.ec == std::errc() && parsed.ptr == number.data() + number.size()) << line;
    }
    ply.vertices.push_back(v);
  }
  for (std::size_t i = 0; i < face_count && std::getline(body, line); ++i) {
    std::istringstream fields(line);
    int corners = 0;
    std::array<std::int32_t, 3> f{};
    std::array<std::int32_t, 2> l{};
    fields >> corners >> f[0] >> f[1] >> f[2] >> l[0] >> l[1];
    EXPECT_TRUE(fields && corners == 3 && (fields >> std::ws).eof()) << line;
    ply.faces.push_back(f);
    ply.labels.push_back(l);
  }
  EXPECT_EQ(ply.vertices.size(), vertex_count);
  EXPECT_EQ(ply.faces.size(), face_count);
  EXPECT_FALSE(std::getline(body, line)) << "a line after the faces: " << line;
  return ply;
}

TEST(PlyWrite, HeaderFacesAndLabels) {
  TempFolder folder;
  const TetMesh box = two_label_box();
  write_mesh(box, folder / "box.ply");
  expect_no_temporaries(folder.path());
  std::set<VertexId> used;
  for (const Face& f : box.faces) used.insert(f.v.begin(), f.v.end());
  const Ply ply = read_ply(folder / "box.ply", used.size(), box.faces.size());
  const std::string header = ply.header;
  // ASCII: meshio 5.0 misreads binary faces with properties (surfaces.cpp says how).
  EXPECT_EQ(header.rfind("ply\nformat ascii 1.0\n", 0), 0u) << header;
  EXPECT_NE(header.find("\nelement vertex " + std::to_string(used.size()) +
                        "\nproperty double x\nproperty double y\nproperty double z\n"),
            std::string::npos)
      << header;
  EXPECT_NE(header.find("\nelement face " + std::to_string(box.faces.size()) +
                        "\nproperty list uchar int vertex_indices\nproperty int inside_label\nproperty int "
                        "outside_label\nend_header\n"),
            std::string::npos)
      << header;
  ASSERT_EQ(ply.faces.size(), box.faces.size());
  for (std::size_t i = 0; i < box.faces.size(); ++i) {
    EXPECT_EQ(ply.labels[i][0], box.faces[i].inside);
    EXPECT_EQ(ply.labels[i][1], box.faces[i].outside);
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(ply.faces[i][k], 0);
      ASSERT_LT(std::size_t(ply.faces[i][k]), ply.vertices.size());
      EXPECT_TRUE(ply.vertices[ply.faces[i][k]] == box.points[box.faces[i].v[k]]) << "face " << i;
    }
  }
}

TEST(PlyWrite, OnePairKeepsOnlyItsVertices) {
  TempFolder folder;
  const TetMesh box = two_label_box();
  write_surface(box, folder / "interface.ply", std::array<MeshLabel, 2>{3, 7});
  std::set<VertexId> used;
  std::size_t faces = 0;
  for (const Face& f : box.faces)
    if (f.inside == 3 && f.outside == 7) {
      used.insert(f.v.begin(), f.v.end());
      ++faces;
    }
  // The 2 x 2 interface squares of the box: 3 x 3 vertices, 8 triangles.
  EXPECT_EQ(used.size(), 9u);
  EXPECT_EQ(faces, 8u);
  const Ply ply = read_ply(folder / "interface.ply", used.size(), faces);
  ASSERT_EQ(ply.vertices.size(), 9u);
  for (const Vec3& v : ply.vertices) EXPECT_EQ(v.x, 1.0);
  for (const auto& l : ply.labels) EXPECT_EQ(l, (std::array<std::int32_t, 2>{3, 7}));
  expect_no_temporaries(folder.path());
}

// Issue 15, row 16 (a full disk): every write and close is checked. Under a file size limit (the shell's
// `ulimit -f`, SIGXFSZ ignored so the write fails with EFBIG instead of killing the process) each writer
// throws CannotCreateOutput naming the file, and leaves no file and no temporary.
TEST(Writers, FailedWriteIsCannotCreateOutputAndLeavesNothing) {
  const TetMesh ball = make_ball_mesh({0, 0, 0}, 1.0, 8);
  constexpr rlim_t kLimitBytes = 4096;
  TempFolder folder;
  for (const std::string name : {"ball.vtu", "ball.vtk", "ball.msh", "ball.mesh", "ball.inp", "ball.stl", "ball.ply", "ball.json"}) {
    const auto write = [&](const fs::path& path) {
      if (path.extension() == ".json")
        write_text_file(path, std::string(2 * kLimitBytes, ' '));
      else
        write_mesh(ball, path);
    };
    const fs::path free = folder / ("free_" + name), limited = folder / ("limited_" + name);
    fs::create_directory(free);
    fs::create_directory(limited);
    write(free / name);
    ASSERT_GT(fs::file_size(free / name), kLimitBytes) << name << " is too small to test the limit";
    try {
      const test_support::FileSizeLimit limit(kLimitBytes);
      write(limited / name);
      ADD_FAILURE() << name << ": written beyond the file size limit";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::CannotCreateOutput) << e.what();
      EXPECT_NE(std::string(e.what()).find((limited / name).string()), std::string::npos) << e.what();
    }
    EXPECT_TRUE(fs::is_empty(limited)) << name << ": left " << fs::directory_iterator(limited)->path();
  }
}

}  // namespace
}  // namespace volmesh
