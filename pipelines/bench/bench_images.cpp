// The synthetic inputs of the benchmarks, written as INRIMAGE files that both volmesh and CGAL read:
//   tanglecube_128.inr             -f of the tanglecube x^4 - 5x^2 + y^4 - 5y^2 + z^4 - 5z^2 + 11.8 (10 mm per
//                                  unit) at 128^3: the paper's figure 2 shape, inside where the value is > 0
//   tanglecube_facet_size_128.inr  the paper's boundary sizing 0.09 dM (section 6.1), in mm
//   sphere_128.inr                 40 - |p| mm (a ball of radius 40 mm) at 128^3 over 100 mm: the scaling series
//   bench_images OUTPUT_FOLDER
// and, asked for, a synthetic CT (int16 Hounsfield units, 0.7 x 0.7 x 0.8 mm, uncompressed MetaImage so that
// its size on disk is its size in memory): air, a body of soft tissue with two lungs, and 20 bones of
// cortical bone (1,000 HU) around marrow (400 HU) -- 12 vertebrae with spinous processes, 4 ribs (thin
// tubes), a sternum, a pelvis, 2 femurs -- each blurred over about a voxel (partial volume) and with a
// deterministic noise of +-15 HU. Bone is where the value is above 300 HU (`--iso 300`). A scan longer than
// 480 mm repeats the skeleton along z (a whole-body scan), so its bones are more than 20.
//   bench_images OUTPUT_FOLDER --ct NX NY NZ    writes ct_NXxNYxNZ.mha
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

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


// The synthetic CT. A bone is a signed distance (mm, negative inside) and the box it lies in.
struct Bone {
  volmesh::Vec3 lo, hi;  // mm, the bone's box (its distance is only evaluated within it plus the blur)
  double (*distance)(const Bone&, volmesh::Vec3);
  volmesh::Vec3 c;  // centre
  volmesh::Vec3 r;  // radii or half sizes
  double a0 = 0, a1 = 0;  // arcs (ribs), radians
};

double ellipse_norm(double x, double y, double rx, double ry) { return std::sqrt(x * x / (rx * rx) + y * y / (ry * ry)); }

// A vertebra: an elliptic cylinder (the body) with a box behind it (the spinous process).
double vertebra(const Bone& b, volmesh::Vec3 p) {
  const volmesh::Vec3 q = p - b.c;
  const double radial = (ellipse_norm(q.x, q.y, b.r.x, b.r.y) - 1) * std::min(b.r.x, b.r.y);
  const double body = std::max(radial, std::abs(q.z) - b.r.z);
  const double process = std::max({std::abs(q.x) - 4.0, std::abs(q.y - b.r.y - 10) - 10.0, std::abs(q.z) - b.r.z * 0.6});
  return std::min(body, process);
}
// A box with rounded edges of radius 3 mm.
double rounded_box(const Bone& b, volmesh::Vec3 p) {
  const volmesh::Vec3 q = p - b.c;
  const double dx = std::abs(q.x) - (b.r.x - 3), dy = std::abs(q.y) - (b.r.y - 3), dz = std::abs(q.z) - (b.r.z - 3);
  const double outside = std::sqrt(std::pow(std::max(dx, 0.0), 2) + std::pow(std::max(dy, 0.0), 2) + std::pow(std::max(dz, 0.0), 2));
  return outside + std::min(std::max({dx, dy, dz}), 0.0) - 3;
}
// A capsule along z (a femur): radius r.x, half length r.z.
double capsule(const Bone& b, volmesh::Vec3 p) {
  const volmesh::Vec3 q = p - b.c;
  const double z = std::clamp(q.z, -b.r.z, b.r.z);
  return std::sqrt(q.x * q.x + q.y * q.y + (q.z - z) * (q.z - z)) - b.r.x;
}
// A rib: a tube of radius r.z around an arc of the ellipse of radii (r.x, r.y) in the plane z = c.z,
// between angles a0 and a1, with round ends. The distance to the ellipse is approximated by that to the
// nearest of its points sampled every degree, which is within 0.01 mm at these radii.
double rib(const Bone& b, volmesh::Vec3 p) {
  double best = 1e9;
  for (double a = b.a0; a <= b.a1 + 1e-9; a += 3.14159265358979 / 180) {
    const volmesh::Vec3 on{b.c.x + b.r.x * std::cos(a), b.c.y + b.r.y * std::sin(a), b.c.z};
    best = std::min(best, norm(p - on));
  }
  return best - b.r.z;
}

std::vector<Bone> skeleton(double z0_mm) {
  std::vector<Bone> bones;
  const auto add = [&](double (*d)(const Bone&, volmesh::Vec3), volmesh::Vec3 c, volmesh::Vec3 r, volmesh::Vec3 extent, double a0 = 0, double a1 = 0) {
    Bone b;
    b.distance = d;
    b.c = c + volmesh::Vec3{0, 0, z0_mm};
    b.r = r;
    b.lo = b.c - extent;
    b.hi = b.c + extent;
    b.a0 = a0;
    b.a1 = a1;
    bones.push_back(b);
  };
  // z runs from the feet (0) to the head (480 mm) of the section.
  for (int v = 0; v < 12; ++v)
    add(vertebra, {0, 55, 200 + 24.0 * v}, {20, 15, 9}, {21, 36, 10});
  for (int r = 0; r < 4; ++r) {
    const double z = 330 + 30.0 * r;
    add(rib, {0, 20, z}, {115, 80, 5}, {121, 86, 6}, -0.25 * 3.14159265358979, 1.25 * 3.14159265358979);
  }
  add(rounded_box, {0, -78, 375}, {15, 6, 70}, {16, 7, 71});
  add(rounded_box, {0, 30, 150}, {100, 30, 25}, {101, 31, 26});
  add(capsule, {-75, 10, 55}, {14, 0, 45}, {15, 15, 60});
  add(capsule, {75, 10, 55}, {14, 0, 45}, {15, 15, 60});
  return bones;
}

