// One closed surface per tissue (issue 16): the STL, PLY, OBJ and VTP writers of a TissueSurface, each file
// read back (small readers here; VTK's own for .vtp, as 3D Slicer reads it), and the output patterns.
#include <gtest/gtest.h>

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCommand.h>
#include <vtkFieldData.h>
#include <vtkIdList.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkXMLPolyDataReader.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "file_size_limit.hpp"
#include "test_support.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/mesh/primitives.hpp"
#include "volmesh/mesh/tissue_surface.hpp"
#include "volmesh/mesh_io/mesh_io.hpp"

namespace volmesh {
namespace {

namespace fs = std::filesystem;

using test::expect_no_temporaries;
using test::read_bytes;
using test::TempFolder;

// Three tissues in a 3 x 2 x 2 mm box of anisotropic cells (0.5 x 0.4 x 0.25 mm), rotated and moved far
// from the origin as a patient's LPS frame is: label 5 a block inside label 3 (so 3's surface is an outer
// and an inner shell), label 7 beyond x = 2.5, against 3 across a plane. Volumes: 3 8.8, 5 1.2, 7 2 mm^3.
TetMesh three_tissues() {
  TetMesh mesh = make_box_mesh({0, 0, 0}, {3, 2, 2}, {6, 5, 8}, [](Vec3 c) {
    if (c.x > 2.5) return 7;
    return c.x > 1 && c.x < 2 && c.y > 0.4 && c.y < 1.6 && c.z > 0.5 && c.z < 1.5 ? 5 : 3;
  });
  // A rotation by 30 degrees about (1, 2, 2) / 3 (Rodrigues), then an offset: orientations are kept.
  const Vec3 axis{1.0 / 3, 2.0 / 3, 2.0 / 3};
  const double c = std::sqrt(3.0) / 2, s = 0.5;
  for (Vec3& p : mesh.points) p = c * p + s * cross(axis, p) + (1 - c) * dot(axis, p) * axis + Vec3{-112.5, 37.25, 403};
  return mesh;
}

double tet_volume(const TetMesh& mesh, MeshLabel label) {
  double volume = 0;
  for (const Tet& t : mesh.tets)
    if (t.label == label) volume += signed_volume(mesh, t);
  return volume;
}

const MeshWriteOptions kNames{{{3, "bone"}, {7, "brain"}}};

// A surface as read back: points, triangles into them, and (PLY, VTP) the label across each triangle.
struct ReadSurface {
  std::vector<Vec3> points;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<MeshLabel> neighbour;
};

template <typename T>
T take(const std::string& bytes, std::size_t& at) {
  T value{};
  if (at + sizeof(T) <= bytes.size()) std::memcpy(&value, bytes.data() + at, sizeof(T));  // little-endian, as the test hosts are
  at += sizeof(T);
  return value;
}

// Binary STL: its triangles' corners merged into points by exact position, which is how a closed surface's
// shared vertices come back (each float is the rounded double of one mesh point).
ReadSurface read_stl(const fs::path& path) {
  const std::string bytes = read_bytes(path);
  ReadSurface s;
  std::size_t at = 80;
  const auto count = take<std::uint32_t>(bytes, at);
  EXPECT_EQ(bytes.size(), 84 + 50 * std::size_t{count}) << path;
  if (bytes.size() != 84 + 50 * std::size_t{count}) return s;
  std::map<std::array<float, 3>, std::uint32_t> index;
  for (std::uint32_t t = 0; t < count; ++t) {
    at += 12;  // the normal
    std::array<std::uint32_t, 3> triangle;
    for (std::uint32_t& v : triangle) {
      std::array<float, 3> p;
      for (float& x : p) x = take<float>(bytes, at);
      const auto [it, added] = index.emplace(p, static_cast<std::uint32_t>(s.points.size()));
      if (added) s.points.push_back({p[0], p[1], p[2]});
      v = it->second;
    }
    EXPECT_EQ(take<std::uint16_t>(bytes, at), 0);
    s.triangles.push_back(triangle);
  }
  return s;
}

// The PLY header the writer promises, then the ASCII body: "x y z" per point (read back exactly with
// from_chars), "3 a b c neighbour" per triangle.
ReadSurface read_ply(const fs::path& path) {
  const std::string bytes = read_bytes(path);
  ReadSurface s;
  const std::size_t end = bytes.find("end_header\n");
  if (end == std::string::npos) {
    ADD_FAILURE() << path << ": no end_header";
    return s;
  }
  std::istringstream header(bytes.substr(0, end));
  std::size_t points = 0, triangles = 0;
  std::vector<std::string> properties;
  for (std::string line; std::getline(header, line);) {
    if (line.rfind("element vertex ", 0) == 0) points = std::stoul(line.substr(15));
    if (line.rfind("element face ", 0) == 0) triangles = std::stoul(line.substr(13));
    if (line.rfind("property ", 0) == 0) properties.push_back(line);
  }
  EXPECT_EQ(properties, (std::vector<std::string>{"property double x", "property double y", "property double z",
                                                  "property list uchar int vertex_indices", "property int neighbour"}));
  std::istringstream body(bytes.substr(end + 11));
  std::string line;
  for (std::size_t i = 0; i < points && std::getline(body, line); ++i) {
    std::istringstream fields(line);
    Vec3 p;
    for (int k = 0; k < 3; ++k) {
      std::string number;
      fields >> number;
      const auto parsed = std::from_chars(number.data(), number.data() + number.size(), p[k]);
      EXPECT_TRUE(parsed.ec == std::errc() && parsed.ptr == number.data() + number.size()) << path << ": " << line;
    }
    s.points.push_back(p);
  }
  for (std::size_t i = 0; i < triangles && std::getline(body, line); ++i) {
    std::istringstream fields(line);
    int corners = 0;
    std::array<std::uint32_t, 3> t{};
    MeshLabel neighbour = 0;
    fields >> corners >> t[0] >> t[1] >> t[2] >> neighbour;
    EXPECT_TRUE(fields && corners == 3 && (fields >> std::ws).eof()) << path << ": " << line;
    s.triangles.push_back(t);
    s.neighbour.push_back(neighbour);
  }
  EXPECT_EQ(s.points.size(), points) << path;
  EXPECT_EQ(s.triangles.size(), triangles) << path;
  EXPECT_FALSE(std::getline(body, line)) << path << ": a line after the triangles: " << line;
  return s;
}

// OBJ as written: comment lines, "v x y z", "f a b c" (1-based, no texture or normal indices).
ReadSurface read_obj(const fs::path& path) {
  std::istringstream in(read_bytes(path));
  ReadSurface s;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string kind;
    fields >> kind;
    if (kind == "v") {
      Vec3 p;
      for (int k = 0; k < 3; ++k) {
        std::string number;
        fields >> number;
        // from_chars: exactly the double the decimals denote, as to_chars wrote them.
        const auto parsed = std::from_chars(number.data(), number.data() + number.size(), p[k]);
        EXPECT_TRUE(parsed.ec == std::errc() && parsed.ptr == number.data() + number.size()) << line;
      }
      s.points.push_back(p);
    } else if (kind == "f") {
      std::array<std::uint32_t, 3> t;
      for (std::uint32_t& v : t) {
        long long one_based = 0;
        fields >> one_based;
        EXPECT_GE(one_based, 1) << line;
        v = static_cast<std::uint32_t>(one_based - 1);
      }
      s.triangles.push_back(t);
    } else {
      ADD_FAILURE() << path << ": unexpected line " << line;
    }
  }
  return s;
}

// VTK's XML PolyData reader, as 3D Slicer reads a .vtp model; any error or warning it reports fails.
class VtkMessages : public vtkCommand {
 public:
  static VtkMessages* New() { return new VtkMessages; }
  void Execute(vtkObject*, unsigned long, void* data) override { text += data ? static_cast<const char*>(data) : "?"; }
  std::string text;
};

vtkSmartPointer<vtkPolyData> read_vtk_poly_data(const fs::path& path) {
  vtkNew<vtkXMLPolyDataReader> reader;
  vtkNew<VtkMessages> messages;
  reader->AddObserver(vtkCommand::ErrorEvent, messages);
  reader->AddObserver(vtkCommand::WarningEvent, messages);
  reader->SetFileName(path.c_str());
  reader->Update();
  EXPECT_TRUE(messages->text.empty()) << path << ": " << messages->text;
  return reader->GetOutput();
}

ReadSurface read_vtp(const fs::path& path) {
  const vtkSmartPointer<vtkPolyData> data = read_vtk_poly_data(path);
  ReadSurface s;
  for (vtkIdType i = 0; i < data->GetNumberOfPoints(); ++i) {
    double p[3];
    data->GetPoint(i, p);
    s.points.push_back({p[0], p[1], p[2]});
  }
  EXPECT_EQ(data->GetNumberOfCells(), data->GetNumberOfPolys()) << path << ": cells other than polygons";
  vtkNew<vtkIdList> ids;
  vtkCellArray* polys = data->GetPolys();
  for (vtkIdType c = 0; c < polys->GetNumberOfCells(); ++c) {
    polys->GetCellAtId(c, ids);
    EXPECT_EQ(ids->GetNumberOfIds(), 3) << path << ": cell " << c;
    if (ids->GetNumberOfIds() != 3) continue;
    s.triangles.push_back({static_cast<std::uint32_t>(ids->GetId(0)), static_cast<std::uint32_t>(ids->GetId(1)), static_cast<std::uint32_t>(ids->GetId(2))});
  }
  auto* neighbour = vtkIntArray::SafeDownCast(data->GetCellData()->GetArray("Neighbour"));
  EXPECT_NE(neighbour, nullptr) << path << ": no Int32 cell data Neighbour";
  if (neighbour)
    for (vtkIdType c = 0; c < neighbour->GetNumberOfValues(); ++c) s.neighbour.push_back(neighbour->GetValue(c));
  return s;
}

ReadSurface read_back(SurfaceFormat format, const fs::path& path) {
  switch (format) {
    case SurfaceFormat::Stl: return read_stl(path);
    case SurfaceFormat::Ply: return read_ply(path);
    case SurfaceFormat::Obj: return read_obj(path);
    case SurfaceFormat::Vtp: return read_vtp(path);
  }
  return {};
}

// Every edge in exactly two triangles, once in each direction: closed, and oriented consistently.
void expect_closed(const ReadSurface& s, const std::string& what) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (const auto& t : s.triangles) {
    for (const std::uint32_t v : t) ASSERT_LT(v, s.points.size()) << what;
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  }
  std::size_t bad = 0;
  for (const auto& [edge, count] : directed) {
    const auto reverse = directed.find({edge.second, edge.first});
    bad += count != 1 || reverse == directed.end() || reverse->second != 1;
  }
  EXPECT_EQ(bad, 0u) << what << ": directed edges not matched by exactly one reverse edge";
}

