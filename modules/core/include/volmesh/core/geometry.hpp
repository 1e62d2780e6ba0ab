// Small math types and the physical geometry of an image.
//
// Frames: an *index* point is a continuous voxel index (i, j, k), voxel centres at integers. A *world* point
// is in millimetres in the patient frame that ITK uses, LPS (x to the patient's left, y to posterior, z to
// superior): world = origin + direction * diag(spacing) * index. Formats stored in RAS (NIfTI) are converted
// to LPS on reading; INRIMAGE has no frame and is read with identity direction.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>

namespace volmesh {

inline constexpr double kPi = 3.14159265358979323846;

struct Vec3 {
  double x = 0, y = 0, z = 0;

  double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  friend Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
  friend bool operator==(Vec3 a, Vec3 b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
};

// Inline: the mesher's inner loops (quality, pumping, the oracles' crossings) call them millions of times.
inline double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline double norm(Vec3 a) { return std::sqrt(dot(a, a)); }

// Row-major 3x3 matrix: m[r][c].
struct Mat3 {
  std::array<std::array<double, 3>, 3> m{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};

  static Mat3 identity() { return {}; }
  Vec3 column(int c) const { return {m[0][c], m[1][c], m[2][c]}; }
  Vec3 operator*(Vec3 v) const;
  Mat3 operator*(const Mat3& b) const;
  Mat3 transposed() const;
  double determinant() const;
  friend bool operator==(const Mat3& a, const Mat3& b) { return a.m == b.m; }
};

// Rotation by `angle_rad` about the unit vector `axis` (Rodrigues' formula).
Mat3 rotation(Vec3 axis, double angle_rad);

// Two unit vectors u, w with (unit, u, w) a right-handed orthonormal frame: the axes of the plane
// perpendicular to `unit` (a unit vector).
void perpendicular_axes(Vec3 unit, Vec3& u, Vec3& w);

struct ImageGeometry {
  std::array<std::int64_t, 3> size{0, 0, 0};  // voxels along i, j, k
  Vec3 spacing_mm{1, 1, 1};                   // distance between voxel centres along i, j, k
  Vec3 origin_mm{0, 0, 0};                    // world position of the centre of voxel (0, 0, 0)
  Mat3 direction;                             // column c = world direction of index axis c (orthonormal)

  std::int64_t voxel_count() const { return size[0] * size[1] * size[2]; }

  Vec3 index_to_world(Vec3 index) const;
  Vec3 world_to_index(Vec3 world_mm) const;

  // Throws Error(BadData) naming `source` unless: every size >= 1, every spacing finite and > 0, origin
  // finite, and direction orthonormal to 1e-4 (the tolerance DICOM's 6-digit orientation strings need).
  void validate(std::string_view source) const;
};

// "0.1 0.2 0.3" with up to 17 significant digits, for messages and reports.
std::string to_string(Vec3 v);

}  // namespace volmesh
