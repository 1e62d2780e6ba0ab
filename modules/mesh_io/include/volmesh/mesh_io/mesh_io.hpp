// Writing and reading tetrahedral meshes in the formats solvers and viewers read.
//
// Formats (by extension, or forced with MeshFormat):
//   .vtu   VTK XML unstructured grid (through VTK): cell data "Label" (Int32) and "MinDihedral" (Float64); the
//          boundary and interface triangles go to a second file "<stem>.faces.vtu" with cell data "LabelPair"
//          (2 x Int32). No field data: meshio 5.0 reads no string array, and 3D Slicer (4.11 on) takes a .vtu
//          without SPACE as LPS, logging a warning. MeshFormat::VtuSlicer ("vtu-slicer", the Slicer module's)
//          adds field data "SPACE" = "LPS" (a string array, the one form Slicer reads from a .vtu) to both
//          files, so Slicer places them over the image whatever its default; meshio 5.0 cannot read those.
//          vtu.cpp's add_space_lps cites where Slicer reads what.
//   .vtk   VTK legacy (binary, version 4.2) unstructured grid of the tets, same cell data; header line
//          "SPACE=LPS mm, volmesh tetrahedral mesh", where Slicer reads SPACE in a .vtk (written only)
//   .msh   Gmsh: 4.1 ASCII (default), 4.1 binary, 2.2 ASCII; one volume entity and physical group per label
//          (tag = label value), one surface entity and physical group per label pair; physical names from
//          MeshWriteOptions::label_names
//   .mesh  Medit: Vertices, Triangles (ref = index of the label pair, listed in a comment), Tetrahedra (ref =
//          label), 1-based
//   .inp   Abaqus / CalculiX: *NODE, *ELEMENT TYPE=C3D4 with one ELSET per label, *SURFACE per label pair
//          (element faces S1..S4)
//   .feb   FEBio, format 4.0: Module solid, one *placeholder* neo-Hookean material per label (E = 1, v = 0.3,
//          density 1: the user replaces it with the tissue's own), Nodes, one Elements part per label (named
//          label_name()), one Surface per label pair (pair_name()), MeshDomains assigning each part its
//          material; no Control section, boundary conditions or loads (written only)
//   .stl   binary STL of every boundary and interface triangle (no labels: use write_surface per pair)
//   .ply   ASCII PLY of the same triangles (shortest round-trip decimals), with per-face properties
//          inside_label and outside_label (ASCII: meshio 5.0 misreads binary faces with properties)
// Order 2 (mesh.quadratic()): the mid-edge nodes follow the vertices as nodes (ids keep their order), and the
// elements are each format's 10-node tetrahedron and 6-node triangle in that format's node order: .msh types 11
// and 9 (Gmsh lists the edges 23 and 13 in that order: the last two of kTetEdges swapped), .vtu/.vtk types 24
// and 22, .mesh TetrahedraP2 and TrianglesP2, .inp C3D10 (same surfaces S1..S4), .feb tet10 and tri6, the last
// four in the order of kTetEdges and kFaceEdges. .stl and .ply stay the linear triangles of the vertices.
//
// One closed surface per tissue (issue 16: one model per segment, as 3D Slicer loads them), written from a
// TissueSurface (tissue_surface.hpp: outward triangles, interfaces in both tissues' files with the same
// vertices), each file naming its label and name and saying SPACE=LPS where its readers look for it:
//   .stl   binary STL; header "SPACE=LPS mm, volmesh tissue <label> <name>" (Slicer reads SPACE= there)
//   .ply   ASCII PLY: double x y z (shortest round-trip decimals), faces with property int neighbour (the
//          label across the triangle, 0 = outside every tissue); comments with SPACE=LPS, the label and the name
//   .obj   ASCII Wavefront OBJ: a first comment line "# SPACE=LPS mm, volmesh tissue <label> <name>", then
//          v x y z (shortest round-trip decimals) and f a b c (1-based)
//   .vtp   VTK XML PolyData (through VTK): cell data "Neighbour" (Int32), field data "SPACE" = "LPS",
//          "Label" (Int32) and "Name" (string); meshio 5.0 has no VTP reader, so its strings cost nothing there
// Output patterns stand for one such file per tissue: an output path whose file name holds "{label}" or
// "{name}" (is_surface_pattern) gets, for each label, the placeholder replaced by the label's value or its
// label_name(); see check_surface_pattern and surface_paths for the rules.
//
// Every writer writes a temporary file beside the target and renames it (volmesh::AtomicOutput); a writer
// given an OutputSet leaves the renaming to its commit(), with the run's other files.
// Readers (.vtu, .msh 4.1 and 2.2, ASCII and binary, .mesh) return the points, the tets with their
// labels, and the faces derived from the labels (derive_faces), whatever triangles the file lists; a file of
// 10-node tetrahedra reads back quadratic (its mid-edge nodes in edge_nodes, face edge nodes derived), one that
// mixes 4- and 10-node tetrahedra is Error(BadData).
// Errors: Error(NoInput) for a missing file, Error(BadData) naming the file and the line or section at
// fault for a malformed or truncated one; inverted tets are not an error (check_mesh reports them).
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "volmesh/core/atomic_file.hpp"
#include "volmesh/mesh/tet_mesh.hpp"
#include "volmesh/mesh/tissue_surface.hpp"

