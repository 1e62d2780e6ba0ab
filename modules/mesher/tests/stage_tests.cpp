// The mesher's stages on their own, through its private headers: the criteria as pure functions, the
// initial sample, the complex's insert, and the manifold repair on a hand-made pinch.
#include <gtest/gtest.h>

#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <set>
#include <tuple>

#include "../../oracle/tests/random_balls.hpp"
#include "complex.hpp"
#include "criteria_eval.hpp"
#include "initial_sample.hpp"
#include "levels.hpp"
#include "sanitizers.hpp"
#include "volmesh/mesher/manifold.hpp"
#include "volmesh/mesh/check.hpp"
#include "volmesh/mesh/quality.hpp"
#include "volmesh/oracle/analytic.hpp"
#include "volmesh/oracle/label_oracle.hpp"

namespace volmesh::mesher {
namespace {

// An equilateral triangle of circumradius 1 in the plane z = 0, centred at the origin.
std::array<Vec3, 3> equilateral() {
  return {Vec3{1, 0, 0}, Vec3{-0.5, std::sqrt(3.0) / 2, 0}, Vec3{-0.5, -std::sqrt(3.0) / 2, 0}};
}

RefineCriteria no_bounds() {
  RefineCriteria c;
  c.facet_angle_deg = 0;
  c.radius_edge = 0;
  return c;
}

TEST(JudgeFacet, RuleR1WhenAVertexIsOffTheSurfaceUnlessUnderTheMinimumSize) {
  const FacetBall ball{{0, 0, 0}, 1, 0, 1};
  RefineCriteria c = no_bounds();
  FacetVerdict v = judge_facet(c, ball, equilateral(), false, MinSize::Respect);
  EXPECT_EQ(v.rule, FacetRule::R1);
  EXPECT_EQ(v.excess, 1);  // the radius: larger balls first
  EXPECT_EQ(judge_facet(c, ball, equilateral(), true, MinSize::Respect).rule, FacetRule::None);
  c.min_size_mm = 2;
  EXPECT_EQ(judge_facet(c, ball, equilateral(), false, MinSize::Respect).rule, FacetRule::None);
  EXPECT_EQ(judge_facet(c, ball, equilateral(), false, MinSize::Ignore).rule, FacetRule::R1);
}

TEST(JudgeFacet, RuleR2BySizeDistanceAndAngle) {
  RefineCriteria c = no_bounds();
  const FacetBall on_facet{{0, 0, 0}, 1, 0, 1};
  c.facet_size_mm = 1.25;
  EXPECT_EQ(judge_facet(c, on_facet, equilateral(), true, MinSize::Respect).rule, FacetRule::None);
  c.facet_size_mm = 0.8;
  FacetVerdict v = judge_facet(c, on_facet, equilateral(), true, MinSize::Respect);
  EXPECT_EQ(v.rule, FacetRule::R2);
  EXPECT_NEAR(v.excess, 1 / 0.8 - 1, 1e-12);
  // A per-label size applies to the facets of that label; a field everywhere.
  c.facet_size_mm = 0;
  c.facet_size_per_label[1] = 0.5;
  EXPECT_NEAR(judge_facet(c, on_facet, equilateral(), true, MinSize::Respect).excess, 1, 1e-12);
  c.facet_size_per_label = {{7, 0.5}};
  EXPECT_EQ(judge_facet(c, on_facet, equilateral(), true, MinSize::Respect).rule, FacetRule::None);
  c.facet_size_field = [](Vec3) { return 0.25; };
  EXPECT_NEAR(judge_facet(c, on_facet, equilateral(), true, MinSize::Respect).excess, 3, 1e-12);
  // Distance: the ball's centre 0.3 off the facet's circumcentre.
  c = no_bounds();
  c.facet_distance_mm = 0.2;
  const FacetBall off_facet{{0, 0, 0.3}, std::sqrt(1.09), 0, 1};
  EXPECT_NEAR(judge_facet(c, off_facet, equilateral(), true, MinSize::Respect).excess, 0.5, 1e-12);
  c.facet_distance_mm = 0.4;
  EXPECT_EQ(judge_facet(c, off_facet, equilateral(), true, MinSize::Respect).rule, FacetRule::None);
  // Angle: an isosceles triangle with a 10 degree apex.
  c = no_bounds();
  c.facet_angle_deg = 30;
  const double half = 5 * kPi / 180;
  const std::array<Vec3, 3> thin = {Vec3{0, 0, 0}, Vec3{std::cos(half), std::sin(half), 0}, Vec3{std::cos(half), -std::sin(half), 0}};
  v = judge_facet(c, on_facet, thin, true, MinSize::Respect);
  EXPECT_EQ(v.rule, FacetRule::R2);
  EXPECT_NEAR(v.excess, 2, 1e-9);
}

// A facet with a tiny angle once got a priority above 1e9, the code R1 was encoded with, and was counted
// as an R1 insertion.
TEST(JudgeFacet, ATinyAngleIsRuleR2NotR1) {
  RefineCriteria c = no_bounds();
  c.facet_angle_deg = 30;
  const std::array<Vec3, 3> needle = {Vec3{0, 0, 0}, Vec3{1, 1e-12, 0}, Vec3{1, -1e-12, 0}};
  const FacetVerdict v = judge_facet(c, {{0.5, 0, 0}, 0.5, 0, 1}, needle, true, MinSize::Respect);
  EXPECT_EQ(v.rule, FacetRule::R2);
  EXPECT_GT(v.excess, 1e9);
}

// The regular tetrahedron of edge 1 (circumradius sqrt(3/8)), and a sliver: four points alternately
// 0.03 above and below their circumsphere's equator.
std::array<Vec3, 4> regular() {
  return {Vec3{1, 1, 1}, Vec3{1, -1, -1}, Vec3{-1, 1, -1}, Vec3{-1, -1, 1}};
}
std::array<Vec3, 4> sliver() { return {Vec3{1, 0, 0.03}, Vec3{0, 1, -0.03}, Vec3{-1, 0, 0.03}, Vec3{0, -1, -0.03}}; }

TEST(JudgeCell, RuleR3BySizeAndRadiusEdgeInsideTheDomainOnly) {
  const std::array<Vec3, 4> p = regular();  // edge 2 sqrt(2), circumradius sqrt(3)
  RefineCriteria c = no_bounds();
  c.cell_size_mm = 1;
  CellVerdict v = judge_cell(c, 1, {0, 0, 0}, p, false, MinSize::Respect);
  EXPECT_EQ(v.rule, CellRule::R3);
  EXPECT_NEAR(v.excess, std::sqrt(3.0) - 1, 1e-12);
  EXPECT_EQ(judge_cell(c, 0, {0, 0, 0}, p, false, MinSize::Respect).rule, CellRule::None) << "outside D|O(P)";
  c.cell_size_per_label[2] = 4;  // another label's size does not apply
  EXPECT_EQ(judge_cell(c, 1, {0, 0, 0}, p, false, MinSize::Respect).rule, CellRule::R3);
  c.min_size_mm = 2;
  EXPECT_EQ(judge_cell(c, 1, {0, 0, 0}, p, false, MinSize::Respect).rule, CellRule::None);
  EXPECT_EQ(judge_cell(c, 1, {0, 0, 0}, p, false, MinSize::Ignore).rule, CellRule::R3);
  // Radius-edge: the regular tet has sqrt(3) / (2 sqrt(2)) = 0.61.
  c = no_bounds();
  c.radius_edge = 0.6;
  EXPECT_EQ(judge_cell(c, 1, {0, 0, 0}, p, false, MinSize::Respect).rule, CellRule::R3);
  c.radius_edge = 0.62;
  EXPECT_EQ(judge_cell(c, 1, {0, 0, 0}, p, false, MinSize::Respect).rule, CellRule::None);
}

TEST(JudgeCell, BoundarySliversOnlyWithFourSurfaceVerticesAndAfterR3) {
  const std::array<Vec3, 4> s = sliver();
  ASSERT_LT(tet_quality(s[0], s[1], s[2], s[3]).min_dihedral_deg, 10);
  RefineCriteria c = no_bounds();
  c.boundary_sliver_angle_deg = 10;
  const Vec3 center{0, 0, 0};
  EXPECT_EQ(judge_cell(c, 1, center, s, true, MinSize::Respect).rule, CellRule::BoundarySliver);
  EXPECT_EQ(judge_cell(c, 1, center, s, false, MinSize::Respect).rule, CellRule::None) << "an inner vertex: pumping's job";
  c.boundary_sliver_angle_deg = 0;
  EXPECT_EQ(judge_cell(c, 1, center, s, true, MinSize::Respect).rule, CellRule::None) << "the rule is off";
  c.boundary_sliver_angle_deg = 10;
  c.cell_size_mm = 0.5;
  EXPECT_EQ(judge_cell(c, 1, center, s, true, MinSize::Respect).rule, CellRule::R3) << "R3 comes first";
}

// The paper's P_i must meet every component of the boundary: here 50 small balls of a label map, with a
// lattice far too coarse to hit them all (facet size 10 mm: lattice steps of an eighth of the box, 6 to 7
// mm), so only the oracle's seeds can.
TEST(InitialSample, MeetsEveryBoundaryComponent) {
  ImageGeometry g;
  g.size = {56, 56, 56};
  const auto balls = test::random_balls({17, 6, 50, 2, 3.5, 3});
  const LabelOracle oracle(test::ball_label_image(g, balls, false), {}, "balls");
  RefineCriteria c;
  c.facet_size_mm = 10;
  const std::vector<Vec3> sample = initial_sample(oracle, c);
  for (std::size_t b = 0; b < balls.size(); ++b) {
    bool met = false;
    for (const Vec3& p : sample) met |= std::abs(norm(p - balls[b].first) - balls[b].second) < 1;
    EXPECT_TRUE(met) << "ball " << b << " (radius " << balls[b].second << ") has no sample point";
  }
  // Sparse: no two points closer than a third of the lattice step, here an eighth of the box's longest side.
  const Box3 box = oracle.bounding_box();
  const double step = std::max({box.hi.x - box.lo.x, box.hi.y - box.lo.y, box.hi.z - box.lo.z}) / 8;
  ASSERT_LT(step, 4 * c.facet_size_mm);
  for (std::size_t i = 0; i < sample.size(); ++i)
    for (std::size_t j = i + 1; j < sample.size(); ++j) EXPECT_GE(norm(sample[i] - sample[j]), step / 3 - 1e-9);
}

// Pumping breaks ties between cells by comparing handles, and CGAL's vertex removal keeps maps keyed by
// them: both must follow the order of creation, not of addresses, or the mesh follows the heap layout.
TEST(Triangulation, HandlesCompareInTheOrderTheyWereCreatedWhateverTheHeap) {
  if (::test_support::kAddressSanitizer) GTEST_SKIP() << "AddressSanitizer's allocator ignores mallopt: no heap layout to set up";
  // Blocks of more than 4 KiB then come from mmap, which hands out addresses downwards, smaller ones from
  // the heap, upwards: CGAL's growing blocks are no longer in address order.
  ASSERT_EQ(mallopt(M_MMAP_THRESHOLD, 4096), 1);
  Rt rt;
  std::vector<Vertex> inserted;
  std::uint32_t state = 12345;
  const auto next = [&] {
    state = state * 1664525u + 1013904223u;  // a fixed sequence, the same on every platform
    return static_cast<double>(state >> 8) / static_cast<double>(1u << 24);
  };
  for (int i = 0; i < 3000; ++i) inserted.push_back(rt.insert(WeightedPoint(Point(next(), next(), next()), 0)));
  ASSERT_EQ(mallopt(M_MMAP_THRESHOLD, 128 * 1024), 1);
  EXPECT_TRUE(std::is_sorted(inserted.begin(), inserted.end()));
  std::vector<Cell> cells;
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c) cells.push_back(c);
  std::sort(cells.begin(), cells.end());
  std::vector<std::size_t> stamps;
  for (const Cell& c : cells) stamps.push_back(c->time_stamp());
  EXPECT_TRUE(std::is_sorted(stamps.begin(), stamps.end()));
}

// The complex's own insert: a point within the coincidence distance of a vertex is that vertex (the
// tanglecube once got flat tets from surface ball centres 1e-14 mm from a vertex).
// Five sample points inside a sphere of radius 5 and the far corners, every cell born.
void build_five_point_complex(Complex& complex, Scratch& scratch) {
  complex.insert_far_corners();
  for (const Vec3& p : {Vec3{0, 0, 0}, Vec3{2, 0, 0}, Vec3{0, 2, 0}, Vec3{0, 0, 2}, Vec3{1, 1, 1}}) complex.insert_sample(p, true, scratch);
  for (auto c = complex.triangulation().all_cells_begin(); c != complex.triangulation().all_cells_end(); ++c) complex.born(c);
}

TEST(Complex, ANearDuplicatePointIsNotInserted) {
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 5);
  Complex complex(sphere, 1e-3);
  Scratch scratch;
  build_five_point_complex(complex, scratch);
  const std::size_t before = complex.triangulation().number_of_vertices();
  EXPECT_FALSE(complex.insert({2, 0, 0}, true, scratch.hint, scratch)) << "an exact duplicate";
  EXPECT_FALSE(complex.insert({2 + 4e-4, 3e-4, 0}, true, scratch.hint, scratch)) << "5e-4 mm from a vertex";
  EXPECT_EQ(complex.triangulation().number_of_vertices(), before);
  ASSERT_TRUE(complex.insert({2 + 2e-3, 0, 0}, true, scratch.hint, scratch)) << "2e-3 mm from a vertex";
  EXPECT_EQ(complex.triangulation().number_of_vertices(), before + 1);
  EXPECT_FALSE(scratch.new_cells.empty());
  for (const Cell& c : scratch.new_cells) EXPECT_GE(c->info().id, scratch.first_new_id);
  EXPECT_EQ(complex.problem(), "");
}

