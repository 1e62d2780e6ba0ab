#include <gtest/gtest.h>

#include <limits>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "volmesh/oracle/detail/roots.hpp"
#include "random_balls.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/oracle/analytic.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/oracle/grey_oracle.hpp"
#include "volmesh/oracle/label_oracle.hpp"

namespace volmesh {
namespace {

// ----------------------------------------------------------------------------------------- roots

TEST(Roots, CubicWithThreeSimpleRoots) {
  // (t - 0.2)(t - 0.5)(t - 0.9) = t^3 - 1.6 t^2 + 0.73 t - 0.09
  const double c[4] = {-0.09, 0.73, -1.6, 1};
  double r[3];
  ASSERT_EQ(detail::sign_transitions(c, 3, 0, 1, r), 3);
  EXPECT_NEAR(r[0], 0.2, 1e-14);
  EXPECT_NEAR(r[1], 0.5, 1e-14);
  EXPECT_NEAR(r[2], 0.9, 1e-14);
}

TEST(Roots, DoubleRootIsATouchNotACrossing) {
  const double c[3] = {0.25, -1, 1};  // (t - 0.5)^2
  double r[2];
  EXPECT_EQ(detail::sign_transitions(c, 2, 0, 1, r), 0);
  const double d[4] = {-0.25 * 0.7, 0.25 + 0.7, -1 - 0.7, 1};  // (t - 0.5)^2 (t - 0.7): only 0.7 changes sign
  ASSERT_EQ(detail::sign_transitions(d, 3, 0, 1, r), 1);
  EXPECT_NEAR(r[0], 0.7, 1e-12);
}

TEST(Roots, RootsOutsideTheIntervalAreIgnored) {
  const double c[2] = {-2, 1};  // t = 2
  double r[1];
  EXPECT_EQ(detail::sign_transitions(c, 1, 0, 1, r), 0);
}

// ------------------------------------------------------------------------------------- analytic

TEST(Analytic, SphereDiameterCrossesTwiceAtTheRadius) {
  const AnalyticOracle sphere = make_sphere({1, 2, 3}, 5);
  std::vector<Crossing> c;
  sphere.crossings({-9, 2, 3}, {11, 2, 3}, c);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_NEAR(c[0].point.x, -4, 1e-12);
  EXPECT_NEAR(c[1].point.x, 6, 1e-12);
  EXPECT_EQ(c[0].before, 0);
  EXPECT_EQ(c[0].after, 1);
  EXPECT_EQ(c[1].before, 1);
  EXPECT_EQ(c[1].after, 0);
  EXPECT_EQ(sphere.subdomain_at({1, 2, 3}), 1);
  EXPECT_EQ(sphere.subdomain_at({1, 2, 8.01}), 0);
}

TEST(Analytic, TangentSegmentDoesNotCross) {
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 2);
  std::vector<Crossing> c;
  sphere.crossings({2, -3, 0}, {2, 3, 0}, c);  // touches the sphere at (2, 0, 0)
  EXPECT_TRUE(c.empty());
  sphere.crossings({1.999, -3, 0}, {1.999, 3, 0}, c);  // a shallow chord does cross, twice
  EXPECT_EQ(c.size(), 2u);
}

TEST(Analytic, TorusAxisLineCrossesFourTimes) {
  const AnalyticOracle torus = make_torus({0, 0, 0}, 3, 1);
  std::vector<Crossing> c;
  torus.crossings({-5, 0, 0}, {5, 0, 0}, c);
  ASSERT_EQ(c.size(), 4u);
  const double expected[4] = {-4, -2, 2, 4};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(c[i].point.x, expected[i], 1e-10);
  EXPECT_EQ(torus.subdomain_at({0, 0, 0}), 0);  // the hole
  EXPECT_EQ(torus.subdomain_at({3, 0, 0}), 1);
}

TEST(Analytic, TanglecubeDiagonalCrossesFourTimes) {
  const AnalyticOracle cube = make_tanglecube();
  std::vector<Crossing> c;
  cube.crossings({-2.5, -2.5, -2.5}, {2.5, 2.5, 2.5}, c);
  ASSERT_EQ(c.size(), 4u);
  // 3x^4 - 15x^2 + 11.8 = 0 on x = y = z
  const double outer = std::sqrt((15 + std::sqrt(225 - 12 * 11.8)) / 6), inner = std::sqrt((15 - std::sqrt(225 - 12 * 11.8)) / 6);
  EXPECT_NEAR(c[0].point.x, -outer, 1e-10);
  EXPECT_NEAR(c[1].point.x, -inner, 1e-10);
  EXPECT_NEAR(c[2].point.x, inner, 1e-10);
  EXPECT_NEAR(c[3].point.x, outer, 1e-10);
}

TEST(Analytic, NestedSpheresLabelsInOrder) {
  const AnalyticOracle nested = make_nested_spheres({0, 0, 0}, 1, 2, 3);
  std::vector<Crossing> c;
  nested.crossings({0, 0, 0}, {4, 0, 0}, c);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0].before, 1);
  EXPECT_EQ(c[0].after, 2);
  EXPECT_EQ(c[1].after, 3);
  EXPECT_EQ(c[2].after, 0);
  EXPECT_NEAR(c[1].point.x, 2, 1e-12);
}