// The volume the triangles enclose (divergence theorem), about a point of the surface: a closed surface's is
// the same about any point, and one near it keeps the float coordinates of an STL from cancelling badly.
double enclosed_volume(const ReadSurface& s) {
  if (s.points.empty()) return 0;
  const Vec3 o = s.points.front();
  double six_v = 0;
  for (const auto& t : s.triangles) six_v += dot(s.points[t[0]] - o, cross(s.points[t[1]] - o, s.points[t[2]] - o));
  return six_v / 6;
}

// The triangles as position triples, rotated to start at their smallest corner (so the same triangle with
// the same orientation compares equal whatever corner a file starts at).
using Corner = std::array<double, 3>;
using Triangle = std::array<Corner, 3>;
std::set<Triangle> triangles_by_position(const ReadSurface& s) {
  std::set<Triangle> out;
  for (const auto& t : s.triangles) {
    Triangle tri;
    for (int k = 0; k < 3; ++k) tri[k] = {s.points[t[k]].x, s.points[t[k]].y, s.points[t[k]].z};
    while (!(tri[0] < tri[1] && tri[0] < tri[2])) std::rotate(tri.begin(), tri.begin() + 1, tri.end());
    out.insert(tri);
  }
  return out;
}
Triangle reversed(Triangle t) {
  std::swap(t[1], t[2]);
  return t;
}

