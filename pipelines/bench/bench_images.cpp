// The synthetic inputs of the benchmarks, written as INRIMAGE files that both volmesh and CGAL read:
//   tanglecube_128.inr             -f of the tanglecube x^4 - 5x^2 + y^4 - 5y^2 + z^4 - 5z^2 + 11.8 (10 mm per
//                                  unit) at 128^3: the paper's figure 2 shape, inside where the value is > 0
//   tanglecube_facet_size_128.inr  the paper's boundary sizing 0.09 dM (section 6.1), in mm
//   sphere_128.inr                 40 - |p| mm (a ball of radius 40 mm) at 128^3 over 100 mm: the scaling series
//   bench_images OUTPUT_FOLDER
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>

#include "volmesh/core/error.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/oracle/analytic.hpp"

namespace {

constexpr double kScaleMm = 10;  // tanglecube units -> mm

double tanglecube(volmesh::Vec3 p) {
  const double x = p.x / kScaleMm, y = p.y / kScaleMm, z = p.z / kScaleMm;
  return x * x * x * x - 5 * x * x + y * y * y * y - 5 * y * y + z * z * z * z - 5 * z * z + 11.8;
}

// dM, the distance to the medial axis, approximated by the smallest principal radius of curvature of the
// level set through p, 1 / max |k_i|, which bounds it from above; the tanglecube's arms are thicker than
// their curvature radii, so this is the binding term. From the gradient g and Hessian H of f (in units):
// Gaussian curvature K = g^T adj(H) g / |g|^4, mean curvature Hm = (g^T H g - |g|^2 tr H) / (2 |g|^3).
double tanglecube_dm_mm(volmesh::Vec3 p) {
  const double x = p.x / kScaleMm, y = p.y / kScaleMm, z = p.z / kScaleMm;
  const double g[3] = {4 * x * x * x - 10 * x, 4 * y * y * y - 10 * y, 4 * z * z * z - 10 * z};
  const double h[3] = {12 * x * x - 10, 12 * y * y - 10, 12 * z * z - 10};  // H is diagonal
  const double g2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
  if (g2 < 1e-12) return 2 * kScaleMm;
  const double gauss = (g[0] * g[0] * h[1] * h[2] + g[1] * g[1] * h[0] * h[2] + g[2] * g[2] * h[0] * h[1]) / (g2 * g2);
  const double gHg = g[0] * g[0] * h[0] + g[1] * g[1] * h[1] + g[2] * g[2] * h[2];
  const double mean = (gHg - g2 * (h[0] + h[1] + h[2])) / (2 * g2 * std::sqrt(g2));
  const double k_max = std::abs(mean) + std::sqrt(std::max(0.0, mean * mean - gauss));
  // Clamped: the field matters only on the surface, but must be positive and finite everywhere.
  return std::clamp(1 / std::max(k_max, 1e-9), 0.05, 2.0) * kScaleMm;
}

volmesh::ImageGeometry cube_grid(int n, double half_mm) {
  volmesh::ImageGeometry g;
  g.size = {n, n, n};
  const double step = 2 * half_mm / (n - 1);
  g.spacing_mm = {step, step, step};
  g.origin_mm = {-half_mm, -half_mm, -half_mm};
  return g;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: bench_images OUTPUT_FOLDER\n");
    return 64;
  }
  try {
    const std::filesystem::path out = argv[1];
    std::filesystem::create_directories(out);
    // The tanglecube lies within |x| <= 2.1 units; 2.4 leaves a margin of background.
    const volmesh::ImageGeometry tangle = cube_grid(128, 2.4 * kScaleMm);
    volmesh::write_volume(volmesh::sample_field([](volmesh::Vec3 p) { return -tanglecube(p); }, tangle), out / "tanglecube_128.inr");
    volmesh::write_volume(volmesh::sample_field([](volmesh::Vec3 p) { return 0.09 * tanglecube_dm_mm(p); }, tangle),
                          out / "tanglecube_facet_size_128.inr");
    volmesh::write_volume(volmesh::sample_field([](volmesh::Vec3 p) { return 40 - norm(p); }, cube_grid(128, 50)), out / "sphere_128.inr");
  } catch (const volmesh::Error& e) {
    std::fprintf(stderr, "bench_images: %s\n", e.what());
    return volmesh::exit_status(e.code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_images: %s\n", e.what());
    return 70;
  }
  return 0;
}