TEST(Analytic, SeedsOnBothOfTwoSpheres) {
  const AnalyticOracle two = make_two_spheres({-3, 0, 0}, 1.5, {3, 0, 0}, 1);
  const auto seeds = two.seeds();
  bool near1 = false, near2 = false;
  for (const SurfaceSeed& s : seeds) {
    const double d1 = std::abs(norm(s.point - Vec3{-3, 0, 0}) - 1.5), d2 = std::abs(norm(s.point - Vec3{3, 0, 0}) - 1);
    EXPECT_LT(std::min(d1, d2), 1e-9);
    near1 |= d1 < 1e-9;
    near2 |= d2 < 1e-9;
  }
  EXPECT_TRUE(near1);
  EXPECT_TRUE(near2);
}

// ---------------------------------------------------------------------------------- grey oracle

// A rotated, anisotropic, offset grid around a sphere of radius 10 mm at `center`.
ImageGeometry sphere_grid() {
  ImageGeometry g;
  g.size = {30, 26, 22};
  g.spacing_mm = {1.0, 1.2, 1.4};
  g.direction = rotation({0.3, 1, -0.2}, 0.4);
  g.origin_mm = {5, -7, 2};
  return g;
}

struct SampledSphere {
  Vec3 center;
  double radius = 10;
  ImageGeometry geometry = sphere_grid();
  std::unique_ptr<GreyLevelOracle> oracle;
  std::unique_ptr<AnalyticOracle> truth;

  SampledSphere() {
    center = geometry.index_to_world({14.5, 12.5, 10.5});
    // Grey values = 100 - 10 * signed distance: iso 100 is the sphere, inside above.
    const Volume image = sample_field([&](Vec3 p) { return 100 - 10 * (norm(p - center) - radius); }, geometry);
    GreyOracleOptions options;
    options.iso = 100;
    oracle = std::make_unique<GreyLevelOracle>(image, options, "sphere");
    truth = std::make_unique<AnalyticOracle>(make_sphere(center, radius));
  }
  // Grid frame point -> world.
  Vec3 world(Vec3 p) const { return oracle->grid_to_world(p); }
};

// Label changes seen by sampling the segment densely: what crossings() must report.
int sampled_changes(const Oracle& o, Vec3 a, Vec3 b, int samples) {
  int changes = 0;
  Label prev = o.subdomain_at(a);
  for (int i = 1; i <= samples; ++i) {
    const Label l = o.subdomain_at(a + (static_cast<double>(i) / samples) * (b - a));
    changes += l != prev;
    prev = l;
  }
  return changes;
}

// The dual edge of an exactly flat cell had a NaN end; the voxel walk never ended on it. Non-finite
// segments cross nothing, at once.
TEST(GreyOracle, NonFiniteSegmentCrossesNothing) {
  const SampledSphere s;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  std::vector<Crossing> out;
  s.oracle->crossings({nan, 10, 10}, {20, 12, 14}, out);
  s.oracle->crossings({3, 4, 5}, {inf, 12, 14}, out);
  s.oracle->crossings({3, 4, 5}, {-inf, nan, 14}, out);
  EXPECT_TRUE(out.empty());
  s.oracle->crossings({-5, 12.5 * 1.2, 10.5 * 1.4}, {40, 12.5 * 1.2, 10.5 * 1.4}, out);
  EXPECT_EQ(out.size(), 2u) << "a finite diameter still crosses twice";
}

TEST(GreyOracle, InsideTestMatchesTruthAwayFromSurface) {
  const SampledSphere s;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-5, 40);
  int checked = 0;
  for (int n = 0; n < 20000; ++n) {
    const Vec3 p{u(rng), u(rng), u(rng)};
    const double distance = std::abs(norm(s.world(p) - s.center) - s.radius);
    if (distance < 1.5) continue;  // farther than one voxel diagonal-ish from the surface
    ASSERT_EQ(s.oracle->subdomain_at(p), s.truth->subdomain_at(s.world(p))) << to_string(p);
    ++checked;
  }
  EXPECT_GT(checked, 10000);
}

TEST(GreyOracle, CrossingsAreExactRootsOfTheInterpolantAndNearTheSphere) {
  const SampledSphere s;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 30), len(0.5, 12);
  std::normal_distribution<double> dir(0, 1);
  int total = 0;
  for (int n = 0; n < 3000; ++n) {
    const Vec3 a{u(rng), u(rng), u(rng)};
    Vec3 d{dir(rng), dir(rng), dir(rng)};
    d = (len(rng) / norm(d)) * d;
    const Vec3 b = a + d;
    std::vector<Crossing> got, expected;
    s.oracle->crossings(a, b, got);
    s.truth->crossings(s.world(a), s.world(b), expected);
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_NEAR(s.oracle->value_at(got[i].point), 100, 1e-9) << "not a root of f - iso";
      EXPECT_LT(std::abs(norm(s.world(got[i].point) - s.center) - s.radius), 0.05) << "too far from the true sphere";
      EXPECT_NE(got[i].before, got[i].after);
      if (i) {
        EXPECT_GT(got[i].t, got[i - 1].t);
        EXPECT_EQ(got[i].before, got[i - 1].after);
      }
    }
    // Counts agree with the true sphere unless an endpoint or the closest approach of the segment lies
    // within interpolation error of it (a chord shallower than that may or may not be seen).
    const auto near_surface = [&](Vec3 p) { return std::abs(norm(s.world(p) - s.center) - s.radius) < 0.05; };
    const Vec3 wa = s.world(a), wd = s.world(b) - wa;
    const double t_closest = std::clamp(dot(s.center - wa, wd) / dot(wd, wd), 0.0, 1.0);
    const bool grazing = std::abs(norm(wa + t_closest * wd - s.center) - s.radius) < 0.05;
    if (!near_surface(a) && !near_surface(b) && !grazing) {
      EXPECT_EQ(got.size(), expected.size()) << to_string(a) << " -> " << to_string(b);
    }
    // And always exactly with the interpolant itself, sampled finely.
    EXPECT_EQ(static_cast<int>(got.size()), sampled_changes(*s.oracle, a, b, 4000)) << to_string(a) << " -> " << to_string(b);
    total += static_cast<int>(got.size());
  }
  EXPECT_GT(total, 300);
}

