// Format dispatch and atomic output for the mesh writers; the formats themselves are in their own files.
#include "volmesh/mesh_io/mesh_io.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>

#include "formats.hpp"
#include "volmesh/core/atomic_file.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/core/input_file.hpp"

namespace volmesh {

namespace fs = std::filesystem;

namespace {

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

}  // namespace

namespace detail {

std::ofstream open_for_writing(const fs::path& file, const std::string& target) {
  std::ofstream out(file, std::ios::binary);
  if (!out) throw Error(ErrorCode::CannotCreateOutput, target + ": cannot open for writing: " + std::strerror(errno));
  return out;
}

void check_written(const std::ofstream& out, const std::string& target) {
  // errno is the failed write's: a stream that failed makes no more system calls.
  if (!out) throw Error(ErrorCode::CannotCreateOutput, target + ": write failed: " + std::strerror(errno));
}

void close_checked(std::ofstream& out, const std::string& target) {
  out.flush();
  check_written(out, target);
  out.close();
  check_written(out, target);
}

}  // namespace detail

MeshFormat mesh_format_for(const fs::path& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".vtu") return MeshFormat::Vtu;
  if (ext == ".vtk") return MeshFormat::VtkLegacy;
  if (ext == ".msh") return MeshFormat::Msh41Ascii;
  if (ext == ".mesh") return MeshFormat::Medit;
  if (ext == ".inp") return MeshFormat::Abaqus;
  if (ext == ".stl") return MeshFormat::Stl;
  if (ext == ".ply") return MeshFormat::Ply;
  if (ext == ".feb") return MeshFormat::Febio;
  throw Error(ErrorCode::InvalidArgument, path.string() + ": unknown mesh format (expected .vtu .vtk .msh .mesh .inp .feb .stl .ply)");
}

MeshFormat parse_mesh_format(std::string_view name) {
  for (MeshFormat f : {MeshFormat::Vtu, MeshFormat::VtuSlicer, MeshFormat::VtkLegacy, MeshFormat::Msh41Ascii, MeshFormat::Msh41Binary, MeshFormat::Msh22Ascii, MeshFormat::Medit,
                       MeshFormat::Abaqus, MeshFormat::Febio, MeshFormat::Stl, MeshFormat::Ply})
    if (to_string(f) == name) return f;
  throw Error(ErrorCode::InvalidArgument, "formats", std::string(name) + ": expected vtu, vtu-slicer, vtk, msh41, msh41-binary, msh22, mesh, inp, feb, stl or ply");
}

std::string_view to_string(MeshFormat format) noexcept {
  switch (format) {
    case MeshFormat::Vtu: return "vtu";
    case MeshFormat::VtuSlicer: return "vtu-slicer";
    case MeshFormat::VtkLegacy: return "vtk";
    case MeshFormat::Msh41Ascii: return "msh41";
    case MeshFormat::Msh41Binary: return "msh41-binary";
    case MeshFormat::Msh22Ascii: return "msh22";
    case MeshFormat::Medit: return "mesh";
    case MeshFormat::Abaqus: return "inp";
    case MeshFormat::Stl: return "stl";
    case MeshFormat::Ply: return "ply";
    case MeshFormat::Febio: return "feb";
  }
  return "unknown";
}

std::string_view extension_of(MeshFormat format) noexcept {
  switch (format) {
    case MeshFormat::Vtu:
    case MeshFormat::VtuSlicer: return ".vtu";
    case MeshFormat::VtkLegacy: return ".vtk";
    case MeshFormat::Msh41Ascii:
    case MeshFormat::Msh41Binary:
    case MeshFormat::Msh22Ascii: return ".msh";
    case MeshFormat::Medit: return ".mesh";
    case MeshFormat::Abaqus: return ".inp";
    case MeshFormat::Stl: return ".stl";
    case MeshFormat::Ply: return ".ply";
    case MeshFormat::Febio: return ".feb";
  }
  return "";
}

std::string label_name(const MeshWriteOptions& options, MeshLabel label) {
  if (label == 0) return "outside";
  const auto it = options.label_names.find(label);
  return it != options.label_names.end() ? it->second : "label_" + std::to_string(label);
}

std::string pair_name(const MeshWriteOptions& options, MeshLabel inside, MeshLabel outside) {
  return label_name(options, inside) + "_" + label_name(options, outside);
}