// The refinement queue pops its live entries in the exact order (rank, then priority, then the older cell,
// then the smaller facet), with pushes and pops interleaved as the refiner makes them, priorities spread
// over many binades and tied, and entries of removed cells mixed in (skipped, as the levels' take() does).
TEST(BadQueue, PopsLiveEntriesInExactOrderAcrossBucketsAndTies) {
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 5);
  Complex complex(sphere, 1e-3);
  Scratch scratch;
  build_five_point_complex(complex, scratch);
  Rt& rt = complex.triangulation();
  std::vector<std::uint64_t> before;
  for (auto c = rt.all_cells_begin(); c != rt.all_cells_end(); ++c) before.push_back(c->info().id);
  ASSERT_TRUE(complex.insert({0.5, 0.4, 0.3}, true, scratch.hint, scratch));
  std::vector<std::uint64_t> dead;
  for (const std::uint64_t id : before)
    if (!complex.current(id)) dead.push_back(id);
  ASSERT_FALSE(dead.empty());
  const Cell cell = rt.finite_cells_begin();

  const auto key = [](const QueueEntry& e) { return std::make_tuple(-e.rank, -e.priority, e.id, e.facet); };
  const auto first = [&](const QueueEntry& a, const QueueEntry& b) { return key(a) < key(b); };
  std::set<QueueEntry, decltype(first)> model(first);
  BadQueue queue(complex);
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> exponent(-40, 40), unit(0, 1);
  std::vector<double> seen_priorities;
  std::uint64_t next_id = 1000;
  std::size_t popped_live = 0;
  for (int round = 0; round < 400; ++round) {
    const int pushes = static_cast<int>(random() % 200), pops = static_cast<int>(random() % 200);
    for (int k = 0; k < pushes; ++k) {
      QueueEntry e{static_cast<int>(random() % 3), 0, 0, cell, static_cast<int>(random() % 5) - 1};
      // A tie with an earlier priority one time in four; beyond the clamped binades sometimes.
      e.priority = !seen_priorities.empty() && unit(random) < 0.25 ? seen_priorities[random() % seen_priorities.size()] : std::pow(2.0, exponent(random));
      seen_priorities.push_back(e.priority);
      const bool removed = unit(random) < 0.2;
      e.id = removed ? dead[random() % dead.size()] : next_id++;
      queue.push(e);
      if (!removed) model.insert(e);
    }
    for (int k = 0; k < pops; ++k) {
      const std::optional<QueueEntry> e = queue.pop();
      if (!e) {
        ASSERT_TRUE(model.empty());
        break;
      }
      if (!complex.current(e->id)) continue;
      ASSERT_FALSE(model.empty());
      const QueueEntry expected = *model.begin();
      ASSERT_EQ(key(*e), key(expected)) << "pop " << popped_live;
      model.erase(model.begin());
      ++popped_live;
    }
  }
  while (const std::optional<QueueEntry> e = queue.pop()) {
    if (!complex.current(e->id)) continue;
    ASSERT_FALSE(model.empty());
    ASSERT_EQ(key(*e), key(*model.begin()));
    model.erase(model.begin());
    ++popped_live;
  }
  EXPECT_TRUE(model.empty());
  EXPECT_TRUE(queue.empty());
  EXPECT_GT(popped_live, 20000u);
}