TEST(GreyOracle, DegenerateSegmentsMatchFineSampling) {
  const SampledSphere s;
  const Vec3 h = s.geometry.spacing_mm;
  const Vec3 c{14.5 * h.x, 12.5 * h.y, 10.5 * h.z};  // sphere centre in the grid frame
  const std::vector<std::pair<Vec3, Vec3>> segments = {
      {{0, 12 * h.y, 10 * h.z}, {29 * h.x, 12 * h.y, 10 * h.z}},        // along a grid line (in two grid planes)
      {{0, 0, 0}, {21 * h.x, 21 * h.y, 21 * h.z}},                      // through cell corners
      {{-20, c.y, c.z}, {60, c.y, c.z}},                                 // starts and ends outside the image
      {{c.x, c.y, 3 * h.z}, {c.x + 20, c.y, 3 * h.z}},                   // in a grid plane
      {c, c + Vec3{40, 1, 0.5}},                                          // from the centre out of the image
  };
  for (const auto& [a, b] : segments) {
    std::vector<Crossing> got;
    s.oracle->crossings(a, b, got);
    EXPECT_EQ(static_cast<int>(got.size()), sampled_changes(*s.oracle, a, b, 200000)) << to_string(a) << " -> " << to_string(b);
  }
}

TEST(GreyOracle, SegmentStartingOnTheSurface) {
  const SampledSphere s;
  const Vec3 h = s.geometry.spacing_mm;
  const Vec3 c{14.5 * h.x, 12.5 * h.y, 10.5 * h.z};
  std::vector<Crossing> first;
  s.oracle->crossings(c, c + Vec3{30, 0, 0}, first);
  ASSERT_EQ(first.size(), 1u);
  const Vec3 on = first[0].point;
  std::vector<Crossing> outward, inward;
  s.oracle->crossings(on, on + Vec3{5, 0, 0}, outward);
  s.oracle->crossings(on, on - Vec3{5, 0, 0}, inward);
  // At the root itself the label is the one on whichever side the rounding puts it: at most one crossing, at t ~ 0.
  EXPECT_LE(outward.size() + inward.size(), 1u);
  for (const auto* list : {&outward, &inward})
    for (const Crossing& x : *list) EXPECT_LT(x.t, 1e-9);
}

TEST(GreyOracle, ZeroLengthSegmentHasNoCrossing) {
  const SampledSphere s;
  std::vector<Crossing> c;
  s.oracle->crossings({3, 4, 5}, {3, 4, 5}, c);
  EXPECT_TRUE(c.empty());
}

TEST(GreyOracle, ObjectTouchingTheBorderIsClosed) {
  ImageGeometry g;
  g.size = {4, 4, 4};
  const Volume full = sample_field([](Vec3) { return 10.0; }, g);
  GreyOracleOptions options;
  options.iso = 5;
  options.outside_value = 0;
  // All voxels are inside: the surface is in the padding layer, so a line through the image crosses twice.
  Volume mixed = full;
  std::get<VoxelBuffer<float>>(mixed.storage())[0] = 0;
  const GreyLevelOracle o(mixed, options, "border");
  std::vector<Crossing> c;
  o.crossings({-3, 2, 2}, {6, 2, 2}, c);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_NEAR(c[0].point.x, -0.5, 1e-12);  // halfway between outside value 0 and 10 over one voxel
  EXPECT_NEAR(c[1].point.x, 3.5, 1e-12);
}

TEST(GreyOracle, SeedsOnFiftySmallBalls) {
  ImageGeometry g;
  g.size = {64, 64, 64};
  g.spacing_mm = {1, 1, 1};
  const auto balls = test::random_balls({3, 4, 60});
  const Volume image = sample_field(
      [&](Vec3 p) {
        double d = 1e9;
        for (const auto& [c, r] : balls) d = std::min(d, norm(p - c) - r);
        return -d;  // positive inside
      },
      g);
  GreyOracleOptions options;
  options.iso = 0;
  const GreyLevelOracle o(image, options, "balls");
  const auto seeds = o.seeds();
  for (const auto& [c, r] : balls) {
    bool found = false;
    for (const SurfaceSeed& s : seeds) found |= std::abs(norm(s.point - c) - r) < 0.5;
    EXPECT_TRUE(found) << "no seed on the ball at " << to_string(c) << " radius " << r;
  }
  for (const SurfaceSeed& s : seeds) EXPECT_NEAR(o.value_at(s.point), 0, 1e-9);
}