std::size_t faces_between(const TetMesh& mesh, MeshLabel a, MeshLabel b) {
  std::size_t n = 0;
  for (const Face& f : mesh.faces) n += (f.inside == a && f.outside == b) || (f.inside == b && f.outside == a);
  return n;
}

// A coordinate as the format stores it: STL rounds to float, the others keep the double.
double stored(SurfaceFormat format, double x) { return format == SurfaceFormat::Stl ? static_cast<float>(x) : x; }

class TissueSurfaceFiles : public ::testing::TestWithParam<SurfaceFormat> {
 protected:
  fs::path write(MeshLabel label) {
    const fs::path path = folder_ / ("tissue_" + std::to_string(label) + extension());
    write_tissue_surface(tissue_surface(mesh_, label), path, kNames);
    return path;
  }
  std::string extension() const {
    switch (GetParam()) {
      case SurfaceFormat::Stl: return ".stl";
      case SurfaceFormat::Ply: return ".ply";
      case SurfaceFormat::Obj: return ".obj";
      case SurfaceFormat::Vtp: return ".vtp";
    }
    return "";
  }
  const TetMesh mesh_ = three_tissues();
  TempFolder folder_;
};

TEST_P(TissueSurfaceFiles, EachIsClosedOutwardAndEnclosesItsTissuesVolume) {
  // Relative: STL's float coordinates, 400 mm from the origin, are good to about 3e-5 mm; doubles to rounding.
  const double tolerance = GetParam() == SurfaceFormat::Stl ? 1e-3 : 1e-9;
  for (const auto& [label, volume_mm3] : std::map<MeshLabel, double>{{3, 8.8}, {5, 1.2}, {7, 2.0}}) {
    const fs::path path = write(label);
    expect_no_temporaries(folder_.path());
    const ReadSurface s = read_back(GetParam(), path);
    const TissueSurface expected = tissue_surface(mesh_, label);
    ASSERT_EQ(s.triangles.size(), expected.triangles.size()) << path;
    ASSERT_EQ(s.points.size(), expected.points.size()) << path;
    expect_closed(s, path.string());
    EXPECT_NEAR(tet_volume(mesh_, label), volume_mm3, 1e-9 * volume_mm3);
    EXPECT_NEAR(enclosed_volume(s), volume_mm3, tolerance * volume_mm3) << path;
    // The mesh's coordinates (world LPS mm) in the surface's order; STL has no shared points to compare,
    // its triangles are compared below.
    if (GetParam() != SurfaceFormat::Stl) {
      for (std::size_t i = 0; i < s.points.size(); ++i) EXPECT_TRUE(s.points[i] == expected.points[i]) << path << " point " << i;
    }
    const std::set<Triangle> read = triangles_by_position(s);
    for (const auto& t : expected.triangles) {
      Triangle tri;
      for (int k = 0; k < 3; ++k)
        for (int a = 0; a < 3; ++a) tri[k][a] = stored(GetParam(), expected.points[t[k]][a]);
      while (!(tri[0] < tri[1] && tri[0] < tri[2])) std::rotate(tri.begin(), tri.begin() + 1, tri.end());
      EXPECT_EQ(read.count(tri), 1u) << path << ": a triangle of the tissue is missing or turned";
    }
  }
}

