// Surface files of the boundary and interface triangles: binary STL (no labels, the format every slicer,
// CAD tool and printer reads) and binary little-endian PLY (with the two labels of each triangle).
// Bytes are written explicitly little-endian, whatever the host, as both formats require here.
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
  void u8(std::uint8_t v) { bytes_.push_back(static_cast<char>(v)); }
  void u16(std::uint16_t v) { put(v, 2); }
  void u32(std::uint32_t v) { put(v, 4); }
  void i32(std::int32_t v) { put(static_cast<std::uint32_t>(v), 4); }
  void f32(float v) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, 4);
    put(bits, 4);
  }
  void f64(double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, 8);
    put(bits, 8);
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

}  // namespace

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
    const Vec3 a = mesh.points[f->v[0]], b = mesh.points[f->v[1]], c = mesh.points[f->v[2]];
    // From the double coordinates: rounding a thin triangle's vertices to float first could tilt or flip it.
    const Vec3 n = cross(b - a, c - a);
    const double length = norm(n);
    const Vec3 unit = length > 0 ? (1 / length) * n : Vec3{};
    for (int k = 0; k < 3; ++k) buffer.f32(static_cast<float>(unit[k]));
    for (const Vec3& p : {a, b, c})
      for (int k = 0; k < 3; ++k) buffer.f32(static_cast<float>(p[k]));
    buffer.u16(0);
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
  buffer.text(
      "ply\nformat binary_little_endian 1.0\ncomment volmesh boundary and interface triangles, mm; normals point from "
      "inside_label into outside_label (0 = outside every tissue)\nelement vertex " +
      std::to_string(used) + "\nproperty double x\nproperty double y\nproperty double z\nelement face " +
      std::to_string(faces.size()) +
      "\nproperty list uchar int vertex_indices\nproperty int inside_label\nproperty int outside_label\nend_header\n");
  for (std::size_t v = 0; v < mesh.points.size(); ++v)
    if (new_id[v] != kUnused) {
      for (int k = 0; k < 3; ++k) buffer.f64(mesh.points[v][k]);
      if (buffer.size() > kFlushBytes) buffer.flush_to(out, target);
    }
  for (const Face* f : faces) {
    buffer.u8(3);
    for (VertexId v : f->v) buffer.i32(static_cast<std::int32_t>(new_id[v]));
    buffer.i32(f->inside);
    buffer.i32(f->outside);
    if (buffer.size() > kFlushBytes) buffer.flush_to(out, target);
  }
  finish(out, buffer, target);
}

}  // namespace volmesh::detail
