// The cost per call of the two queries the refiner makes all the time, subdomain_at and crossings, for the
// dense oracles on the bundled images: the grey-level skull (iso 2.9, the paper's case) and the liver label map.
// The targets on a 2-core machine: subdomain_at under 100 ns, crossings on a 2-voxel segment under 1 us.
//
// Queries are generated once with a fixed seed, outside the timed loop, so runs are comparable and the figure
// holds no random-number generation. They are spread over the whole bounding box, so for the liver (52 MB of
// nodes) cache and TLB misses are part of the figure: a worst case, as the refiner's queries have more locality.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "volmesh/image/io.hpp"
#include "volmesh/oracle/grey_oracle.hpp"
#include "volmesh/oracle/label_oracle.hpp"

namespace volmesh {
namespace {

// A power of two, so that cycling through the queries is a mask, not a division.
constexpr std::size_t kQueries = 65536;
// The refiner's reference case uses 2 mm sizes, so its edges are about this long.
constexpr double kMeshEdgeMm = 2.0;

struct Segment {
  Vec3 a, b;
};

// One image's oracle and its pre-generated queries, all in the oracle's grid frame.
struct Case {
  std::unique_ptr<Oracle> oracle;
  std::size_t seed_count = 0;
  std::vector<Vec3> points;                // uniform in the bounding box
  std::vector<Segment> segments_2vox;      // uniform start, uniform direction, 2 * the largest spacing long
  std::vector<Segment> segments_2mm;       // the same, kMeshEdgeMm long
  std::vector<Segment> segments_boundary;  // centred on a surface seed, 1 voxel each way, so the root finder runs
};

Vec3 uniform_in(const Box3& box, std::mt19937& rng) {
  Vec3 p;
  for (int a = 0; a < 3; ++a) p[a] = std::uniform_real_distribution<double>(box.lo[a], box.hi[a])(rng);
  return p;
}

// Uniform on the unit sphere (Archimedes: z uniform in [-1, 1] and the azimuth uniform give a uniform area).
Vec3 uniform_direction(std::mt19937& rng) {
  const double z = std::uniform_real_distribution<double>(-1, 1)(rng);
  const double phi = std::uniform_real_distribution<double>(0, 2 * kPi)(rng);
  const double r = std::sqrt(1 - z * z);
  return {r * std::cos(phi), r * std::sin(phi), z};
}

Case make_case(std::unique_ptr<Oracle> oracle, const ImageGeometry& geometry) {
  const Vec3& h = geometry.spacing_mm;
  const double voxel_mm = std::max({h.x, h.y, h.z});
  Case c;
  c.oracle = std::move(oracle);
  const Box3 box = c.oracle->bounding_box();
  const std::vector<SurfaceSeed> seeds = c.oracle->seeds();
  c.seed_count = seeds.size();
  std::mt19937 rng(20240601);
  const auto segment_from = [&](double length_mm) {
    const Vec3 a = uniform_in(box, rng);
    return Segment{a, a + length_mm * uniform_direction(rng)};
  };
  std::uniform_int_distribution<std::size_t> pick_seed(0, seeds.empty() ? 0 : seeds.size() - 1);
  for (std::size_t q = 0; q < kQueries; ++q) {
    c.points.push_back(uniform_in(box, rng));
    c.segments_2vox.push_back(segment_from(2 * voxel_mm));
    c.segments_2mm.push_back(segment_from(kMeshEdgeMm));
    if (seeds.empty()) continue;
    const Vec3 s = seeds[pick_seed(rng)].point;
    const Vec3 d = voxel_mm * uniform_direction(rng);
    c.segments_boundary.push_back({s - d, s + d});
  }
  return c;
}

const Case& skull() {
  static const Case c = [] {
    const Volume volume = read_volume(VOLMESH_TESTDATA_DIR "/skull_2.9.inr");
    GreyOracleOptions options;
    options.iso = 2.9;
    return make_case(std::make_unique<GreyLevelOracle>(volume, options, "skull_2.9.inr"), volume.geometry());
  }();
  return c;
}

const Case& liver() {
  static const Case c = [] {
    const Volume volume = read_volume(VOLMESH_TESTDATA_DIR "/liver.inr.gz");
    return make_case(std::make_unique<LabelOracle>(volume, LabelOracleOptions{}, "liver.inr.gz"), volume.geometry());
  }();
  return c;
}

using CaseGetter = const Case& (*)();

// The case, built on first use (the first call happens before the timed loop), or null after reporting why it
// could not be built.
const Case* load(benchmark::State& state, CaseGetter get) {
  try {
    return &get();
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return nullptr;
  }
}

void subdomain_at(benchmark::State& state, CaseGetter get) {
  const Case* c = load(state, get);
  if (!c) return;
  const Oracle& oracle = *c->oracle;  // through the interface, as the mesher calls it
  std::size_t q = 0;
  std::int64_t labelled = 0;
  for (auto _ : state) {
    const Label label = oracle.subdomain_at(c->points[q]);
    benchmark::DoNotOptimize(label);
    labelled += label != 0;
    q = (q + 1) & (kQueries - 1);
  }
  state.counters["labelled_fraction"] =
      benchmark::Counter(static_cast<double>(labelled), benchmark::Counter::kAvgIterations);
}

void crossings(benchmark::State& state, CaseGetter get, std::vector<Segment> Case::*segments) {
  const Case* c = load(state, get);
  if (!c) return;
  const Oracle& oracle = *c->oracle;
  const std::vector<Segment>& s = c->*segments;
  if (s.empty()) {
    state.SkipWithError("the oracle has no surface seeds");
    return;
  }
  std::vector<Crossing> out;
  std::size_t q = 0;
  std::int64_t found = 0;
  for (auto _ : state) {
    out.clear();
    oracle.crossings(s[q].a, s[q].b, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
    found += static_cast<std::int64_t>(out.size());
    q = (q + 1) & (kQueries - 1);
  }
  state.counters["crossings_per_call"] =
      benchmark::Counter(static_cast<double>(found), benchmark::Counter::kAvgIterations);
  // Boundary segments cycle through the seeds, so few seeds mean a warm cache: the reader should know how many.
  if (segments == &Case::segments_boundary) state.counters["seeds"] = static_cast<double>(c->seed_count);
}

// Registered before main runs, as BENCHMARK() does, under names "<image>/<query>".
const bool registered = [] {
  const std::pair<const char*, CaseGetter> cases[] = {{"skull", skull}, {"liver", liver}};
  for (const auto& [name, get] : cases) {
    const std::string prefix = std::string(name) + "/";
    benchmark::RegisterBenchmark((prefix + "subdomain_at").c_str(), subdomain_at, get);
    benchmark::RegisterBenchmark((prefix + "crossings_2vox").c_str(), crossings, get, &Case::segments_2vox);
    benchmark::RegisterBenchmark((prefix + "crossings_2mm").c_str(), crossings, get, &Case::segments_2mm);
    benchmark::RegisterBenchmark((prefix + "crossings_boundary").c_str(), crossings, get, &Case::segments_boundary);
  }
  return true;
}();

}  // namespace
}  // namespace volmesh

BENCHMARK_MAIN();
