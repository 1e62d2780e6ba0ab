// The format back ends behind write_mesh / read_mesh (private to the mesh_io module). Each writes to the
// exact path it is given (the dispatcher hands it the temporary of an AtomicOutput) and throws
// Error(CannotCreateOutput) naming `target` (the user's path) if it cannot; readers throw as mesh_io.hpp says.
#pragma once

#include <array>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "volmesh/mesh_io/mesh_io.hpp"

namespace volmesh::detail {

// `value` as %.17g would write it (17 significant digits read back to the same double), but independent of
// the C locale, which a host program (a Slicer module) may have set to use a decimal comma: for the text
// formats' coordinates (.inp, .mesh, .feb).
inline void append_number(std::string& line, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 17);
  line.append(buffer, result.ptr);
}

// A writer's file, opened for writing; throws Error(CannotCreateOutput) naming `target` if it cannot be.
std::ofstream open_for_writing(const std::filesystem::path& file, const std::string& target);
// Throws Error(CannotCreateOutput) naming `target` and the system's reason if a write to `out` failed
// (disk full, the file size limit): called after each chunk, it stops a writer at its first failed write.
void check_written(const std::ofstream& out, const std::string& target);
// Flushes and closes `out`, checking both: the end of every writer (the last buffered bytes reach the disk at
// the flush, and a network file system may report a failed write only at close).
void close_checked(std::ofstream& out, const std::string& target);

// quadratic_nodes.cpp: order 2 (mesh.quadratic()). Writers write node id k (mesh.node(k): the vertices, then the
// mid-edge nodes) as node k + 1 of the file and each tet's and face's nodes in their format's order.
// Throws Error(InvalidArgument) naming `target` unless the edge nodes cover every tet and face and name existing nodes.
void check_edge_nodes(const TetMesh& mesh, const std::string& target);
// For the readers of 10-node tetrahedra: `mesh.points` holds every node of the file, `mesh.tets` the corner nodes
// and `tet_edge_nodes` (per tet, in the order of kTetEdges) the mid-edge nodes, all as indices into mesh.points.
// Moves the mid-edge nodes into mesh.edge_nodes, keeping the file's order among the vertices and among the mid-edge
// nodes (so a file volmesh wrote, vertices first, reads back with the same ids), then derives the faces and their
// edge nodes. Throws Error(BadData) naming `source` (nodes counted from 1 in the file's order) if a node is both a
// corner and a mid-edge node, or the tets around an edge do not share its mid-edge node.
void split_edge_nodes(TetMesh& mesh, const std::vector<std::array<VertexId, 6>>& tet_edge_nodes, const std::string& source);

// gmsh.cpp
void write_msh(const TetMesh& mesh, const std::filesystem::path& file, MeshFormat format, const MeshWriteOptions& options,
               const std::string& target);
TetMesh read_msh(const std::filesystem::path& path);

// medit.cpp
void write_medit(const TetMesh& mesh, const std::filesystem::path& file, const MeshWriteOptions& options, const std::string& target);
TetMesh read_medit(const std::filesystem::path& path);

// abaqus.cpp
void write_abaqus(const TetMesh& mesh, const std::filesystem::path& file, const MeshWriteOptions& options, const std::string& target);

// febio.cpp
void write_febio(const TetMesh& mesh, const std::filesystem::path& file, const MeshWriteOptions& options, const std::string& target);

// surfaces.cpp: STL (binary) and PLY (ASCII) of the selected faces
void write_stl(const TetMesh& mesh, const std::filesystem::path& file, std::optional<std::array<MeshLabel, 2>> pair,
               const std::string& target);
void write_ply(const TetMesh& mesh, const std::filesystem::path& file, std::optional<std::array<MeshLabel, 2>> pair,
               const std::string& target);

// surfaces.cpp: one tissue's closed surface as STL (binary), PLY (ASCII) and OBJ (ASCII);
// `name` is the tissue's, written into the file. The surface is checked (check_tissue_surface) first.
void write_tissue_stl(const TissueSurface& surface, const std::filesystem::path& file, const std::string& name, const std::string& target);
void write_tissue_ply(const TissueSurface& surface, const std::filesystem::path& file, const std::string& name, const std::string& target);
void write_tissue_obj(const TissueSurface& surface, const std::filesystem::path& file, const std::string& name, const std::string& target);
// Throws Error(InvalidArgument) naming `target` if a triangle names a point `surface` lacks, the neighbours
// are not one per triangle, or the counts exceed what the formats' 32-bit fields hold.
void check_tissue_surface(const TissueSurface& surface, const std::string& target);

// vtu.cpp (VTK): one tissue's closed surface as VTK XML PolyData
void write_tissue_vtp(const TissueSurface& surface, const std::filesystem::path& file, const std::string& name, const std::string& target);

// vtu.cpp (VTK): `faces_file` receives the triangles ("<stem>.faces.vtu"); `format` Vtu or VtuSlicer (both files
// with field data SPACE = "LPS"); the tets' file names each tissue (add_tissue_names)
void write_vtu(const TetMesh& mesh, const std::filesystem::path& file, const std::filesystem::path& faces_file, MeshFormat format,
               const MeshWriteOptions& options, const std::string& target);
TetMesh read_vtu(const std::filesystem::path& path);
// vtu.cpp (VTK): the legacy binary .vtk (version 4.2) of the tets, the .vtu's cell data, SPACE=LPS in its header
void write_vtk_legacy(const TetMesh& mesh, const std::filesystem::path& file, const std::string& target, int threads);

}  // namespace volmesh::detail