// A double cone x^2 + y^2 < z^2 (inside a ball of radius 3), sampled on its surface with its apex: the
// label's surface is pinched at the apex, where the two nappes touch.
AnalyticOracle double_cone() {
  return AnalyticOracle({{[](Vec3 p) { return p.x * p.x + p.y * p.y - p.z * p.z; }, 2}, {[](Vec3 p) { return dot(p, p) - 9; }, 2}},
                        [](const std::vector<bool>& in) { return in[0] && in[1] ? 1 : 0; }, {{-3, -3, -3}, {3, 3, 3}}, {1});
}

// The complex of the cone's sample points, with every facet's surface ball, as the refiner leaves it.
void build_cone_complex(Complex& complex, Scratch& scratch) {
  complex.insert_far_corners();
  complex.insert_sample({0, 0, 0}, true, scratch);
  for (const double z : {-2.0, -1.0, 1.0, 2.0})
    for (int k = 0; k < 6; ++k) {
      const double a = k * kPi / 3 + (z > 0 ? 0 : kPi / 6);
      complex.insert_sample({std::abs(z) * std::cos(a), std::abs(z) * std::sin(a), z}, true, scratch);
    }
  for (int k = 0; k < 6; ++k) complex.insert_sample({1.5 * std::cos(k * kPi / 3), 1.5 * std::sin(k * kPi / 3), 0}, false, scratch);
  Rt& rt = complex.triangulation();
  for (auto c = rt.all_cells_begin(); c != rt.all_cells_end(); ++c) complex.born(c);
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c)
    for (int i = 0; i < 4; ++i) complex.compute_facet_ball(c, i, scratch);
}