TEST_P(TissueSurfaceFiles, AnInterfaceIsInBothFilesWithTheSameVerticesTurnedOver) {
  std::map<MeshLabel, std::set<Triangle>> triangles;
  for (const MeshLabel label : {3, 5, 7}) triangles[label] = triangles_by_position(read_back(GetParam(), write(label)));
  for (const auto& [a, b] : {std::pair{3, 7}, std::pair{3, 5}, std::pair{5, 7}}) {
    std::size_t shared = 0, turned = 0;
    for (const Triangle& t : triangles[a]) {
      shared += triangles[b].count(t);
      turned += triangles[b].count(reversed(t));
    }
    EXPECT_EQ(shared, 0u) << a << " and " << b << ": a triangle with the same orientation in both";
    EXPECT_EQ(turned, faces_between(mesh_, a, b)) << a << " and " << b;
  }
  EXPECT_GT(faces_between(mesh_, 3, 7), 0u);
  EXPECT_GT(faces_between(mesh_, 3, 5), 0u);
  EXPECT_EQ(faces_between(mesh_, 5, 7), 0u);
}

TEST_P(TissueSurfaceFiles, SayLpsAndNameTheTissue) {
  const std::string bytes = read_bytes(write(3));
  switch (GetParam()) {
    case SurfaceFormat::Stl:
      EXPECT_EQ(bytes.substr(0, 36), std::string("SPACE=LPS mm, volmesh tissue 3 bone\0", 36));
      break;
    case SurfaceFormat::Ply:
      EXPECT_EQ(bytes.rfind("ply\nformat ascii 1.0\ncomment SPACE=LPS mm, volmesh tissue 3 bone\n", 0), 0u) << bytes.substr(0, 200);
      break;
    case SurfaceFormat::Obj: EXPECT_EQ(bytes.rfind("# SPACE=LPS mm, volmesh tissue 3 bone\n", 0), 0u) << bytes.substr(0, 200); break;
    case SurfaceFormat::Vtp: {
      const vtkSmartPointer<vtkPolyData> data = read_vtk_poly_data(folder_ / "tissue_3.vtp");
      auto* space = vtkStringArray::SafeDownCast(data->GetFieldData()->GetAbstractArray("SPACE"));
      ASSERT_NE(space, nullptr) << "no field data SPACE";
      ASSERT_EQ(space->GetNumberOfValues(), 1);
      EXPECT_EQ(space->GetValue(0), "LPS");
      auto* label = vtkIntArray::SafeDownCast(data->GetFieldData()->GetArray("Label"));
      ASSERT_NE(label, nullptr) << "no Int32 field data Label";
      ASSERT_EQ(label->GetNumberOfValues(), 1);
      EXPECT_EQ(label->GetValue(0), 3);
      auto* name = vtkStringArray::SafeDownCast(data->GetFieldData()->GetAbstractArray("Name"));
      ASSERT_NE(name, nullptr) << "no field data Name";
      ASSERT_EQ(name->GetNumberOfValues(), 1);
      EXPECT_EQ(name->GetValue(0), "bone");
      break;
    }
  }
}