// A deterministic noise in [-1, 1] for voxel n (a 64-bit mix of its index).
double noise(std::uint64_t n) {
  n ^= n >> 33;
  n *= 0xff51afd7ed558ccdULL;
  n ^= n >> 33;
  n *= 0xc4ceb9fe1a85ec53ULL;
  n ^= n >> 33;
  return static_cast<double>(n >> 11) / static_cast<double>(1ULL << 52) - 1;
}

volmesh::Volume synthetic_ct(int nx, int ny, int nz) {
  volmesh::ImageGeometry g;
  g.size = {nx, ny, nz};
  g.spacing_mm = {0.7, 0.7, 0.8};
  g.origin_mm = {-0.35 * (nx - 1), -0.35 * (ny - 1), 0};
  std::vector<std::int16_t> hu(static_cast<std::size_t>(g.voxel_count()));
  const double length_mm = 0.8 * (nz - 1);
  std::vector<Bone> bones;
  for (double z0 = 0; z0 < length_mm; z0 += 480)
    for (const Bone& b : skeleton(z0)) bones.push_back(b);
  constexpr double kBlurMm = 0.5;  // the partial-volume width: HU = tissue + (bone - tissue) * smoothstep
  const auto slab = [&](int k0, int k1) {
    std::vector<double> bone_weight;  // per voxel of a slice: the bone fraction, marrow fraction
    std::vector<double> marrow_weight;
    for (int k = k0; k < k1; ++k) {
      const double z = 0.8 * k;
      bone_weight.assign(static_cast<std::size_t>(nx) * ny, 0);
      marrow_weight.assign(bone_weight.size(), 0);
      for (const Bone& b : bones) {
        if (z < b.lo.z - 2 || z > b.hi.z + 2) continue;
        const int i0 = std::max(0, static_cast<int>((b.lo.x - 2 - g.origin_mm.x) / 0.7)), i1 = std::min(nx - 1, static_cast<int>((b.hi.x + 2 - g.origin_mm.x) / 0.7) + 1);
        const int j0 = std::max(0, static_cast<int>((b.lo.y - 2 - g.origin_mm.y) / 0.7)), j1 = std::min(ny - 1, static_cast<int>((b.hi.y + 2 - g.origin_mm.y) / 0.7) + 1);
        for (int j = j0; j <= j1; ++j)
          for (int i = i0; i <= i1; ++i) {
            const volmesh::Vec3 p{g.origin_mm.x + 0.7 * i, g.origin_mm.y + 0.7 * j, z};
            const double d = b.distance(b, p);
            const auto weight = [&](double s) { return std::clamp(0.5 - s / (2 * kBlurMm), 0.0, 1.0); };
            const std::size_t n = static_cast<std::size_t>(i) + static_cast<std::size_t>(nx) * j;
            bone_weight[n] = std::max(bone_weight[n], weight(d));
            marrow_weight[n] = std::max(marrow_weight[n], weight(d + 2));  // 2 mm of cortex
          }
      }
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const double x = g.origin_mm.x + 0.7 * i, y = g.origin_mm.y + 0.7 * j;
          const std::size_t n = static_cast<std::size_t>(i) + static_cast<std::size_t>(nx) * j;
          // Soft tissue inside the body's elliptic cylinder (150 x 115 mm), lungs in the chest, air around.
          const double body = std::clamp(0.5 - (ellipse_norm(x, y, 150, 115) - 1) * 115 / (2 * kBlurMm), 0.0, 1.0);
          const double zc = std::fmod(z, 480.0);
          double lung = 0;
          for (const double side : {-60.0, 60.0})
            lung = std::max(lung, std::clamp(0.5 - (std::sqrt(std::pow((x - side) / 45, 2) + std::pow((y + 5) / 55, 2) + std::pow((zc - 375) / 90, 2)) - 1) * 45 / (2 * kBlurMm), 0.0, 1.0));
          double v = -1000 + body * 1040;  // air -1000, soft tissue 40
          v += lung * body * (-850 - 40);
          v += bone_weight[n] * (1000 - v);
          v += marrow_weight[n] * (400 - 1000);
          v += 15 * noise(static_cast<std::uint64_t>(n) + static_cast<std::uint64_t>(nx) * ny * k);
          hu[n + static_cast<std::size_t>(nx) * ny * k] = static_cast<std::int16_t>(std::lround(v));
        }
    }
  };
  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> team;
  for (unsigned t = 0; t < threads; ++t)
    team.emplace_back(slab, static_cast<int>(nz * t / threads), static_cast<int>(nz * (t + 1) / threads));
  for (auto& t : team) t.join();
  return volmesh::Volume(g, std::move(hu));
}

}  // namespace

int main(int argc, char** argv) {
  const bool ct = argc == 6 && std::string(argv[2]) == "--ct";
  if (argc != 2 && !ct) {
    std::fprintf(stderr, "usage: bench_images OUTPUT_FOLDER [--ct NX NY NZ]\n");
    return 64;
  }
  try {
    const std::filesystem::path out = argv[1];
    std::filesystem::create_directories(out);
    if (ct) {
      const int nx = std::stoi(argv[3]), ny = std::stoi(argv[4]), nz = std::stoi(argv[5]);
      volmesh::write_volume(synthetic_ct(nx, ny, nz), out / ("ct_" + std::string(argv[3]) + "x" + argv[4] + "x" + argv[5] + ".mha"));
      return 0;
    }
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