TEST(ManifoldRepair, InsertsSurfaceBallCentresAtAHandMadePinch) {
  const AnalyticOracle cone = double_cone();
  Complex complex(cone, 1e-6);
  Scratch scratch;
  build_cone_complex(complex, scratch);
  const MeshCheck before = check_mesh(complex.to_mesh());
  ASSERT_GT(before.pinched_vertices + before.nonmanifold_edges, 0) << "the hand-made complex is not pinched";
  ThreadTeam team(2);
  RefineCriteria criteria;
  criteria.facet_size_mm = 1;
  const std::vector<Vec3> points = manifold_repair_points(complex, criteria, team);
  EXPECT_FALSE(points.empty());
  bool near_apex = false;
  for (const Vec3& p : points) {
    // A surface ball's centre: on the cone or on the ball that caps it; one of them near the pinched apex
    // (the coarse sample is pinched along the cap too).
    const double on_cone = std::abs(p.x * p.x + p.y * p.y - p.z * p.z), on_cap = std::abs(dot(p, p) - 9);
    EXPECT_LT(std::min(on_cone, on_cap), 1e-9) << to_string(p);
    near_apex |= norm(p) < 1.5;
  }
  EXPECT_TRUE(near_apex);
  // Each point once, in a fixed order.
  for (std::size_t k = 1; k < points.size(); ++k)
    EXPECT_TRUE(std::make_tuple(points[k - 1].x, points[k - 1].y, points[k - 1].z) < std::make_tuple(points[k].x, points[k].y, points[k].z));
  // With a minimum size, the apex is probed: the cone itself is pinched there, at any scale, so no point
  // is inserted near it (the manifold fix decides it); the coarse cap is still refined.
  criteria.min_size_mm = 0.05;
  const std::vector<Vec3> probed = manifold_repair_points(complex, criteria, team);
  EXPECT_FALSE(probed.empty());
  for (const Vec3& p : probed) EXPECT_GT(norm(p), 1.5) << to_string(p);
  // Balls under the minimum size are left alone: nothing to insert then.
  criteria.min_size_mm = 100;
  EXPECT_TRUE(manifold_repair_points(complex, criteria, team).empty());
}

