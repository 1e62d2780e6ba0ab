// Writes a CT series of a ball phantom for the end-to-end DICOM tests: HU 1000 inside a ball of radius
// 6 mm centred at (3, -4, 20) mm (LPS), -1000 outside, 100 HU per mm between (so the
// surface at --iso 0 is the sphere). 28 x 28 pixels of 1 x 1 mm, 16 slices 1.5 mm apart, slices rotated.
//   write_test_dicom FOLDER regular   a regular stack
//   write_test_dicom FOLDER tilt      acquired with a 20 deg gantry tilt: slice k shifted by k 1.5 tan(20 deg) mm
//                                     along its columns, each pixel holding the phantom where it really is
//   write_test_dicom FOLDER missing   the regular stack without its 8th slice
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "dicom_tags.hpp"
#include "volmesh/image/io.hpp"

int main(int argc, char** argv) {
  const std::string mode = argc == 3 ? argv[2] : "";
  if (mode != "regular" && mode != "tilt" && mode != "missing") {
    std::fprintf(stderr, "usage: write_test_dicom FOLDER regular|tilt|missing\n");
    return 64;
  }
  using namespace volmesh;
  const std::filesystem::path folder = argv[1];
  ImageGeometry g;
  g.size = {28, 28, 16};
  g.spacing_mm = {1, 1, 1.5};
  g.direction = rotation({0.3, 1, 0.2}, 0.4);
  const Vec3 centre{3, -4, 20}, row = g.direction.column(0), column = g.direction.column(1);
  const double shear = mode == "tilt" ? g.spacing_mm.z * std::tan(20 * kPi / 180) : 0;
  // The stack centred on the ball: slice k's first pixel, before the tilt's shift.
  g.origin_mm = centre - 13.5 * row - 13.5 * column - 11.25 * g.direction.column(2) - (7.5 * shear) * column;
  const auto slice_origin = [&](std::int64_t k) { return g.index_to_world({0, 0, static_cast<double>(k)}) + (static_cast<double>(k) * shear) * column; };

  std::vector<std::int16_t> hu;
  for (std::int64_t k = 0; k < g.size[2]; ++k)
    for (std::int64_t j = 0; j < g.size[1]; ++j)
      for (std::int64_t i = 0; i < g.size[0]; ++i) {
        const Vec3 p = slice_origin(k) + static_cast<double>(i) * row + static_cast<double>(j) * column;
        hu.push_back(static_cast<std::int16_t>(std::clamp(100 * (6 - norm(p - centre)), -1000.0, 1000.0)));
      }
  DicomWriteOptions options;
  options.rescale_intercept = -1024;
  write_dicom_series(Volume(g, std::move(hu)), folder, options);

  const auto file = [&](std::int64_t k) { return folder / ("slice" + std::to_string(100000 + k).substr(1) + ".dcm"); };
  for (std::int64_t k = 0; mode == "tilt" && k < g.size[2]; ++k) {
    const Vec3 p = slice_origin(k);
    char text[96];
    std::snprintf(text, sizeof text, "%.10g\\%.10g\\%.10g", p.x, p.y, p.z);
    if (!test_support::set_dicom_tag(file(k), 0x0020, 0x0032, text)) return 1;
  }
  if (mode == "missing") std::filesystem::remove(file(7));
  return 0;
}
