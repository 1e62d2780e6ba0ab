// Surface files of the boundary and interface triangles: binary STL (no labels, the format every slicer,
// CAD tool and printer reads) and ASCII PLY (with the two labels of each triangle); and of one tissue's
// closed surface: the same two and ASCII OBJ (with the label across each triangle in the PLY).
// STL's bytes are written explicitly little-endian, whatever the host, as the format requires.
//
// PLY is ASCII because meshio 5.0 misreads binary PLY faces that carry more than their vertex indices: it
// reads the vertex lists of all faces as one run, then a single value per other face property
// (meshio/ply/_ply.py, _read_binary, lines 314-324), where PLY stores the faces one after the other, each
// with all its properties. Its ASCII reader reads a face per line. Shortest round-trip decimals keep every
// double exactly.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>

#include "formats.hpp"
#include "volmesh/core/error.hpp"

namespace volmesh::detail {

namespace {

// The faces to write (all, or those of `pair`), after checking they name existing vertices.
std::vector<const Face*> selected_faces(const TetMesh& mesh, std::optional<std::array<MeshLabel, 2>> pair,
                                        const std::string& target) {
  std::vector<const Face*> faces;
  for (const Face& f : mesh.faces) {
    if (pair && (f.inside != (*pair)[0] || f.outside != (*pair)[1])) continue;
    for (VertexId v : f.v)
      if (v >= mesh.points.size())
        throw Error(ErrorCode::InvalidArgument, target + ": a face names vertex " + std::to_string(v) + " of " +
                                                    std::to_string(mesh.points.size()));
    faces.push_back(&f);
  }
  if (pair && faces.empty())
    throw Error(ErrorCode::InvalidArgument, target + ": no face separates label " + std::to_string((*pair)[0]) +
                                                " (inside) from label " + std::to_string((*pair)[1]) + " (outside)");
  if (faces.size() > std::numeric_limits<std::uint32_t>::max())
    throw Error(ErrorCode::InvalidArgument,
                target + ": " + std::to_string(faces.size()) + " triangles do not fit a 32-bit count");
  return faces;
}

class LittleEndian {
 public:
  void u16(std::uint16_t v) { put(v, 2); }
  void u32(std::uint32_t v) { put(v, 4); }
  void f32(float v) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, 4);
    put(bits, 4);
  }
  void text(const std::string& s) { bytes_ += s; }

  // Appends the buffer to `out` and empties it, so a large surface is not held twice in memory.
  void flush_to(std::ofstream& out, const std::string& target) {
    out.write(bytes_.data(), static_cast<std::streamsize>(bytes_.size()));
    check_written(out, target);
    bytes_.clear();
  }
  std::size_t size() const { return bytes_.size(); }

 private:
  void put(std::uint64_t v, int width) {
    for (int i = 0; i < width; ++i) bytes_.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
  std::string bytes_;
};

constexpr std::size_t kFlushBytes = 1 << 20;

void finish(std::ofstream& out, LittleEndian& buffer, const std::string& target) {
  buffer.flush_to(out, target);
  close_checked(out, target);
}

// The unit normal of (a, b, c), from the double coordinates: rounding a thin triangle's vertices to float
// first could tilt or flip it.
Vec3 unit_normal(Vec3 a, Vec3 b, Vec3 c) {
  const Vec3 n = cross(b - a, c - a);
  const double length = norm(n);
  return length > 0 ? (1 / length) * n : Vec3{};
}

void stl_triangle(LittleEndian& buffer, Vec3 a, Vec3 b, Vec3 c) {
  const Vec3 unit = unit_normal(a, b, c);
  for (int k = 0; k < 3; ++k) buffer.f32(static_cast<float>(unit[k]));
  for (const Vec3& p : {a, b, c})
    for (int k = 0; k < 3; ++k) buffer.f32(static_cast<float>(p[k]));
  buffer.u16(0);
}

// "<prefix> x y z\n" in the shortest decimals that read back as the same doubles (std::to_chars, whatever
// the C locale: a host program's decimal comma would make printf's digits unreadable).
std::string point_line(const char* prefix, const Vec3& p) {
  std::string line = prefix;
  char number[32];
  for (int k = 0; k < 3; ++k) {
    const auto written = std::to_chars(number, number + sizeof number, p[k]);
    if (!line.empty()) line += ' ';
    line.append(number, written.ptr);
  }
  return line + '\n';
}

// The header of an ASCII PLY of `points` double vertices and `faces` triangles with `face_properties` (int
// properties after vertex_indices), with one comment line per entry of `comments`.
std::string ply_header(const std::vector<std::string>& comments, std::size_t points, std::size_t faces,
                       const std::vector<std::string>& face_properties) {
  std::string header = "ply\nformat ascii 1.0\n";
  for (const std::string& comment : comments) header += "comment " + comment + "\n";
  header += "element vertex " + std::to_string(points) + "\nproperty double x\nproperty double y\nproperty double z\nelement face " +
            std::to_string(faces) + "\nproperty list uchar int vertex_indices\n";
  for (const std::string& property : face_properties) header += "property int " + property + "\n";
  return header + "end_header\n";
}

// "3 a b c" and the face's int properties.
std::string ply_face(const std::array<std::uint32_t, 3>& v, std::initializer_list<std::int32_t> properties) {
  std::string line = "3 " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]);
  for (const std::int32_t p : properties) line += " " + std::to_string(p);
  return line + '\n';
}

