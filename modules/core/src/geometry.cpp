#include "volmesh/core/geometry.hpp"

#include <cmath>
#include <sstream>

#include "volmesh/core/error.hpp"

namespace volmesh {

Vec3 Mat3::operator*(Vec3 v) const {
  return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
          m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
}

Mat3 Mat3::operator*(const Mat3& b) const {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = m[i][0] * b.m[0][j] + m[i][1] * b.m[1][j] + m[i][2] * b.m[2][j];
  return r;
}

Mat3 Mat3::transposed() const {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = m[j][i];
  return r;
}

double Mat3::determinant() const { return dot(column(0), cross(column(1), column(2))); }

Mat3 rotation(Vec3 axis, double angle_rad) {
  const double n = norm(axis);
  const Vec3 u = (1.0 / n) * axis;
  const double c = std::cos(angle_rad), s = std::sin(angle_rad), t = 1 - c;
  Mat3 r;
  r.m = {{{t * u.x * u.x + c, t * u.x * u.y - s * u.z, t * u.x * u.z + s * u.y},
          {t * u.x * u.y + s * u.z, t * u.y * u.y + c, t * u.y * u.z - s * u.x},
          {t * u.x * u.z - s * u.y, t * u.y * u.z + s * u.x, t * u.z * u.z + c}}};
  return r;
}

void perpendicular_axes(Vec3 unit, Vec3& u, Vec3& w) {
  const Vec3 helper = std::abs(unit.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  const Vec3 c = cross(unit, helper);
  u = (1 / norm(c)) * c;
  w = cross(unit, u);
}

Vec3 ImageGeometry::index_to_world(Vec3 index) const {
  const Vec3 scaled{index.x * spacing_mm.x, index.y * spacing_mm.y, index.z * spacing_mm.z};
  return origin_mm + direction * scaled;
}

Vec3 ImageGeometry::world_to_index(Vec3 world_mm) const {
  // direction is orthonormal (validate()), so its inverse is its transpose.
  const Vec3 scaled = direction.transposed() * (world_mm - origin_mm);
  return {scaled.x / spacing_mm.x, scaled.y / spacing_mm.y, scaled.z / spacing_mm.z};
}

std::string to_string(Vec3 v) {
  std::ostringstream s;
  s.precision(17);
  s << v.x << ' ' << v.y << ' ' << v.z;
  return s.str();
}

void ImageGeometry::validate(std::string_view source) const {
  const std::string where(source);
  for (int a = 0; a < 3; ++a) {
    if (size[a] < 1)
      throw Error(ErrorCode::BadData, where + ": image size along axis " + std::to_string(a) + " is " +
                                          std::to_string(size[a]) + ", must be at least 1");
    if (!std::isfinite(spacing_mm[a]) || spacing_mm[a] <= 0)
      throw Error(ErrorCode::BadData, where + ": voxel spacing " + to_string(spacing_mm) +
                                          " mm is not positive along axis " + std::to_string(a));
    if (!std::isfinite(origin_mm[a]))
      throw Error(ErrorCode::BadData, where + ": image origin " + to_string(origin_mm) + " is not finite");
  }
  constexpr double tolerance = 1e-4;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double expected = i == j ? 1.0 : 0.0;
      const double d = dot(direction.column(i), direction.column(j));
      if (!(std::abs(d - expected) <= tolerance)) {
        std::ostringstream s;
        s << where << ": direction matrix is not orthonormal (columns " << i << " and " << j << " have dot product "
          << d << "; rows: " << to_string(Vec3{direction.m[0][0], direction.m[0][1], direction.m[0][2]}) << " / "
          << to_string(Vec3{direction.m[1][0], direction.m[1][1], direction.m[1][2]}) << " / "
          << to_string(Vec3{direction.m[2][0], direction.m[2][1], direction.m[2][2]}) << ")";
        throw Error(ErrorCode::BadData, s.str());
      }
    }
}

}  // namespace volmesh
