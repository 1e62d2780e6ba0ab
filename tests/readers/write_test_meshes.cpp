// Writes the test meshes in every format into a folder, with expected.json saying what a reader must find,
// for the tests that open them with real readers and solvers (meshio, Gmsh, CalculiX, dolfinx, VTK): each
// mesh as <name>.vtu (and the vtu-slicer variant <name>_slicer.vtu) .vtk .feb .msh _binary.msh _22.msh .mesh
// .inp .stl .ply, and each of its tissues' closed surfaces as <name>_tissue_<label>.stl .ply .obj .vtp.
//   box:  [0, 2] x [0, 1] x [0, 1] mm, label 3 ("bone") for x < 1 and 7 ("brain") beyond
//   ball: radius 1 mm at the origin, label 1 ("ball"), boundary vertices exactly on the sphere
//   box2: the box of order 2 (10-node tets), straight-sided: every mid-edge node at its edge's midpoint
//   ball2: a coarser ball (6 cubes per axis) of order 2, curved: the mid-edge nodes of its boundary faces moved
//     onto the sphere, so a reader that takes the nodes in a wrong order finds other positions and another
//     curved volume. (From 7 cubes per axis on, the 12 flattest tets at the cube's corners would curve into
//     tets with a negative Jacobian at a vertex: measured with curved_quality.)
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <tuple>

#include "volmesh/mesh/primitives.hpp"
#include "volmesh/mesh/quadratic.hpp"
#include "volmesh/mesh/tissue_surface.hpp"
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
  const TetMesh box2 = [&] {
    TetMesh m = box;
    add_midpoint_nodes(m);
    return m;
  }();
  const TetMesh ball2 = [&] {
    TetMesh m = make_ball_mesh({0, 0, 0}, 1.0, 6);
    add_midpoint_nodes(m);
    for (std::size_t f = 0; f < m.faces.size(); ++f)
      for (int e = 0; e < 3; ++e) {
        Vec3& p = m.edge_nodes.points[m.edge_nodes.face_edges[f][e]];
        p = (1.0 / norm(p)) * p;
      }
    return m;
  }();
  const MeshWriteOptions box_names{{{3, "bone"}, {7, "brain"}}};
  const MeshWriteOptions ball_names{{{1, "ball"}}};
  std::ofstream expected(folder / "expected.json");
  expected << "{\n";
  bool first = true;
  for (const auto& [name, mesh, names] : {std::tuple{"box", &box, &box_names}, std::tuple{"ball", &ball, &ball_names},
                                          std::tuple{"box2", &box2, &box_names}, std::tuple{"ball2", &ball2, &ball_names}}) {
    write_mesh(*mesh, folder / (std::string(name) + ".vtu"), *names);
    write_mesh(*mesh, folder / (std::string(name) + "_slicer.vtu"), MeshFormat::VtuSlicer, *names);
    write_mesh(*mesh, folder / (std::string(name) + ".vtk"), *names);
    write_mesh(*mesh, folder / (std::string(name) + ".feb"), *names);
    write_mesh(*mesh, folder / (std::string(name) + ".msh"), MeshFormat::Msh41Ascii, *names);
    write_mesh(*mesh, folder / (std::string(name) + "_binary.msh"), MeshFormat::Msh41Binary, *names);
    write_mesh(*mesh, folder / (std::string(name) + "_22.msh"), MeshFormat::Msh22Ascii, *names);
    write_mesh(*mesh, folder / (std::string(name) + ".mesh"), *names);
    write_mesh(*mesh, folder / (std::string(name) + ".inp"), *names);
    write_mesh(*mesh, folder / (std::string(name) + ".stl"), *names);
    write_mesh(*mesh, folder / (std::string(name) + ".ply"), *names);
    std::size_t label_count[256] = {};
    for (const Tet& t : mesh->tets) ++label_count[t.label];
    std::set<VertexId> face_vertices;  // the points of the .stl and .ply, which hold the faces alone
    for (const Face& f : mesh->faces) face_vertices.insert(f.v.begin(), f.v.end());
    expected << (first ? "" : ",\n") << "  \"" << name << "\": {\"points\": " << mesh->points.size() << ", \"tets\": " << mesh->tets.size()
             << ", \"faces\": " << mesh->faces.size() << ", \"face_vertices\": " << face_vertices.size()
             << ", \"order\": " << (mesh->quadratic() ? 2 : 1) << ", \"nodes\": " << mesh->node_count();
    // The exact volume of the curved elements (volmesh's Bernstein form of J), for the readers to reproduce.
    if (mesh->quadratic()) {
      char volume[32];
      std::snprintf(volume, sizeof volume, "%.17g", curved_quality(*mesh).volume_mm3);
      expected << ", \"curved_volume_mm3\": " << volume;
    }
    expected << ", \"tets_per_label\": {";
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
    // Each tissue's closed surface: its points, triangles, and triangles per label across them.
    expected << "}, \"tissues\": {";
    bool first_tissue = true;
    for (int l = 0; l < 256; ++l) {
      if (!label_count[l]) continue;
      const TissueSurface surface = tissue_surface(*mesh, l);
      for (const char* extension : {".stl", ".ply", ".obj", ".vtp"})
        write_tissue_surface(surface, folder / (std::string(name) + "_tissue_" + std::to_string(l) + extension), *names);
      std::map<MeshLabel, std::size_t> across;
      for (const MeshLabel n : surface.neighbour) ++across[n];
      expected << (first_tissue ? "" : ", ") << "\"" << l << "\": {\"points\": " << surface.points.size()
               << ", \"triangles\": " << surface.triangles.size() << ", \"neighbours\": {";
      bool first_neighbour = true;
      for (const auto& [n, count] : across) {
        expected << (first_neighbour ? "" : ", ") << "\"" << n << "\": " << count;
        first_neighbour = false;
      }
      expected << "}}";
      first_tissue = false;
    }
    expected << "}}";
    first = false;
  }
  expected << "\n}\n";
  return 0;
}