TEST(GreyOracle, SampledTorusMatchesTruth) {
  ImageGeometry g;
  g.size = {44, 44, 18};
  g.spacing_mm = {0.5, 0.5, 0.6};
  g.direction = rotation({0.2, 0.1, 1}, 0.3);
  g.origin_mm = {-11, -10, -5};
  const Vec3 center = g.index_to_world({21.5, 21.5, 8.5});
  // The torus axis is the world z axis through `center`; grey values = -distance to the tube.
  const auto tube_distance = [&](Vec3 p) {
    const Vec3 q = p - center;
    return std::hypot(std::hypot(q.x, q.y) - 6, q.z) - 2;
  };
  const Volume image = sample_field([&](Vec3 p) { return -tube_distance(p); }, g);
  GreyOracleOptions options;
  options.iso = 0;
  const GreyLevelOracle o(image, options, "torus");
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> ux(0, 21.5), uz(0, 10.2), len(0.5, 6);
  std::normal_distribution<double> dir(0, 1);
  int crossings = 0;
  for (int n = 0; n < 3000; ++n) {
    const Vec3 a{ux(rng), ux(rng), uz(rng)};
    if (std::abs(tube_distance(o.grid_to_world(a))) > 0.6) {
      ASSERT_EQ(o.subdomain_at(a), tube_distance(o.grid_to_world(a)) < 0 ? 1 : 0) << to_string(a);
    }
    Vec3 d{dir(rng), dir(rng), dir(rng)};
    d = (len(rng) / norm(d)) * d;
    std::vector<Crossing> got;
    o.crossings(a, a + d, got);
    for (const Crossing& c : got) EXPECT_LT(std::abs(tube_distance(o.grid_to_world(c.point))), 0.05);
    crossings += static_cast<int>(got.size());
  }
  EXPECT_GT(crossings, 300);
}

TEST(GreyOracle, SegmentLyingInAFlatIsosurfaceDoesNotCross) {
  ImageGeometry g;
  g.size = {8, 8, 8};
  const Volume ramp = sample_field([](Vec3 p) { return p.x; }, g);  // trilinear reproduces it exactly
  GreyOracleOptions options;
  options.iso = 3;
  const GreyLevelOracle o(ramp, options, "ramp");
  std::vector<Crossing> c;
  o.crossings({3, 1, 1}, {3, 6, 5}, c);  // inside the plane f = iso: f > iso nowhere on it
  EXPECT_TRUE(c.empty());
  o.crossings({1, 1, 1}, {5, 6, 5}, c);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0].point.x, 3, 1e-12);
}

TEST(GreyOracle, OneVoxelInclusionGetsASeed) {
  ImageGeometry g;
  g.size = {9, 9, 9};
  Volume v(g, ScalarType::Float32);
  std::get<VoxelBuffer<float>>(v.storage())[static_cast<std::size_t>(v.linear_index(4, 5, 3))] = 10;
  GreyOracleOptions options;
  options.iso = 5;
  const GreyLevelOracle o(v, options, "dot");
  const auto seeds = o.seeds();
  ASSERT_FALSE(seeds.empty());
  EXPECT_LT(norm(seeds[0].point - Vec3{4, 5, 3}), 1.0);
}

TEST(GreyOracle, IsovalueOutsideRangeIsRefused) {
  ImageGeometry g;
  g.size = {3, 3, 3};
  const Volume v = sample_field([](Vec3 p) { return p.x; }, g);
  GreyOracleOptions options;
  options.iso = 50;
  try {
    GreyLevelOracle o(v, options, "ct.nrrd");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
    EXPECT_NE(std::string(e.what()).find("ct.nrrd: isovalue 50"), std::string::npos) << e.what();
  }
}

TEST(GreyOracle, NaNVoxelsAreRefused) {
  ImageGeometry g;
  g.size = {3, 3, 3};
  Volume v = sample_field([](Vec3 p) { return p.x; }, g);
  std::get<VoxelBuffer<float>>(v.storage())[4] = std::nanf("");
  GreyOracleOptions options;
  options.iso = 1;
  try {
    GreyLevelOracle o(v, options, "ct.nrrd");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::BadData);
    EXPECT_NE(std::string(e.what()).find("NaN"), std::string::npos) << e.what();
  }
}