// Issue 15, row 16 (a full disk), for these writers too: CannotCreateOutput naming the file, nothing left.
TEST_P(TissueSurfaceFiles, FailedWriteIsCannotCreateOutputAndLeavesNothing) {
  const TissueSurface surface = tissue_surface(mesh_, 3);
  const fs::path free = write(3);
  const auto limit_bytes = static_cast<rlim_t>(fs::file_size(free) / 2);
  const fs::path limited = folder_ / "limited";
  fs::create_directory(limited);
  const fs::path path = limited / free.filename();
  try {
    const test_support::FileSizeLimit limit(limit_bytes);
    write_tissue_surface(surface, path, kNames);
    ADD_FAILURE() << path << ": written beyond the file size limit";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::CannotCreateOutput) << e.what();
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(limited)) << "left " << fs::directory_iterator(limited)->path();
}

TEST_P(TissueSurfaceFiles, ASurfaceNamingAMissingPointIsRefusedBeforeAnyFile) {
  TissueSurface surface = tissue_surface(mesh_, 5);
  surface.triangles.back()[1] = static_cast<std::uint32_t>(surface.points.size());
  const fs::path path = folder_ / ("bad" + extension());
  try {
    write_tissue_surface(surface, path);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidArgument) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind(path.string() + ": a triangle names point ", 0), 0u) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(folder_.path()));
}

std::string format_name(const ::testing::TestParamInfo<SurfaceFormat>& info) {
  switch (info.param) {
    case SurfaceFormat::Stl: return "Stl";
    case SurfaceFormat::Ply: return "Ply";
    case SurfaceFormat::Obj: return "Obj";
    case SurfaceFormat::Vtp: return "Vtp";
  }
  return "Unknown";
}

INSTANTIATE_TEST_SUITE_P(Formats, TissueSurfaceFiles,
                         ::testing::Values(SurfaceFormat::Stl, SurfaceFormat::Ply, SurfaceFormat::Obj, SurfaceFormat::Vtp), format_name);

