// Memory figure of the sparse backend (issue 3): a synthetic 1024^3 label image holding a few tubes
// (under 2% foreground) is generated slab by slab straight into build_sparse_label_oracle, so the dense
// uint8 volume (1 GiB) never exists; prints the peak resident set size, the build time and the cost of
// queries on the result. Nothing is written to disk.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "volmesh/oracle_vdb/vdb_oracle.hpp"

namespace {

using namespace volmesh;

struct Tube {
  int axis;         // 0: along x, 1: along y, 2: along z
  double u, v;      // centre in the two other coordinates (voxels)
  double radius;    // voxels
  std::uint8_t label;
};

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

}  // namespace

int main() {
  constexpr std::int64_t n = 1024, depth = 16;
  const std::vector<Tube> tubes = {{0, 200, 300, 24, 1}, {0, 700, 650, 20, 2}, {0, 450, 900, 16, 3}, {1, 150, 520, 24, 4},
                                   {1, 820, 180, 20, 5}, {1, 600, 760, 16, 6}, {2, 330, 820, 24, 7}, {2, 880, 420, 20, 8}};
  ImageGeometry g;
  g.size = {n, n, n};
  g.spacing_mm = {0.5, 0.5, 0.5};
  std::int64_t foreground = 0;
  const double before_mib = peak_rss_mib();
  const auto start = std::chrono::steady_clock::now();
  const auto oracle = build_sparse_label_oracle(
      g,
      [&](const SlabSink& sink) {
        ImageGeometry slab_geometry = g;
        slab_geometry.size[2] = depth;
        Volume slab(slab_geometry, ScalarType::UInt8);
        auto& v = std::get<VoxelBuffer<std::uint8_t>>(slab.storage());
        for (std::int64_t k0 = 0; k0 < n; k0 += depth) {
          std::fill(v.begin(), v.end(), 0);
          for (std::int64_t dk = 0; dk < depth; ++dk)
            for (std::int64_t j = 0; j < n; ++j) {
              std::uint8_t* row = v.data() + (dk * n + j) * n;
              const double y = static_cast<double>(j), z = static_cast<double>(k0 + dk);
              for (const Tube& t : tubes) {
                // Each tube meets a row of constant (y, z) in an interval of x (or not at all).
                if (t.axis == 0) {
                  if ((y - t.u) * (y - t.u) + (z - t.v) * (z - t.v) < t.radius * t.radius) std::fill(row, row + n, t.label);
                  continue;
                }
                const double other = t.axis == 1 ? z : y;  // the coordinate the tube's section depends on besides x
                const double d2 = t.radius * t.radius - (other - t.v) * (other - t.v);
                if (d2 <= 0) continue;
                const double half = std::sqrt(d2);
                const auto lo = static_cast<std::int64_t>(std::max(0.0, std::ceil(t.u - half)));
                const auto hi = static_cast<std::int64_t>(std::min(static_cast<double>(n - 1), std::floor(t.u + half)));
                for (std::int64_t i = lo; i <= hi; ++i) row[i] = t.label;
              }
            }
          for (std::uint8_t x : v) foreground += x != 0;
          sink(k0, slab);
        }
      },
      {}, "tubes");
  const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  // Queries on the result, to show the sparse oracle is usable: random points and 1 mm segments.
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0, (n - 1) * 0.5);
  std::normal_distribution<double> dir(0, 1);
  constexpr int queries = 200000;
  std::int64_t labelled = 0, crossings = 0;
  std::vector<Crossing> out;
  const auto q0 = std::chrono::steady_clock::now();
  for (int q = 0; q < queries; ++q) {
    const Vec3 p{u(rng), u(rng), u(rng)};
    labelled += oracle->subdomain_at(p) != 0;
    Vec3 d{dir(rng), dir(rng), dir(rng)};
    d = (1.0 / norm(d)) * d;
    out.clear();
    oracle->crossings(p, p + d, out);
    crossings += static_cast<std::int64_t>(out.size());
  }
  const double query_ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - q0).count() / queries;

  std::printf("image:             %lld^3 uint8 labels, %zu tubes, %lld foreground voxels (%.2f%%)\n", static_cast<long long>(n),
              tubes.size(), static_cast<long long>(foreground), 100.0 * static_cast<double>(foreground) / static_cast<double>(n * n * n));
  std::printf("dense uint8 size:  %.0f MiB (never allocated)\n", static_cast<double>(n * n * n) / (1024.0 * 1024.0));
  std::printf("build time:        %.1f s (slabs of %lld slices)\n", build_s, static_cast<long long>(depth));
  std::printf("peak RSS:          %.0f MiB (%.0f MiB before building)\n", peak_rss_mib(), before_mib);
  std::printf("labels:            %zu\n", oracle->labels().size());
  std::printf("query (point + 1 mm segment): %.0f ns, %lld of %d points labelled, %lld crossings\n", query_ns,
              static_cast<long long>(labelled), queries, static_cast<long long>(crossings));
  return 0;
}
