// Writes the test meshes in every format into a folder, with expected.json saying what a reader must find,
// for the tests that open them with real readers and solvers (meshio, Gmsh, CalculiX, dolfinx, VTK).
//   box:  [0, 2] x [0, 1] x [0, 1] mm, label 3 ("bone") for x < 1 and 7 ("brain") beyond
//   ball: radius 1 mm at the origin, label 1 ("ball"), boundary vertices exactly on the sphere
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>

#include "volmesh/mesh/primitives.hpp"
#include "volmesh/mesh_io/mesh_io.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: write_test_meshes FOLDER\n");
    return 64;
  }
  using namespace volmesh;
  const std::filesystem::path folder = argv[1];
  std::filesystem::create_directories(folder);
  const TetMesh box = make_box_mesh({0, 0, 0}, {2, 1, 1}, {8, 4, 4}, [](Vec3 c) { return c.x < 1 ? 3 : 7; });
  const TetMesh ball = make_ball_mesh({0, 0, 0}, 1.0, 8);
  const MeshWriteOptions box_names{{{3, "bone"}, {7, "brain"}}};
  const MeshWriteOptions ball_names{{{1, "ball"}}};
  std::ofstream expected(folder / "expected.json");
  expected << "{\n";
  bool first = true;
  for (const auto& [name, mesh, names] : {std::tuple{"box", &box, &box_names}, std::tuple{"ball", &ball, &ball_names}}) {
    write_mesh(*mesh, folder / (std::string(name) + ".vtu"), *names);
    write_mesh(*mesh, folder / (std::string(name) + ".msh"), MeshFormat::Msh41Ascii, *names);
    write_mesh(*mesh, folder / (std::string(name) + "_binary.msh"), MeshFormat::Msh41Binary, *names);
    write_mesh(*mesh, folder / (std::string(name) + "_22.msh"), MeshFormat::Msh22Ascii, *names);
    write_mesh(*mesh, folder / (std::string(name) + ".mesh"), *names);
    write_mesh(*mesh, folder / (std::string(name) + ".inp"), *names);
    write_mesh(*mesh, folder / (std::string(name) + ".stl"), *names);
    write_mesh(*mesh, folder / (std::string(name) + ".ply"), *names);
    std::size_t label_count[256] = {};
    for (const Tet& t : mesh->tets) ++label_count[t.label];
    expected << (first ? "" : ",\n") << "  \"" << name << "\": {\"points\": " << mesh->points.size() << ", \"tets\": " << mesh->tets.size()
             << ", \"faces\": " << mesh->faces.size() << ", \"tets_per_label\": {";
    bool first_label = true;
    for (int l = 0; l < 256; ++l)
      if (label_count[l]) {
        expected << (first_label ? "" : ", ") << "\"" << l << "\": " << label_count[l];
        first_label = false;
      }
    expected << "}, \"label_names\": {";
    first_label = true;
    for (const auto& [label, label_name] : names->label_names) {
      expected << (first_label ? "" : ", ") << "\"" << label << "\": \"" << label_name << "\"";
      first_label = false;
    }
    expected << "}, \"face_pairs\": {";
    bool first_pair = true;
    for (const auto& pair : face_label_pairs(*mesh)) {
      std::size_t n = 0;
      for (const Face& f : mesh->faces) n += f.inside == pair[0] && f.outside == pair[1];
      expected << (first_pair ? "" : ", ") << "\"" << pair[0] << "_" << pair[1] << "\": " << n;
      first_pair = false;
    }
    expected << "}}";
    first = false;
  }
  expected << "\n}\n";
  return 0;
}