// PLY and VTP say which tissue lies across each triangle, and both tissues' files say it of an interface.
TEST(TissueSurfaceNeighbours, PlyAndVtpGiveTheLabelAcrossEachTriangle) {
  const TetMesh mesh = three_tissues();
  TempFolder folder;
  for (const auto& [format, extension] : {std::pair{SurfaceFormat::Ply, ".ply"}, std::pair{SurfaceFormat::Vtp, ".vtp"}}) {
    for (const MeshLabel label : {3, 5, 7}) {
      const fs::path path = folder / (std::to_string(label) + extension);
      write_tissue_surface(tissue_surface(mesh, label), path);
      const ReadSurface s = read_back(format, path);
      ASSERT_EQ(s.neighbour.size(), s.triangles.size()) << path;
      std::map<MeshLabel, std::size_t> across;
      for (const MeshLabel n : s.neighbour) ++across[n];
      std::map<MeshLabel, std::size_t> expected;
      for (const Face& f : mesh.faces) {
        if (f.inside == label) ++expected[f.outside];
        if (f.outside == label) ++expected[f.inside];
      }
      EXPECT_EQ(across, expected) << path;
      EXPECT_EQ(across.count(label), 0u) << path;
    }
  }
}

TEST(SurfaceFormatFor, ByExtensionAndAVolumeFormatSaysSo) {
  EXPECT_EQ(surface_format_for("a/b.STL"), SurfaceFormat::Stl);
  EXPECT_EQ(surface_format_for("b.ply"), SurfaceFormat::Ply);
  EXPECT_EQ(surface_format_for("b.Obj"), SurfaceFormat::Obj);
  EXPECT_EQ(surface_format_for("b.vtp"), SurfaceFormat::Vtp);
  for (const auto& [path, says] : {std::pair{"m/b.vtu", "m/b.vtu: .vtu is a volume mesh format"}, std::pair{"b.msh", "b.msh: .msh is a volume mesh format"},
                                   std::pair{"b.off", "b.off: unknown surface format"}}) {
    try {
      surface_format_for(path);
      ADD_FAILURE() << path;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
      EXPECT_EQ(std::string(e.what()).rfind(says, 0), 0u) << e.what();
    }
  }
}

TEST(SurfacePattern, ABraceAnywhereMakesAPattern) {
  EXPECT_TRUE(is_surface_pattern("surf/{label}.stl"));
  EXPECT_TRUE(is_surface_pattern("{name}.vtp"));
  EXPECT_TRUE(is_surface_pattern("surf/{lable}.stl"));
  EXPECT_TRUE(is_surface_pattern("{label}/a.stl"));
  EXPECT_TRUE(is_surface_pattern("a}.stl"));
  EXPECT_FALSE(is_surface_pattern("surf/label.stl"));
  EXPECT_FALSE(is_surface_pattern("mesh.vtu"));
}

TEST(SurfacePattern, CheckGivesTheFormatOfTheExtensionAfterThePlaceholders) {
  EXPECT_EQ(check_surface_pattern("surf/{label}.stl"), SurfaceFormat::Stl);
  EXPECT_EQ(check_surface_pattern("models/{name}.vtp"), SurfaceFormat::Vtp);
  EXPECT_EQ(check_surface_pattern("case7_{name}_{label}.surface.PLY"), SurfaceFormat::Ply);
  EXPECT_EQ(check_surface_pattern("/abs/{label}{name}.obj"), SurfaceFormat::Obj);
}

TEST(SurfacePattern, CheckRefusesWhatCouldNotBeAFileOfEachTissue) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"surf/{foo}.stl", "surf/{foo}.stl: unknown placeholder {foo} (expected {label} or {name})"},
      {"surf/{Label}.stl", "surf/{Label}.stl: unknown placeholder {Label}"},
      {"surf/{label.stl", "surf/{label.stl: a '{' that is not closed"},
      {"surf/label}.stl", "surf/label}.stl: a '}' that closes no placeholder"},
      {"surf/{label}}.stl", "surf/{label}}.stl: a '}' that closes no placeholder"},
      {"{label}/mesh.stl", "{label}/mesh.stl: placeholders may stand in the file name only"},
      {"surf/{label}.vtu", "surf/{label}.vtu: .vtu is a volume mesh format"},
      {"surf/{label}.msh", "surf/{label}.msh: .msh is a volume mesh format"},
      {"surf/{label}.off", "surf/{label}.off: unknown surface format"},
      {"surf/{name}", "surf/{name}: the file name must end in .stl .ply .obj or .vtp after its last placeholder"},
      {"surf/a.{name}", "surf/a.{name}: the file name must end in"},
  };
  for (const auto& [pattern, says] : cases) {
    try {
      check_surface_pattern(pattern);
      ADD_FAILURE() << pattern << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::InvalidArgument) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind(says, 0), 0u) << e.what();
    }
  }
}