namespace volmesh {

enum class MeshFormat { Vtu, VtuSlicer, VtkLegacy, Msh41Ascii, Msh41Binary, Msh22Ascii, Medit, Abaqus, Stl, Ply, Febio };

// The format for `path`'s extension (.msh -> Msh41Ascii). Throws Error(InvalidArgument) for an unknown one.
MeshFormat mesh_format_for(const std::filesystem::path& path);

// Parses a --format value: vtu, vtu-slicer, vtk, msh41, msh41-binary, msh22, mesh, inp, feb, stl, ply.
MeshFormat parse_mesh_format(std::string_view name);
std::string_view to_string(MeshFormat format) noexcept;
// The file extension of a format's files (".msh" for every Gmsh variant, ".vtu" for both VTU ones).
std::string_view extension_of(MeshFormat format) noexcept;

struct MeshWriteOptions {
  // Tissue names for physical groups, element sets and surfaces; a label without a name is "label_<value>".
  std::map<MeshLabel, std::string> label_names;
  // For the per-tet figures some formats store (the .vtu's MinDihedral; 0: every core). The files are the
  // same for any count.
  int threads = 1;
};

// The name used for a label, and for a label pair ("<inside>_<outside>", "outside" for 0).
std::string label_name(const MeshWriteOptions& options, MeshLabel label);
std::string pair_name(const MeshWriteOptions& options, MeshLabel inside, MeshLabel outside);

void write_mesh(const TetMesh& mesh, const std::filesystem::path& path, MeshFormat format,
                const MeshWriteOptions& options = {});
inline void write_mesh(const TetMesh& mesh, const std::filesystem::path& path, const MeshWriteOptions& options = {}) {
  write_mesh(mesh, path, mesh_format_for(path), options);
}
// Writes the files of `path` (a .vtu's "<stem>.faces.vtu" too, added first) to temporaries of `outputs`:
// they take their names when the caller commits the set, all of a run's files or none.
void write_mesh(const TetMesh& mesh, const std::filesystem::path& path, MeshFormat format, const MeshWriteOptions& options,
                OutputSet& outputs);

// The triangles of one label pair (or all of them) as a surface file, .stl or .ply by extension.
void write_surface(const TetMesh& mesh, const std::filesystem::path& path,
                   std::optional<std::array<MeshLabel, 2>> pair = std::nullopt);

TetMesh read_mesh(const std::filesystem::path& path);

// The formats of one tissue's closed surface.
enum class SurfaceFormat { Stl, Ply, Obj, Vtp };

// The format for `path`'s extension (.stl .ply .obj .vtp, any case). Throws Error(InvalidArgument) naming
// the path for any other, saying so when it is a volume mesh's (.vtu .vtk .msh .mesh .inp).
SurfaceFormat surface_format_for(const std::filesystem::path& path);

// Writes one tissue's closed surface; the file names the tissue as label_name(options, surface.label).
// Throws Error(InvalidArgument) naming the file if a triangle names a point the surface lacks or the
// neighbours are not one per triangle, Error(CannotCreateOutput) if the file cannot be written.
void write_tissue_surface(const TissueSurface& surface, const std::filesystem::path& path, SurfaceFormat format,
                          const MeshWriteOptions& options = {});
inline void write_tissue_surface(const TissueSurface& surface, const std::filesystem::path& path, const MeshWriteOptions& options = {}) {
  write_tissue_surface(surface, path, surface_format_for(path), options);
}
// The same, to a temporary of `outputs`, renamed to `path` when the caller commits the set.
void write_tissue_surface(const TissueSurface& surface, const std::filesystem::path& path, SurfaceFormat format,
                          const MeshWriteOptions& options, OutputSet& outputs);

// Whether `path` is an output pattern: it holds a '{' or a '}' anywhere (a valid pattern or not, so that
// "{lable}.stl" or "{label}/a.stl" is refused by check_surface_pattern rather than taken for a file name).
bool is_surface_pattern(const std::filesystem::path& path);

// Checks what can be checked of a pattern before the labels are known, and returns its format. Throws
// Error(InvalidArgument) naming the pattern unless: its braces are only the placeholders {label} and
// {name}, one or more, all in the file name (its folder is one folder, which must exist: volmesh makes
// none); and the file name ends, after the last placeholder, in .stl .ply .obj or .vtp (so the format
// does not depend on a name; a volume mesh's extension is refused saying so).
SurfaceFormat check_surface_pattern(const std::filesystem::path& pattern);

// The files of a checked pattern for `labels`, in their order: {label} is the label's value, {name}
// label_name(options, label). Throws Error(InvalidArgument) naming the pattern and the labels at fault
// when a name cannot be part of a file name (empty; with '/' or '\\', the folder separators of Linux and
// Windows; with a control byte), when a file name would start with '.' (a hidden file, or one that looks
// like a temporary) or exceed 255 bytes, and when two labels would get the same file, also if their names
// differ in letter case only (one file on case-insensitive file systems, macOS's and Windows's).
std::vector<std::filesystem::path> surface_paths(const std::filesystem::path& pattern, const std::vector<MeshLabel>& labels,
                                                 const MeshWriteOptions& options);

}  // namespace volmesh