TEST(ManifoldRepair, LeavesAManifoldSurfaceAlone) {
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 2);
  Complex complex(sphere, 1e-6);
  Scratch scratch;
  complex.insert_far_corners();
  for (int k = 0; k < 40; ++k) {  // a Fibonacci sphere of radius 2 and its centre
    const double z = 1 - (k + 0.5) / 20, r = std::sqrt(1 - z * z), a = k * kPi * (3 - std::sqrt(5.0));
    complex.insert_sample({2 * r * std::cos(a), 2 * r * std::sin(a), 2 * z}, true, scratch);
  }
  complex.insert_sample({0, 0, 0}, false, scratch);
  Rt& rt = complex.triangulation();
  for (auto c = rt.all_cells_begin(); c != rt.all_cells_end(); ++c) complex.born(c);
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c)
    for (int i = 0; i < 4; ++i) complex.compute_facet_ball(c, i, scratch);
  const MeshCheck check = check_mesh(complex.to_mesh());
  ASSERT_EQ(check.pinched_vertices + check.nonmanifold_edges, 0);
  ThreadTeam team(2);
  RefineCriteria criteria;
  criteria.facet_size_mm = 1;
  EXPECT_TRUE(manifold_repair_points(complex, criteria, team).empty());
}

}  // namespace
}  // namespace volmesh::mesher

namespace volmesh::mesher {
namespace {

// The manifold fix on the hand-made pinch: the double cone's two nappes touch at the apex, and no point can
// be inserted there (a true pinch), so the fix relabels tets until the surface is a 2-manifold.
TEST(ManifoldFix, UnpinchesTheHandMadeDoubleCone) {
  const AnalyticOracle cone = double_cone();
  auto complex = std::make_unique<Complex>(cone, 1e-6);
  Scratch scratch;
  build_cone_complex(*complex, scratch);
  MeshComplex handle(std::move(complex));
  const MeshCheck before = check_mesh(handle.to_mesh());
  ASSERT_GT(before.pinched_vertices + before.nonmanifold_edges, 0);
  const ManifoldFixResult fix = fix_manifold(handle);
  EXPECT_GT(fix.tets_relabelled, 0);
  EXPECT_EQ(fix.nonmanifold_edges_left + fix.pinched_vertices_left, 0);
  const MeshCheck after = check_mesh(handle.to_mesh());
  EXPECT_EQ(after.pinched_vertices + after.nonmanifold_edges, 0) << (after.findings.empty() ? "" : after.findings.front());
  EXPECT_TRUE(handle.is_valid());
}

}  // namespace
}  // namespace volmesh::mesher