TEST(SurfacePattern, PathsHaveTheLabelsValueAndName) {
  const std::vector<fs::path> paths = surface_paths("surf/{name}-{label}.stl", {3, 5, 7}, kNames);
  EXPECT_EQ(paths, (std::vector<fs::path>{"surf/bone-3.stl", "surf/label_5-5.stl", "surf/brain-7.stl"}));
  EXPECT_EQ(surface_paths("{label}.vtp", {12}, {}), std::vector<fs::path>{"12.vtp"});
  // A name with non-ASCII letters, dots or spaces is a file name like any other.
  EXPECT_EQ(surface_paths("{name}.obj", {1}, MeshWriteOptions{{{1, "Gehirn weiß.v2"}}}), std::vector<fs::path>{"Gehirn weiß.v2.obj"});
}

void expect_paths_refused(const fs::path& pattern, const std::vector<MeshLabel>& labels, const MeshWriteOptions& names, const std::string& says) {
  try {
    surface_paths(pattern, labels, names);
    ADD_FAILURE() << pattern << " accepted for " << says;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidArgument) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind(pattern.string() + ": ", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
  }
}

TEST(SurfacePattern, PathsRefuseNamesThatAreNoFileName) {
  expect_paths_refused("s/{name}.stl", {1, 2}, MeshWriteOptions{{{2, "left/right"}}}, "the name of label 2 (\"left/right\") has a '/'");
  expect_paths_refused("s/{name}.stl", {2}, MeshWriteOptions{{{2, "a\\b"}}}, "has a '\\'");
  expect_paths_refused("s/{name}.stl", {2}, MeshWriteOptions{{{2, "a\nb"}}}, "has a control byte");
  expect_paths_refused("s/{name}.stl", {2}, MeshWriteOptions{{{2, ""}}}, "is empty");
  expect_paths_refused("s/{name}.stl", {2}, MeshWriteOptions{{{2, ".hidden"}}}, "label 2's file .hidden.stl would be hidden");
  expect_paths_refused("s/{name}.stl", {2}, MeshWriteOptions{{{2, std::string(252, 'x')}}}, "label 2's file name would be 256 bytes long, over 255");
  // Through {label} only, the names do not matter.
  EXPECT_EQ(surface_paths("s/{label}.stl", {2}, MeshWriteOptions{{{2, "left/right"}}}), std::vector<fs::path>{"s/2.stl"});
  EXPECT_EQ(surface_paths("s/{name}.stl", {2}, MeshWriteOptions{{{2, std::string(251, 'x')}}}).front().filename().string().size(), 255u);
}

TEST(SurfacePattern, PathsRefuseTwoLabelsOfOneFile) {
  expect_paths_refused("s/{name}.stl", {1, 4, 9}, MeshWriteOptions{{{1, "bone"}, {4, "skin"}, {9, "bone"}}},
                       "labels 1 and 9 would both write bone.stl; use {label}, or give the tissues distinct names");
  expect_paths_refused("s/{name}.stl", {1, 9}, MeshWriteOptions{{{1, "Bone"}, {9, "bone"}}},
                       "labels 1 and 9 would both write Bone.stl and bone.stl (the same file where letter case is ignored)");
  // An unnamed label's name can be a named one's.
  expect_paths_refused("s/{name}.stl", {5, 6}, MeshWriteOptions{{{6, "label_5"}}}, "labels 5 and 6 would both write label_5.stl");
  EXPECT_EQ(surface_paths("s/{name}_{label}.stl", {1, 9}, MeshWriteOptions{{{1, "bone"}, {9, "bone"}}}).size(), 2u);
}

}  // namespace
}  // namespace volmesh