// The oracle reads the image in its own type: an int16 image answers as the same values in float, and a
// float64 image keeps differences a float32 copy would round away (1e-5 steps on 1000: float32's spacing
// there is 6e-5).
TEST(GreyOracle, KeepsTheImagesVoxelType) {
  ImageGeometry g;
  g.size = {12, 10, 9};
  g.spacing_mm = {0.7, 0.7, 0.8};
  std::vector<std::int16_t> hu(static_cast<std::size_t>(g.voxel_count()));
  std::vector<float> as_float(hu.size());
  for (std::size_t n = 0; n < hu.size(); ++n) {
    const std::int64_t i = static_cast<std::int64_t>(n) % 12, j = static_cast<std::int64_t>(n) / 12 % 10, k = static_cast<std::int64_t>(n) / 120;
    hu[n] = static_cast<std::int16_t>(1200 - 60 * ((i - 6) * (i - 6) + (j - 5) * (j - 5) + (k - 4) * (k - 4)));
    as_float[n] = hu[n];
  }
  GreyOracleOptions options;
  options.iso = 300;
  const GreyLevelOracle typed(Volume(g, hu), options, "ct"), floats(Volume(g, as_float), options, "ct");
  std::mt19937 random(4);
  std::uniform_real_distribution<double> u(-1, 9);
  std::vector<Crossing> a, b;
  int crossings = 0;
  for (int n = 0; n < 500; ++n) {
    const Vec3 p{u(random), u(random), u(random)}, q{u(random), u(random), u(random)};
    EXPECT_EQ(typed.subdomain_at(p), floats.subdomain_at(p));
    a.clear();
    b.clear();
    typed.crossings(p, q, a);
    floats.crossings(p, q, b);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t c = 0; c < a.size(); ++c) EXPECT_EQ(a[c].t, b[c].t);
    crossings += static_cast<int>(a.size());
  }
  EXPECT_GT(crossings, 100);
  EXPECT_EQ(typed.seeds().size(), floats.seeds().size());

  std::vector<double> ramp(static_cast<std::size_t>(g.voxel_count()));
  for (std::size_t n = 0; n < ramp.size(); ++n) ramp[n] = 1000 + 1e-5 * static_cast<double>(n % 12);
  options.iso = 1000 + 4.5e-5;
  const GreyLevelOracle fine(Volume(g, ramp), options, "ramp");
  std::vector<Crossing> cut;
  fine.crossings({0, 3.5, 3.2}, {7.7, 3.5, 3.2}, cut);  // along x, through voxels 0..11 (0.7 mm apart)
  ASSERT_EQ(cut.size(), 1u);
  EXPECT_NEAR(cut[0].point.x, 4.5 * 0.7, 1e-6);
}

// --------------------------------------------------------------------------------- label oracle

TEST(LabelOracle, LiverVoxelCentresGiveTheirLabel) {
  const Volume liver = read_volume(std::string(VOLMESH_TESTDATA_DIR) + "/liver.inr.gz");
  const LabelOracle o(liver, {}, "liver");
  EXPECT_EQ(o.labels(), (std::vector<Label>{84, 85, 127, 255}));
  const auto& h = liver.geometry().spacing_mm;
  const auto& size = liver.geometry().size;
  std::int64_t mismatches = 0, n = 0;
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i, ++n)
        mismatches += o.subdomain_at({static_cast<double>(i) * h.x, static_cast<double>(j) * h.y, static_cast<double>(k) * h.z}) !=
                      static_cast<Label>(liver.value(n));
  EXPECT_EQ(mismatches, 0);
}

struct NestedLabels {
  ImageGeometry geometry;
  Vec3 center;
  std::unique_ptr<AnalyticOracle> truth;
  std::unique_ptr<LabelOracle> oracle;
  NestedLabels() {
    geometry.size = {34, 30, 28};
    geometry.spacing_mm = {0.5, 0.6, 0.7};
    geometry.direction = rotation({1, 1, 0}, 0.3);
    geometry.origin_mm = {-3, 4, 1};
    center = geometry.index_to_world({16.5, 14.5, 13.5});
    truth = std::make_unique<AnalyticOracle>(make_nested_spheres(center, 3, 5.5, 8));
    oracle = std::make_unique<LabelOracle>(sample_labels(*truth, geometry), LabelOracleOptions{}, "nested");
  }
};

TEST(LabelOracle, CrossingsMatchFineSamplingAndLieNearTheInterfaces) {
  const NestedLabels s;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 18), len(0.3, 8);
  std::normal_distribution<double> dir(0, 1);
  int total = 0;
  for (int n = 0; n < 1500; ++n) {
    const Vec3 a{u(rng), u(rng), u(rng)};
    Vec3 d{dir(rng), dir(rng), dir(rng)};
    d = (len(rng) / norm(d)) * d;
    std::vector<Crossing> got;
    s.oracle->crossings(a, a + d, got);
    EXPECT_EQ(static_cast<int>(got.size()), sampled_changes(*s.oracle, a, a + d, 4000)) << to_string(a) << " + " << to_string(d);
    for (std::size_t i = 0; i < got.size(); ++i) {
      if (i) {
        EXPECT_GT(got[i].t, got[i - 1].t);
        EXPECT_EQ(got[i].before, got[i - 1].after);
      }
      // The interface between labels l and l+1 (or 3 and 0) is the sphere of radius r_l, to a voxel.
      const Label inner = std::min(got[i].before == 0 ? 4 : got[i].before, got[i].after == 0 ? 4 : got[i].after);
      const double r = inner == 1 ? 3 : inner == 2 ? 5.5 : 8;
      EXPECT_LT(std::abs(norm(s.oracle->grid_to_world(got[i].point) - s.center) - r), 0.75) << got[i].before << "->" << got[i].after;
      // Exactly on the boundary: the labels on either side differ.
      const Vec3 step = 1e-6 * d;
      EXPECT_NE(s.oracle->subdomain_at(got[i].point - step), s.oracle->subdomain_at(got[i].point + step));
    }
    total += static_cast<int>(got.size());
  }
  EXPECT_GT(total, 300);
}