void write_mesh(const TetMesh& mesh, const fs::path& path, MeshFormat format, const MeshWriteOptions& options, OutputSet& outputs) {
  const std::string target = path.string();
  switch (format) {
    case MeshFormat::Vtu:
    case MeshFormat::VtuSlicer: {
      // The faces file is added (so committed) first: a mesh in place means its faces are too.
      fs::path faces_path = path;
      faces_path.replace_extension(".faces.vtu");
      const fs::path& faces = outputs.add(faces_path);
      detail::write_vtu(mesh, outputs.add(path), faces, format, options, target);
      break;
    }
    case MeshFormat::VtkLegacy: detail::write_vtk_legacy(mesh, outputs.add(path), target, options.threads); break;
    case MeshFormat::Msh41Ascii:
    case MeshFormat::Msh41Binary:
    case MeshFormat::Msh22Ascii: detail::write_msh(mesh, outputs.add(path), format, options, target); break;
    case MeshFormat::Medit: detail::write_medit(mesh, outputs.add(path), options, target); break;
    case MeshFormat::Abaqus: detail::write_abaqus(mesh, outputs.add(path), options, target); break;
    case MeshFormat::Stl: detail::write_stl(mesh, outputs.add(path), std::nullopt, target); break;
    case MeshFormat::Ply: detail::write_ply(mesh, outputs.add(path), std::nullopt, target); break;
    case MeshFormat::Febio: detail::write_febio(mesh, outputs.add(path), options, target); break;
  }
}

void write_mesh(const TetMesh& mesh, const fs::path& path, MeshFormat format, const MeshWriteOptions& options) {
  OutputSet outputs;
  write_mesh(mesh, path, format, options, outputs);
  outputs.commit();
}

void write_surface(const TetMesh& mesh, const fs::path& path, std::optional<std::array<MeshLabel, 2>> pair) {
  const std::string target = path.string();
  const MeshFormat format = mesh_format_for(path);
  if (format != MeshFormat::Stl && format != MeshFormat::Ply)
    throw Error(ErrorCode::InvalidArgument, target + ": surfaces are written as .stl or .ply");
  AtomicOutput out(path);
  if (format == MeshFormat::Stl)
    detail::write_stl(mesh, out.temporary(), pair, target);
  else
    detail::write_ply(mesh, out.temporary(), pair, target);
  out.commit();
}

SurfaceFormat surface_format_for(const fs::path& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".stl") return SurfaceFormat::Stl;
  if (ext == ".ply") return SurfaceFormat::Ply;
  if (ext == ".obj") return SurfaceFormat::Obj;
  if (ext == ".vtp") return SurfaceFormat::Vtp;
  if (ext == ".vtu" || ext == ".vtk" || ext == ".msh" || ext == ".mesh" || ext == ".inp")
    throw Error(ErrorCode::InvalidArgument, path.string() + ": " + ext + " is a volume mesh format; a tissue's surface is written as .stl .ply .obj or .vtp");
  throw Error(ErrorCode::InvalidArgument, path.string() + ": unknown surface format (expected .stl .ply .obj .vtp)");
}

void write_tissue_surface(const TissueSurface& surface, const fs::path& path, SurfaceFormat format, const MeshWriteOptions& options,
                          OutputSet& outputs) {
  const std::string target = path.string(), name = label_name(options, surface.label);
  switch (format) {
    case SurfaceFormat::Stl: detail::write_tissue_stl(surface, outputs.add(path), name, target); break;
    case SurfaceFormat::Ply: detail::write_tissue_ply(surface, outputs.add(path), name, target); break;
    case SurfaceFormat::Obj: detail::write_tissue_obj(surface, outputs.add(path), name, target); break;
    case SurfaceFormat::Vtp: detail::write_tissue_vtp(surface, outputs.add(path), name, target); break;
  }
}

void write_tissue_surface(const TissueSurface& surface, const fs::path& path, SurfaceFormat format, const MeshWriteOptions& options) {
  OutputSet outputs;
  write_tissue_surface(surface, path, format, options, outputs);
  outputs.commit();
}

TetMesh read_mesh(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(ErrorCode::NoInput, path.string() + ": no such file");
  check_input_file(path);
  const std::string ext = lower_extension(path);
  if (ext == ".vtu") return detail::read_vtu(path);
  if (ext == ".msh") return detail::read_msh(path);
  if (ext == ".mesh") return detail::read_medit(path);
  throw Error(ErrorCode::BadData, path.string() + ": cannot read this mesh format (readable: .vtu .msh .mesh)");
}

}  // namespace volmesh