// The first line of a tissue's file (after the format's comment marker). SPACE=LPS comes first: 3D Slicer
// looks for it in an STL's header, a PLY's comments and an OBJ's leading comment, and an STL header keeps
// only 80 bytes. Control bytes of the name become '_': a line break would end a header line early.
std::string tissue_line(const TissueSurface& surface, const std::string& name) {
  std::string line = "SPACE=LPS mm, volmesh tissue " + std::to_string(surface.label) + " " + name;
  for (char& c : line)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '_';
  return line;
}

}  // namespace

void check_tissue_surface(const TissueSurface& surface, const std::string& target) {
  if (surface.neighbour.size() != surface.triangles.size())
    throw Error(ErrorCode::InvalidArgument, target + ": " + std::to_string(surface.neighbour.size()) + " neighbour labels for " +
                                                std::to_string(surface.triangles.size()) + " triangles");
  for (const auto& t : surface.triangles)
    for (const std::uint32_t v : t)
      if (v >= surface.points.size())
        throw Error(ErrorCode::InvalidArgument, target + ": a triangle names point " + std::to_string(v) + " of " +
                                                    std::to_string(surface.points.size()));
  // STL counts triangles in 32 bits, PLY indexes points with (signed) int.
  if (surface.triangles.size() > std::numeric_limits<std::uint32_t>::max() ||
      surface.points.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
    throw Error(ErrorCode::InvalidArgument, target + ": " + std::to_string(surface.triangles.size()) + " triangles and " +
                                                std::to_string(surface.points.size()) + " points do not fit 32-bit counts");
}

void write_stl(const TetMesh& mesh, const std::filesystem::path& file, std::optional<std::array<MeshLabel, 2>> pair,
               const std::string& target) {
  const std::vector<const Face*> faces = selected_faces(mesh, pair, target);
  std::ofstream out = open_for_writing(file, target);
  LittleEndian buffer;
  // The header must not start with "solid", which readers take for an ASCII STL.
  std::string header = "volmesh binary STL, mm";
  if (pair)
    header += ", labels " + std::to_string((*pair)[0]) + " (inside) / " + std::to_string((*pair)[1]) + " (outside)";
  header.resize(80, '\0');
  buffer.text(header);
  buffer.u32(static_cast<std::uint32_t>(faces.size()));
  for (const Face* f : faces) {
    stl_triangle(buffer, mesh.points[f->v[0]], mesh.points[f->v[1]], mesh.points[f->v[2]]);
    if (buffer.size() > kFlushBytes) buffer.flush_to(out, target);
  }
  finish(out, buffer, target);
}

void write_ply(const TetMesh& mesh, const std::filesystem::path& file, std::optional<std::array<MeshLabel, 2>> pair,
               const std::string& target) {
  const std::vector<const Face*> faces = selected_faces(mesh, pair, target);
  // Only the vertices the faces use, in their original order, so the file is the surface alone.
  constexpr std::uint32_t kUnused = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> new_id(mesh.points.size(), kUnused);
  for (const Face* f : faces)
    for (VertexId v : f->v) new_id[v] = 0;
  std::uint32_t used = 0;
  for (std::uint32_t& id : new_id)
    if (id != kUnused) id = used++;
  if (used > static_cast<std::uint32_t>(std::numeric_limits<std::int32_t>::max()))
    throw Error(ErrorCode::InvalidArgument,
                target + ": " + std::to_string(used) + " vertices do not fit PLY's int indices");

  std::ofstream out = open_for_writing(file, target);
  LittleEndian buffer;
  buffer.text(ply_header({"volmesh boundary and interface triangles, mm; normals point from inside_label into outside_label (0 = outside every tissue)"},
                         used, faces.size(), {"inside_label", "outside_label"}));
  for (std::size_t v = 0; v < mesh.points.size(); ++v)
    if (new_id[v] != kUnused) {
      buffer.text(point_line("", mesh.points[v]));
      if (buffer.size() > kFlushBytes) buffer.flush_to(out, target);
    }
  for (const Face* f : faces) {
    buffer.text(ply_face({new_id[f->v[0]], new_id[f->v[1]], new_id[f->v[2]]}, {f->inside, f->outside}));
    if (buffer.size() > kFlushBytes) buffer.flush_to(out, target);
  }
  finish(out, buffer, target);
}

void write_tissue_stl(const TissueSurface& surface, const std::filesystem::path& file, const std::string& name,
                      const std::string& target) {
  check_tissue_surface(surface, target);
  std::ofstream out = open_for_writing(file, target);
  LittleEndian buffer;
  // Starts with "SPACE", never "solid" (which readers take for an ASCII STL).
  std::string header = tissue_line(surface, name);
  header.resize(80, '\0');
  buffer.text(header);
  buffer.u32(static_cast<std::uint32_t>(surface.triangles.size()));
  for (const auto& t : surface.triangles) {
    stl_triangle(buffer, surface.points[t[0]], surface.points[t[1]], surface.points[t[2]]);
    if (buffer.size() > kFlushBytes) buffer.flush_to(out, target);
  }
  finish(out, buffer, target);
}

void write_tissue_ply(const TissueSurface& surface, const std::filesystem::path& file, const std::string& name,
                      const std::string& target) {
  check_tissue_surface(surface, target);
  std::ofstream out = open_for_writing(file, target);
  LittleEndian buffer;
  buffer.text(ply_header({tissue_line(surface, name),
                          "closed surface, normals outward; neighbour: the label across each triangle (0 = outside every tissue)"},
                         surface.points.size(), surface.triangles.size(), {"neighbour"}));
  for (const Vec3& p : surface.points) {
    buffer.text(point_line("", p));
    if (buffer.size() > kFlushBytes) buffer.flush_to(out, target);
  }
  for (std::size_t i = 0; i < surface.triangles.size(); ++i) {
    buffer.text(ply_face(surface.triangles[i], {surface.neighbour[i]}));
    if (buffer.size() > kFlushBytes) buffer.flush_to(out, target);
  }
  finish(out, buffer, target);
}

void write_tissue_obj(const TissueSurface& surface, const std::filesystem::path& file, const std::string& name,
                      const std::string& target) {
  check_tissue_surface(surface, target);
  std::ofstream out = open_for_writing(file, target);
  LittleEndian buffer;
  buffer.text("# " + tissue_line(surface, name) + "\n# closed surface, normals outward (counter-clockwise faces)\n");
  for (const Vec3& p : surface.points) {
    buffer.text(point_line("v", p));
    if (buffer.size() > kFlushBytes) buffer.flush_to(out, target);
  }
  for (const auto& t : surface.triangles) {
    buffer.text("f " + std::to_string(t[0] + std::uint64_t{1}) + " " + std::to_string(t[1] + std::uint64_t{1}) + " " +
                std::to_string(t[2] + std::uint64_t{1}) + "\n");
    if (buffer.size() > kFlushBytes) buffer.flush_to(out, target);
  }
  finish(out, buffer, target);
}

}  // namespace volmesh::detail