TEST(LabelOracle, SeedsOnEveryInterface) {
  const NestedLabels s;
  const auto seeds = s.oracle->seeds();
  std::set<std::pair<Label, Label>> pairs;
  for (const SurfaceSeed& seed : seeds) pairs.insert({seed.inside, seed.outside});
  EXPECT_EQ(pairs, (std::set<std::pair<Label, Label>>{{2, 1}, {3, 2}, {3, 0}}));
}

TEST(LabelOracle, SeedsOnFiftyLabelledBalls) {
  ImageGeometry g;
  g.size = {48, 48, 48};
  const auto balls = test::random_balls({9, 3, 45});
  const LabelOracle o(test::ball_label_image(g, balls, false), {}, "balls");
  const auto seeds = o.seeds();
  for (std::size_t b = 0; b < balls.size(); ++b) {
    bool found = false;
    for (const SurfaceSeed& s : seeds) found |= s.inside == static_cast<Label>(b + 1);
    EXPECT_TRUE(found) << "no seed on ball " << b + 1;
  }
}

TEST(LabelOracle, OneVoxelInclusionGetsASeed) {
  ImageGeometry g;
  g.size = {9, 9, 9};
  Volume v(g, ScalarType::UInt8);
  auto& voxels = std::get<VoxelBuffer<std::uint8_t>>(v.storage());
  std::fill(voxels.begin(), voxels.end(), 2);
  voxels[static_cast<std::size_t>(v.linear_index(4, 5, 3))] = 7;  // one voxel of 7 inside a block of 2
  const LabelOracle o(v, {}, "dot");
  bool found = false;
  for (const SurfaceSeed& s : o.seeds()) found |= s.inside == 7 && s.outside == 2 && norm(s.point - Vec3{4, 5, 3}) < 1.0;
  EXPECT_TRUE(found);
}

TEST(LabelOracle, BadInput) {
  ImageGeometry g;
  g.size = {4, 4, 4};
  const auto expect = [](auto&& make, ErrorCode code, const std::string& fragment) {
    try {
      make();
      ADD_FAILURE() << "no error: " << fragment;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), code) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect([&] { LabelOracle(Volume(g, ScalarType::UInt8), {}, "seg.nrrd"); }, ErrorCode::BadData, "seg.nrrd: label map is empty");
  Volume one(g, ScalarType::UInt8);
  std::get<VoxelBuffer<std::uint8_t>>(one.storage())[5] = 3;
  expect([&] { LabelOracle(one, {{7}}, "seg.nrrd"); }, ErrorCode::InvalidArgument, "label 7 does not occur");
  expect([&] { LabelOracle(sample_field([](Vec3) { return 1.0; }, g), {}, "ct.nrrd"); }, ErrorCode::InvalidArgument, "not a label map");
}

struct InterfaceError {
  double bias = 0;       // mean signed radial error, mm (negative: inside the true sphere)
  double roughness = 0;  // standard deviation of the signed error about that mean, mm
};

// Radial errors of crossing points on the interfaces of nested spheres (radii 4, 7, 10 mm) sampled at 1 mm
// voxels, for random segments; also checks every crossing against fine sampling.
std::map<int, InterfaceError> interface_errors(const LabelOracle& oracle, Vec3 center) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(2, 22);
  std::normal_distribution<double> dir(0, 1);
  std::map<int, std::vector<double>> errors;
  for (int n = 0; n < 3000; ++n) {
    const Vec3 a{u(rng), u(rng), u(rng)};
    Vec3 d{dir(rng), dir(rng), dir(rng)};
    d = (6 / norm(d)) * d;
    std::vector<Crossing> got;
    oracle.crossings(a, a + d, got);
    EXPECT_EQ(static_cast<int>(got.size()), sampled_changes(oracle, a, a + d, 4000)) << to_string(a) << " + " << to_string(d);
    for (const Crossing& c : got) {
      const double r = norm(oracle.grid_to_world(c.point) - center);
      const int radius = std::abs(r - 4) < std::abs(r - 7) ? 4 : std::abs(r - 7) < std::abs(r - 10) ? 7 : 10;
      errors[radius].push_back(r - radius);
    }
  }
  std::map<int, InterfaceError> result;
  for (const auto& [radius, e] : errors) {
    EXPECT_GT(e.size(), 100u) << "few crossings on the sphere of radius " << radius;
    double sum = 0, squares = 0;
    for (double x : e) sum += x;
    const double mean = sum / static_cast<double>(e.size());
    for (double x : e) squares += (x - mean) * (x - mean);
    result[radius] = {mean, std::sqrt(squares / static_cast<double>(e.size()))};
  }
  return result;
}

// Measured: the unsmoothed arg-max of trilinear indicators already has a small mean error (0.14 mm at
// 1 mm voxels) but follows the voxel staircase (roughness 0.17 mm). Smoothing with sigma = 1 voxel makes
// the interfaces 2.5 times smoother and shifts curved interfaces inwards by about sigma^2 / R, the known
// shrinkage of Gaussian smoothing; that trade is what the option offers.
TEST(LabelOracle, SmoothingRemovesTheStaircaseAtTheCostOfCurvatureShrinkage) {
  ImageGeometry g;
  g.size = {24, 24, 24};
  const Vec3 center{11.7, 12.2, 11.9};
  const AnalyticOracle truth = make_nested_spheres(center, 4, 7, 10);
  const Volume labels = sample_labels(truth, g);
  const LabelOracle raw(labels, {}, "nested");
  LabelOracleOptions smooth;
  smooth.smooth_sigma_mm = 1.0;
  const LabelOracle smoothed(labels, smooth, "nested");
  const auto before = interface_errors(raw, center), after = interface_errors(smoothed, center);
  for (const int radius : {4, 7, 10}) {
    EXPECT_LT(after.at(radius).roughness, 0.5 * before.at(radius).roughness) << "R = " << radius;
    EXPECT_LT(std::abs(before.at(radius).bias), 0.1) << "R = " << radius;
    EXPECT_LT(after.at(radius).bias, 0.0) << "R = " << radius;
    EXPECT_GT(after.at(radius).bias, -1.5 * smooth.smooth_sigma_mm * smooth.smooth_sigma_mm / radius) << "R = " << radius;
  }
  EXPECT_EQ(smoothed.labels(), (std::vector<Label>{1, 2, 3}));
  // Away from the interfaces the smoothed labels are the voxel labels.
  for (double r : {2.0, 5.5, 8.5, 11.5}) {
    const Label expected = truth.subdomain_at(center + Vec3{r, 0, 0});
    EXPECT_EQ(smoothed.subdomain_at(center + Vec3{r, 0, 0}), expected) << "r = " << r;
  }
}

TEST(LabelOracle, SmoothingStoresLittleMoreThanOneVolumeFor116Labels) {
  ImageGeometry g;
  g.size = {96, 96, 96};
  std::vector<std::uint8_t> v(static_cast<std::size_t>(g.voxel_count()));
  // 116 blocks of 6^3 voxels on a grid, like the structures of a brain atlas.
  int label = 0;
  for (int bk = 0; bk < 5 && label < 116; ++bk)
    for (int bj = 0; bj < 5 && label < 116; ++bj)
      for (int bi = 0; bi < 5 && label < 116; ++bi) {
        ++label;
        for (int k = 0; k < 6; ++k)
          for (int j = 0; j < 6; ++j)
            for (int i = 0; i < 6; ++i)
              v[static_cast<std::size_t>((8 + bi * 17 + i) + 96 * ((8 + bj * 17 + j) + 96 * (8 + bk * 17 + k)))] = static_cast<std::uint8_t>(label);
      }
  LabelOracleOptions smooth;
  smooth.smooth_sigma_mm = 1.0;
  const LabelOracle o(Volume(g, std::move(v)), smooth, "atlas");
  ASSERT_EQ(o.labels().size(), 116u);
  const std::size_t nodes = 98 * 98 * 98;
  EXPECT_LT(o.stored_indicator_values(), 2 * nodes) << "a float volume per label would be " << 116 * nodes;
  // Every block keeps its label at its centre.
  EXPECT_EQ(o.subdomain_at({8 + 2.5, 8 + 2.5, 8 + 2.5}), 1);
  EXPECT_EQ(o.subdomain_at({8 + 17 + 2.5, 8 + 2.5, 8 + 2.5}), 2);
}

// The labels' volumes through the oracle's answers alone: exact lengths along lines parallel to x (from
// its crossings), 12^2 lines per voxel column at jittered positions (a regular grid of samples would not
// see an interface that a small offset moves between two of its planes).
std::map<Label, double> line_volumes(const Oracle& o, const ImageGeometry& g) {
  constexpr int kLines = 12;
  const Vec3 h = g.spacing_mm;
  const double line_mm2 = h.y * h.z / (kLines * kLines);
  std::mt19937 jitter(7);
  std::uniform_real_distribution<double> unit(0, 1);
  std::map<Label, double> volume;
  std::vector<Crossing> crossings;
  for (std::int64_t k = -1; k <= g.size[2]; ++k)
    for (std::int64_t j = -1; j <= g.size[1]; ++j)
      for (int b = 0; b < kLines; ++b)
        for (int a = 0; a < kLines; ++a) {
          const double y = (static_cast<double>(j) - 0.5 + (a + unit(jitter)) / kLines) * h.y, z = (static_cast<double>(k) - 0.5 + (b + unit(jitter)) / kLines) * h.z;
          const Vec3 from{-1.5 * h.x, y, z}, to{(static_cast<double>(g.size[0]) + 0.5) * h.x, y, z};
          crossings.clear();
          o.crossings(from, to, crossings);
          double t = 0;
          Label inside = o.subdomain_at(from);
          for (const Crossing& c : crossings) {
            if (inside != 0) volume[inside] += (c.t - t) * (to.x - from.x) * line_mm2;
            t = c.t;
            inside = c.after;
          }
        }
  return volume;
}

// A rod two voxels across, a slab two voxels thick it lies on, a ball beside them, and one lone voxel, in
// anisotropic voxels: the interpolant rounds the rod's and the slab's edges off (their volume falls short
// of their voxels'), and the offsets give it back without moving any voxel centre to another label.
TEST(LabelOracle, PreservedVolumesAreTheVoxelsVolumes) {
  ImageGeometry g;
  g.size = {28, 24, 20};
  g.spacing_mm = {0.8, 0.9, 1.2};
  const auto label_at = [](std::int64_t i, std::int64_t j, std::int64_t k) {
    if (i == 25 && j == 20 && k == 16) return 4;
    if (j >= 10 && j < 12 && k >= 8 && k < 10 && i >= 3 && i < 24) return 1;
    if (k >= 6 && k < 8 && i >= 3 && i < 24 && j >= 4 && j < 18) return 2;
    const double d = std::hypot(static_cast<double>(i) - 9, static_cast<double>(j) - 11, static_cast<double>(k) - 14);
    return d < 4.5 ? 3 : 0;
  };
  const Volume image = test::label_image(g, label_at);
  std::map<Label, double> voxels_mm3;
  for (std::int64_t k = 0; k < g.size[2]; ++k)
    for (std::int64_t j = 0; j < g.size[1]; ++j)
      for (std::int64_t i = 0; i < g.size[0]; ++i)
        if (const int l = label_at(i, j, k); l != 0) voxels_mm3[l] += 0.8 * 0.9 * 1.2;

  const LabelOracle plain(image, {}, "thin");
  EXPECT_TRUE(plain.volume_offsets().empty());
  const std::map<Label, double> before = line_volumes(plain, g);
  ASSERT_LT(before.at(1), 0.97 * voxels_mm3.at(1)) << "the rod keeps its volume without offsets: the test proves nothing";
  ASSERT_LT(before.at(2), 0.99 * voxels_mm3.at(2)) << "the slab keeps its volume without offsets: the test proves nothing";

  LabelOracleOptions options;
  options.preserve_volumes = true;
  const LabelOracle preserved(image, options, "thin");
  const std::map<Label, double> after = line_volumes(preserved, g);
  // The oracle's own volumes are estimates, 64 points in each cell a boundary crosses: within 1% for the
  // rod's 84 voxels (the larger labels of an atlas average over more cells).
  constexpr double kEstimate = 0.01;
  for (const Label l : {1, 2, 3}) {
    EXPECT_NEAR(after.at(l) / voxels_mm3.at(l), 1, kEstimate) << "label " << l;
    EXPECT_NEAR(preserved.volume_errors().at(l), after.at(l) / voxels_mm3.at(l) - 1, kEstimate) << "label " << l;
    EXPECT_LE(std::abs(preserved.volume_offsets().at(l)), kMaxVolumeOffset) << "label " << l;
  }
  EXPECT_GT(preserved.volume_offsets().at(1), 0);
  // The lone voxel cannot get its volume back within the bound: it keeps the bound and says how far off.
  EXPECT_EQ(preserved.volume_offsets().at(4), kMaxVolumeOffset);
  EXPECT_LT(preserved.volume_errors().at(4), -0.1);
  EXPECT_NEAR(preserved.volume_errors().at(4), after.at(4) / voxels_mm3.at(4) - 1, 0.02);
  // Every voxel centre keeps its voxel's label.
  for (std::int64_t k = 0; k < g.size[2]; ++k)
    for (std::int64_t j = 0; j < g.size[1]; ++j)
      for (std::int64_t i = 0; i < g.size[0]; ++i)
        ASSERT_EQ(preserved.subdomain_at({i * 0.8, j * 0.9, k * 1.2}), label_at(i, j, k)) << i << " " << j << " " << k;
  // The census measures the volumes the offsets give.
  const std::map<Label, double> census = preserved.component_census([](Label, std::size_t) { return false; }, 4).volume_mm3;
  for (const Label l : {1, 2, 3}) EXPECT_NEAR(census.at(l) / after.at(l), 1, kEstimate) << "label " << l;
  EXPECT_NEAR(census.at(4) / after.at(4), 1, 2 * kEstimate) << "the lone voxel, 8 cells";

  // Smoothing shrinks the thin labels more; the offsets, on the smoothed indicators, give it back too.
  LabelOracleOptions smooth;
  smooth.smooth_sigma_mm = 0.6;
  const std::map<Label, double> smoothed = line_volumes(LabelOracle(image, smooth, "thin"), g);
  ASSERT_LT(smoothed.at(1), 0.95 * voxels_mm3.at(1)) << "smoothing keeps the rod's volume: the test proves nothing";
  smooth.preserve_volumes = true;
  const LabelOracle smoothed_preserved(image, smooth, "thin");
  const std::map<Label, double> restored = line_volumes(smoothed_preserved, g);
  for (const Label l : {2, 3}) EXPECT_NEAR(restored.at(l) / voxels_mm3.at(l), 1, kEstimate) << "smoothed, label " << l;
  for (const Label l : {1, 2, 3})
    EXPECT_NEAR(smoothed_preserved.volume_errors().at(l), restored.at(l) / voxels_mm3.at(l) - 1, kEstimate) << "smoothed, label " << l;
  // The rod, 2 voxels across under a 0.6 mm blur, needs more than the bound: it gets the bound, part of its
  // volume back, and the error left is reported.
  EXPECT_EQ(smoothed_preserved.volume_offsets().at(1), kMaxVolumeOffset);
  EXPECT_GT(restored.at(1), smoothed.at(1) + 0.02 * voxels_mm3.at(1));
}

TEST(LabelOracle, NegativeSmoothingIsRefused) {
  ImageGeometry g;
  g.size = {4, 4, 4};
  Volume one(g, ScalarType::UInt8);
  std::get<VoxelBuffer<std::uint8_t>>(one.storage())[5] = 3;
  LabelOracleOptions options;
  options.smooth_sigma_mm = -1;
  EXPECT_THROW(LabelOracle(one, options, "seg.nrrd"), Error);
}

}  // namespace
}  // namespace volmesh
