#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "../../oracle/tests/random_balls.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/mesh/check.hpp"
#include "volmesh/mesh/quality.hpp"
#include "volmesh/mesher/manifold.hpp"
#include "volmesh/mesher/pump.hpp"
#include "volmesh/mesher/refine.hpp"
#include "volmesh/oracle/analytic.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/oracle/grey_oracle.hpp"
#include "volmesh/oracle/label_oracle.hpp"
#include <optional>
#include <random>

namespace volmesh {
namespace {

// A run as the pipeline makes it: refine, pump if asked, read the mesh off the complex.
struct Meshed {
  TetMesh mesh;
  RefineStats stats;
  std::optional<PumpResult> pump;
};
Meshed mesh_with(const Oracle& oracle, const RefineCriteria& c, const std::optional<PumpCriteria>& pc = std::nullopt, Reporter& reporter = null_reporter(),
                 int threads = 1) {
  Refinement refined = refine(oracle, c, reporter, threads);
  Meshed r{{}, refined.stats, std::nullopt};
  if (pc) r.pump = pump(refined.complex, *pc, reporter, {}, threads);
  r.mesh = refined.complex.to_mesh();
  return r;
}

// Pumping alone on the Delaunay triangulation of given points.
Meshed pump_points(const Oracle& oracle, const std::vector<Vec3>& points, const PumpCriteria& pc, Reporter& reporter = null_reporter()) {
  MeshComplex complex = triangulate(oracle, points);
  Meshed r;
  r.pump = pump(complex, pc, reporter);
  r.mesh = complex.to_mesh();
  return r;
}

RefineCriteria criteria(double size_mm) {
  RefineCriteria c;
  c.facet_angle_deg = 25;
  c.facet_size_mm = size_mm;
  c.facet_distance_mm = size_mm / 4;
  c.cell_size_mm = size_mm;
  c.radius_edge = 2;
  return c;
}

double circumradius(Vec3 a, Vec3 b, Vec3 c) {
  const double A = norm(b - c), B = norm(c - a), C = norm(a - b);
  return A * B * C / (2 * norm(cross(b - a, c - a)));
}

// What every output must satisfy: valid, criteria met on termination.
void expect_valid_and_within_criteria(const Meshed& r, const RefineCriteria& c) {
  const MeshCheck check = check_mesh(r.mesh);
  EXPECT_TRUE(check.ok()) << (check.findings.empty() ? "" : check.findings.front());
  EXPECT_FALSE(r.stats.hit_max_vertices);
  for (const Tet& t : r.mesh.tets) {
    const TetQuality q = tet_quality(r.mesh.points[t.v[0]], r.mesh.points[t.v[1]], r.mesh.points[t.v[2]], r.mesh.points[t.v[3]]);
    EXPECT_LE(q.radius_edge, c.radius_edge * (1 + 1e-9));
  }
  // A boundary triangle's circumradius is at most its surface Delaunay ball's radius.
  for (const Face& f : r.mesh.faces)
    EXPECT_LE(circumradius(r.mesh.points[f.v[0]], r.mesh.points[f.v[1]], r.mesh.points[f.v[2]]), c.facet_size_mm * (1 + 1e-9));
}

TEST(Refine, SphereIsAClosedManifoldOfEulerCharacteristicTwo) {
  const Vec3 center{1, 2, 3};
  const AnalyticOracle sphere = make_sphere(center, 10);
  const RefineCriteria c = criteria(2.5);
  const Meshed r = mesh_with(sphere, c);
  expect_valid_and_within_criteria(r, c);
  const MeshCheck check = check_mesh(r.mesh);
  ASSERT_EQ(check.labels.size(), 1u);
  EXPECT_EQ(check.labels.at(1).euler_characteristic, 2);
  EXPECT_EQ(check.labels.at(1).components, 1);
  EXPECT_NEAR(check.labels.at(1).volume_mm3, 4.0 / 3 * kPi * 1000, 0.05 * 4.0 / 3 * kPi * 1000);
  for (const Face& f : r.mesh.faces)
    for (VertexId v : f.v) EXPECT_NEAR(norm(r.mesh.points[v] - center), 10, 1e-6) << "boundary vertex off the surface";
}

TEST(Refine, TorusHasEulerCharacteristicZero) {
  const AnalyticOracle torus = make_torus({0, 0, 0}, 6, 2.5);
  const RefineCriteria c = criteria(1.2);
  const Meshed r = mesh_with(torus, c);
  expect_valid_and_within_criteria(r, c);
  EXPECT_EQ(check_mesh(r.mesh).labels.at(1).euler_characteristic, 0);
}

TEST(Refine, TwoDisjointSpheresAreBothMeshed) {
  const AnalyticOracle two = make_two_spheres({-6, 0, 0}, 4, {6, 0, 0}, 3);
  const RefineCriteria c = criteria(1.5);
  const Meshed r = mesh_with(two, c);
  expect_valid_and_within_criteria(r, c);
  const MeshCheck check = check_mesh(r.mesh);
  EXPECT_EQ(check.labels.at(1).components, 2);
  EXPECT_EQ(check.labels.at(1).surface_components, 2);
  EXPECT_EQ(check.labels.at(1).euler_characteristic, 4);
}

TEST(Refine, NestedSpheresGiveThreeLabelledShells) {
  const AnalyticOracle nested = make_nested_spheres({0, 0, 0}, 4, 7, 10);
  // Fine settings: an inscribed polyhedron loses about area x distance / 2 of volume.
  RefineCriteria c = criteria(1.0);
  c.facet_distance_mm = 0.02;
  const Meshed r = mesh_with(nested, c);
  expect_valid_and_within_criteria(r, c);
  const MeshCheck check = check_mesh(r.mesh);
  ASSERT_EQ(check.labels.size(), 3u);
  const double radii[4] = {0, 4, 7, 10};
  for (int l = 1; l <= 3; ++l) {
    const double exact = 4.0 / 3 * kPi * (std::pow(radii[l], 3) - std::pow(radii[l - 1], 3));
    EXPECT_NEAR(check.labels.at(l).volume_mm3, exact, 0.01 * exact) << "label " << l;
    EXPECT_EQ(check.labels.at(l).components, 1) << "label " << l;
  }
  EXPECT_EQ(check.labels.at(1).euler_characteristic, 2);  // a ball
  EXPECT_EQ(check.labels.at(2).euler_characteristic, 4);  // a shell: two spheres
  EXPECT_EQ(check.labels.at(3).euler_characteristic, 4);
}

TEST(Refine, SampledSphereImageThroughTheGreyOracle) {
  ImageGeometry g;
  g.size = {28, 28, 28};
  g.spacing_mm = {1, 1, 1.2};
  g.direction = rotation({1, 0, 1}, 0.5);
  g.origin_mm = {-5, 3, 8};
  const Vec3 center = g.index_to_world({13.5, 13.5, 11.5});
  const Volume image = sample_field([&](Vec3 p) { return 10 - norm(p - center); }, g);
  GreyOracleOptions options;
  options.iso = 0;
  const GreyLevelOracle oracle(image, options, "sphere");
  const RefineCriteria c = criteria(2);
  const Meshed r = mesh_with(oracle, c);
  expect_valid_and_within_criteria(r, c);
  EXPECT_EQ(check_mesh(r.mesh).labels.at(1).euler_characteristic, 2);
  // The output is in world coordinates: boundary vertices on the sphere, to interpolation error.
  for (const Face& f : r.mesh.faces)
    for (VertexId v : f.v) EXPECT_NEAR(norm(r.mesh.points[v] - center), 10, 0.05);
}

TEST(Refine, IsDeterministic) {
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 5);
  const Meshed a = mesh_with(sphere, criteria(1.5)), b = mesh_with(sphere, criteria(1.5));
  ASSERT_EQ(a.mesh.points.size(), b.mesh.points.size());
  ASSERT_EQ(a.mesh.tets.size(), b.mesh.tets.size());
  for (std::size_t i = 0; i < a.mesh.points.size(); ++i) ASSERT_EQ(a.mesh.points[i], b.mesh.points[i]);
  for (std::size_t i = 0; i < a.mesh.tets.size(); ++i) ASSERT_EQ(a.mesh.tets[i].v, b.mesh.tets[i].v);
}

TEST(Refine, MaxVerticesStopsAndIsReported) {
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 5);
  RefineCriteria c = criteria(0.3);
  c.max_vertices = 500;
  const Meshed r = mesh_with(sphere, c);
  EXPECT_TRUE(r.stats.hit_max_vertices);
  EXPECT_LE(r.stats.vertices, 500);
}

// Each refusal names the field at fault, so that every front end can name it its own way.
TEST(Refine, BadCriteriaAreRefusedNamingTheField) {
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 5);
  const auto refused = [&](const RefineCriteria& c) {
    try {
      refine(sphere, c);
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
      return e.parameter();
    }
    return std::string("accepted");
  };
  RefineCriteria c = criteria(1);
  c.facet_angle_deg = 40;
  EXPECT_EQ(refused(c), "facet_angle_deg");
  c = criteria(1);
  c.cell_size_mm = -1;
  EXPECT_EQ(refused(c), "cell_size_mm");
  c = criteria(1);
  c.radius_edge = 0.5;
  EXPECT_EQ(refused(c), "radius_edge");
  c = criteria(1);
  c.boundary_sliver_angle_deg = 80;
  EXPECT_EQ(refused(c), "boundary_sliver_angle_deg");
  c = criteria(1);
  c.cell_size_per_label[3] = std::nan("");
  EXPECT_EQ(refused(c), "cell_size_per_label");
  EXPECT_EQ(refused(RefineCriteria{}), "facet_size_mm");  // nothing bounds the surface sampling
}

TEST(Refine, TanglecubeHasGenusFive) {
  const AnalyticOracle cube = make_tanglecube(10);  // 10 mm per unit: the shape spans about 44 mm
  const RefineCriteria c = criteria(2.5);
  const Meshed r = mesh_with(cube, c);
  expect_valid_and_within_criteria(r, c);
  const MeshCheck check = check_mesh(r.mesh);
  EXPECT_EQ(check.labels.at(1).euler_characteristic, -8);  // 2 - 2g with g = 5
  EXPECT_EQ(check.labels.at(1).components, 1);
}

TEST(Refine, ReflectingImageDirectionStillGivesPositiveTets) {
  ImageGeometry g;
  g.size = {24, 24, 24};
  g.direction = Mat3::identity();
  g.direction.m[0][0] = -1;  // a mirrored x axis, as in some DICOM and NIfTI files
  g.origin_mm = {30, 0, 0};
  const Vec3 center = g.index_to_world({11.5, 11.5, 11.5});
  GreyOracleOptions options;
  options.iso = 0;
  const GreyLevelOracle oracle(sample_field([&](Vec3 p) { return 8 - norm(p - center); }, g), options, "mirrored");
  const Meshed r = mesh_with(oracle, criteria(2));
  const MeshCheck check = check_mesh(r.mesh);
  // Orientation: no tet inside out. Slivers flat to rounding in world coordinates can remain until
  // sliver pumping exists (one in this case), so they are bounded, not forbidden.
  double volume = 0;
  for (const Tet& t : r.mesh.tets) {
    const double v = signed_volume(r.mesh, t);
    EXPECT_GT(v, -1e-9) << "an inverted tet";
    volume += v;
  }
  EXPECT_NEAR(volume, 4.0 / 3 * kPi * 512, 0.05 * 4.0 / 3 * kPi * 512);
  EXPECT_EQ(check.misoriented_faces + check.missing_faces + check.spurious_faces + check.nonmanifold_edges, 0);
  EXPECT_LE(check.inverted_tets, 2);
  EXPECT_EQ(check.labels.at(1).euler_characteristic, 2);
  for (const Face& f : r.mesh.faces)
    for (VertexId v : f.v) EXPECT_NEAR(norm(r.mesh.points[v] - center), 8, 0.05);
}

TEST(Refine, FiftySmallLabelledBallsAreAllMeshed) {
  ImageGeometry g;
  g.size = {56, 56, 56};
  const auto balls = test::random_balls({17, 6, 50, 2, 3.5, 3});
  const LabelOracle oracle(test::ball_label_image(g, balls, false), {}, "balls");
  RefineCriteria c = criteria(1.0);
  c.facet_distance_mm = 0.3;
  const Meshed r = mesh_with(oracle, c);
  const MeshCheck check = check_mesh(r.mesh);
  EXPECT_TRUE(check.ok()) << (check.findings.empty() ? "" : check.findings.front());
  ASSERT_EQ(check.labels.size(), 50u);
  for (const auto& [label, topology] : check.labels) {
    EXPECT_EQ(topology.components, 1) << "label " << label;
    EXPECT_EQ(topology.euler_characteristic, 2) << "label " << label;
  }
}

TEST(Refine, CancellationStopsTheRefinement) {
  struct Cancel : Reporter {
    bool cancel_requested() const override { return true; }
  } cancel;
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 5);
  try {
    refine(sphere, criteria(0.2), cancel);
    FAIL() << "not cancelled";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Cancelled);
  }
}

TEST(Refine, ProgressRisesToOneWithCounts) {
  struct Record : Reporter {
    std::vector<double> fractions;
    std::vector<std::string> details;
    void progress(std::string_view stage, double fraction, std::string_view detail) override {
      EXPECT_EQ(stage, "refine");
      fractions.push_back(fraction);
      details.emplace_back(detail);
    }
  } record;
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 10);
  const Meshed r = mesh_with(sphere, criteria(0.7), std::nullopt, record);
  ASSERT_GT(record.fractions.size(), 3u);  // several reports along the way, then the final one
  for (std::size_t k = 1; k < record.fractions.size(); ++k) EXPECT_GE(record.fractions[k], record.fractions[k - 1]);
  EXPECT_GE(record.fractions.front(), 0);
  EXPECT_LT(record.fractions[record.fractions.size() - 2], 1);
  EXPECT_EQ(record.fractions.back(), 1);
  EXPECT_NE(record.details.front().find("cells queued"), std::string::npos) << record.details.front();
  EXPECT_EQ(record.details.back(), std::to_string(r.stats.vertices) + " vertices");
}

TEST(Refine, MinimumSizeLeavesElementsAndSaysHowMany) {
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 5);
  RefineCriteria c = criteria(0.5);
  c.min_size_mm = 1.0;
  const Meshed r = mesh_with(sphere, c);
  EXPECT_GT(r.stats.skipped_min_size, 0);
  EXPECT_FALSE(r.stats.hit_max_vertices);
  // And where: groups of 5 mm, fullest first, inside the sphere's reach, adding up to the count at most.
  ASSERT_FALSE(r.stats.min_size_spots.empty());
  EXPECT_LE(r.stats.min_size_spots.size(), 20u);
  std::int64_t total = 0;
  for (std::size_t i = 0; i < r.stats.min_size_spots.size(); ++i) {
    const MinSizeSpot& spot = r.stats.min_size_spots[i];
    EXPECT_GT(spot.elements, 0);
    if (i > 0) {
      EXPECT_LE(spot.elements, r.stats.min_size_spots[i - 1].elements);
    }
    EXPECT_LT(norm(spot.point), 5 + 1.0) << to_string(spot.point);
    total += spot.elements;
  }
  EXPECT_LE(total, r.stats.skipped_min_size);
}

// The bundled images: closed manifold boundaries, and the same topology when the criteria move a little.
TEST(RealImages, SkullIsClosedManifoldAndStableUnderSmallChanges) {
  const Volume skull = read_volume(std::string(VOLMESH_TESTDATA_DIR) + "/skull_2.9.inr");
  GreyOracleOptions options;
  options.iso = 2.9;
  const GreyLevelOracle oracle(skull, options, "skull");
  for (const double scale : {1.0, 1.1}) {
    RefineCriteria c;
    c.facet_size_mm = 4 * scale;
    c.facet_distance_mm = 0.8 * scale;
    c.cell_size_mm = 6 * scale;
    const Meshed r = mesh_with(oracle, c);
    const MeshCheck check = check_mesh(r.mesh);
    EXPECT_TRUE(check.ok()) << "scale " << scale << ": " << (check.findings.empty() ? "" : check.findings.front());
    EXPECT_EQ(check.labels.at(1).components, 1) << "scale " << scale;
    EXPECT_EQ(check.labels.at(1).surface_components, 2) << "scale " << scale;  // outer and inner skull surfaces
    EXPECT_EQ(check.labels.at(1).euler_characteristic, 0) << "scale " << scale;
  }
}

TEST(RealImages, LiverLabelsAreClosedManifoldsAndStable) {
  const Volume liver = read_volume(std::string(VOLMESH_TESTDATA_DIR) + "/liver.inr.gz");
  const LabelOracle oracle(liver, {}, "liver");
  for (const double scale : {1.0, 1.1}) {
    RefineCriteria c;
    c.facet_size_mm = 6 * scale;
    c.facet_distance_mm = 2 * scale;
    c.cell_size_mm = 8 * scale;
    c.radius_edge = 3;
    const Meshed r = mesh_with(oracle, c);
    const MeshCheck check = check_mesh(r.mesh);
    EXPECT_TRUE(check.ok()) << "scale " << scale << ": " << (check.findings.empty() ? "" : check.findings.front());
    for (const Label l : {85, 127, 255}) {
      ASSERT_TRUE(check.labels.count(l)) << "label " << l << " missing at scale " << scale;
      EXPECT_EQ(check.labels.at(l).components, 1) << "label " << l;
      EXPECT_EQ(check.labels.at(l).euler_characteristic, 2) << "label " << l;
    }
  }
}

Vec3 tet_circumcenter(Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
  const Vec3 u = b - a, v = c - a, w = d - a;
  return a + (1 / (2 * dot(u, cross(v, w)))) * (dot(u, u) * cross(v, w) + dot(v, v) * cross(w, u) + dot(w, w) * cross(u, v));
}

TEST(SizingField, CellsObeyTheRawFieldAtTheirCircumcentres) {
  const Vec3 center{0, 0, 0};
  const AnalyticOracle sphere = make_sphere(center, 8);
  RefineCriteria c = criteria(2);
  c.cell_size_mm = 0;
  c.cell_size_field = [&](Vec3 p) { return 0.6 + 0.3 * norm(p - center); };  // fine at the centre, coarse outside
  const Meshed r = mesh_with(sphere, c);
  ASSERT_FALSE(r.mesh.tets.empty());
  double inner = 0, outer = 0;
  int n_inner = 0, n_outer = 0;
  for (const Tet& t : r.mesh.tets) {
    const Vec3 p[4] = {r.mesh.points[t.v[0]], r.mesh.points[t.v[1]], r.mesh.points[t.v[2]], r.mesh.points[t.v[3]]};
    const Vec3 cc = tet_circumcenter(p[0], p[1], p[2], p[3]);
    const double radius = norm(p[0] - cc);
    // Rule R3 on termination: every restricted cell within the field at its circumcentre.
    if (sphere.subdomain_at(cc) != 0) {
      EXPECT_LE(radius, c.cell_size_field(cc) * (1 + 1e-9));
    }
    const double from_center = norm(0.25 * (p[0] + p[1] + p[2] + p[3]) - center);
    if (from_center < 2) {
      inner += radius;
      ++n_inner;
    }
    if (from_center > 6) {
      outer += radius;
      ++n_outer;
    }
  }
  ASSERT_GT(n_inner, 0);
  ASSERT_GT(n_outer, 0);
  EXPECT_LT(inner / n_inner, 0.6 * (outer / n_outer)) << "no grading";
}

TEST(SizingField, PerLabelSizes) {
  const AnalyticOracle nested = make_nested_spheres({0, 0, 0}, 4, 7, 10);
  RefineCriteria c = criteria(2);
  c.cell_size_mm = 0;
  c.cell_size_per_label = {{1, 0.8}, {3, 2.5}};
  const Meshed r = mesh_with(nested, c);
  std::map<MeshLabel, std::pair<double, int>> volume;
  for (const Tet& t : r.mesh.tets) {
    volume[t.label].first += signed_volume(r.mesh, t);
    ++volume[t.label].second;
  }
  const double mean1 = volume[1].first / volume[1].second, mean3 = volume[3].first / volume[3].second;
  EXPECT_LT(mean1, 0.25 * mean3) << "label 1 tets are not smaller";
}

TEST(SizingField, LipschitzLiftIsTheLargestOneLipschitzFieldBelow) {
  const std::array<std::int64_t, 3> size{9, 9, 9};
  const Vec3 spacing{1, 1, 2};
  std::vector<float> field(9 * 9 * 9, 10.0f);
  field[4 + 9 * (4 + 9 * 4)] = 0.5f;  // a spike of fine size in the middle
  const std::vector<float> lifted = lipschitz_lift(field, size, spacing);
  const auto at = [&](int i, int j, int k) { return lifted[static_cast<std::size_t>(i + 9 * (j + 9 * k))]; };
  EXPECT_FLOAT_EQ(at(4, 4, 4), 0.5f);
  EXPECT_FLOAT_EQ(at(7, 4, 4), 3.5f);          // 3 mm along x
  EXPECT_FLOAT_EQ(at(4, 4, 6), 4.5f);          // 4 mm along z (2 mm spacing)
  EXPECT_NEAR(at(5, 5, 4), 0.5 + std::sqrt(2.0), 1e-6);
  EXPECT_FLOAT_EQ(at(0, 0, 0), 10.0f);         // farther than 9.5 mm: the field itself
  for (std::size_t n = 0; n < field.size(); ++n) EXPECT_LE(lifted[n], field[n]);
  for (int k = 0; k < 9; ++k)
    for (int j = 0; j < 9; ++j)
      for (int i = 0; i + 1 < 9; ++i) EXPECT_LE(std::abs(at(i + 1, j, k) - at(i, j, k)), 1.0f + 1e-5f);
}

}  // namespace
}  // namespace volmesh

namespace volmesh {
namespace {

// A boundary/interface triangle as its corner positions (sorted) and label pair: comparable across meshes
// whose vertex numbering differs.
using TriangleKey = std::tuple<std::array<std::array<double, 3>, 3>, MeshLabel, MeshLabel>;
std::vector<TriangleKey> boundary_of(const TetMesh& mesh) {
  std::vector<TriangleKey> keys;
  for (const Face& f : mesh.faces) {
    std::array<std::array<double, 3>, 3> corners;
    for (int k = 0; k < 3; ++k) corners[k] = {mesh.points[f.v[k]].x, mesh.points[f.v[k]].y, mesh.points[f.v[k]].z};
    std::sort(corners.begin(), corners.end());
    keys.emplace_back(corners, f.inside, f.outside);
  }
  std::sort(keys.begin(), keys.end());
  return keys;
}

// Pumping keeps the boundary and the labels and only improves the tets: run with and without it on the
// same criteria (refinement is deterministic, so the points are the same).
void expect_pumping_keeps_boundary_and_improves(const Oracle& oracle, const RefineCriteria& c) {
  const Meshed plain = mesh_with(oracle, c);
  const Meshed pumped = mesh_with(oracle, c, PumpCriteria{});
  ASSERT_TRUE(pumped.pump);
  EXPECT_EQ(plain.mesh.points.size(), pumped.mesh.points.size()) << "no vertex added or removed";
  EXPECT_TRUE(boundary_of(plain.mesh) == boundary_of(pumped.mesh)) << "boundary/interface triangles changed";
  const MeshCheck before = check_mesh(plain.mesh), after = check_mesh(pumped.mesh);
  EXPECT_TRUE(after.ok()) << (after.findings.empty() ? "" : after.findings.front());
  EXPECT_EQ(after.inverted_tets, 0);
  ASSERT_EQ(before.labels.size(), after.labels.size());
  for (const auto& [label, t] : before.labels) {
    // Same boundary, so each label fills the same region: same volume to rounding.
    EXPECT_NEAR(after.labels.at(label).volume_mm3, t.volume_mm3, 1e-9 * t.volume_mm3) << "label " << label;
    EXPECT_EQ(after.labels.at(label).euler_characteristic, t.euler_characteristic) << "label " << label;
  }
  const QualityReport q0 = quality_report(plain.mesh), q1 = quality_report(pumped.mesh);
  EXPECT_GE(q1.min_dihedral_deg, q0.min_dihedral_deg);
  EXPECT_LT(q1.tets_below_10_deg, q0.tets_below_10_deg);
  EXPECT_GT(pumped.pump->pumped, 0);
  EXPECT_NEAR(pumped.pump->min_quality_after, q1.min_dihedral_deg, 1e-6);
  EXPECT_LT(pumped.pump->slivers_after, pumped.pump->slivers_before);
}

TEST(Pump, SphereKeepsBoundaryAndLosesSlivers) {
  RefineCriteria c = criteria(1.5);
  expect_pumping_keeps_boundary_and_improves(make_sphere({1, 2, 3}, 10), c);
}

TEST(Pump, TorusKeepsBoundaryAndLosesSlivers) {
  expect_pumping_keeps_boundary_and_improves(make_torus({0, 0, 0}, 6, 2.5), criteria(1.2));
}

TEST(Pump, NestedLabelsKeepTheirInterfaces) {
  expect_pumping_keeps_boundary_and_improves(make_nested_spheres({0, 0, 0}, 4, 7, 10), criteria(1.5));
}

// The bundled liver label map, and coarse criteria that mesh it in about a second.
LabelOracle liver_oracle() {
  const Volume liver = read_volume(std::string(VOLMESH_TESTDATA_DIR) + "/liver.inr.gz");
  return LabelOracle(liver, {}, "liver");
}
RefineCriteria coarse_liver_criteria() {
  RefineCriteria c;
  c.facet_size_mm = 6;
  c.facet_distance_mm = 2;
  c.cell_size_mm = 8;
  c.radius_edge = 3;
  return c;
}

TEST(Pump, LiverKeepsItsInterfaces) { expect_pumping_keeps_boundary_and_improves(liver_oracle(), coarse_liver_criteria()); }

// Random points: their Delaunay triangulation has slivers, and also needles and caps that no weight
// fixes. Pumping must raise the worst angle and lower the count below the target, moving no point.
TEST(Pump, SliversOfRandomPointsAreRemoved) {
  std::mt19937 random(11);
  std::uniform_real_distribution<double> coordinate(0, 10);
  std::vector<Vec3> points(600);
  for (Vec3& p : points) p = {coordinate(random), coordinate(random), coordinate(random)};
  const AnalyticOracle ball = make_sphere({5, 5, 5}, 3.5);
  PumpCriteria pc;
  pc.target = 15;
  const Meshed r = pump_points(ball, points, pc);
  EXPECT_LT(r.pump->min_quality_before, 5) << "no sliver to start with";
  EXPECT_GT(r.pump->slivers_before, 20);
  EXPECT_GT(r.pump->pumped, 0);
  EXPECT_GT(r.pump->min_quality_after, r.pump->min_quality_before);
  EXPECT_LT(r.pump->slivers_after, r.pump->slivers_before);
  EXPECT_LE(r.mesh.points.size(), points.size());
  const MeshCheck check = check_mesh(r.mesh);
  EXPECT_EQ(check.inverted_tets, 0);
  EXPECT_EQ(check.missing_faces + check.spurious_faces + check.misoriented_faces, 0);
}

// The textbook sliver: four points near the equator of their circumsphere, alternately a little above
// and below it (a, c up; b, d down), inside a shell of points so that no star reaches the hull. The tet
// abcd is Delaunay (every other point is outside its sphere) and nearly flat. A weight on one of its
// vertices grows that vertex's star across the opposite face, a 2-3 flip that removes abcd: one weight
// change, and the sliver is gone without any point moving.
std::vector<Vec3> sliver_in_a_shell(double h) {
  std::vector<Vec3> points = {{1, 0, h}, {0, 1, -h}, {-1, 0, h}, {0, -1, -h}, {0, 0, 1.6}, {0, 0, -1.6}};
  for (int i = 0; i < 8; ++i) points.push_back({i & 1 ? 3.0 : -3.0, i & 2 ? 3.0 : -3.0, i & 4 ? 3.0 : -3.0});
  for (int axis = 0; axis < 3; ++axis)
    for (double side : {-3.2, 3.2}) {
      Vec3 p{0, 0, 0};
      (axis == 0 ? p.x : axis == 1 ? p.y : p.z) = side;
      points.push_back(p);
    }
  return points;
}

bool has_tet_on(const TetMesh& mesh, std::array<Vec3, 4> corners) {
  const auto same = [](Vec3 p, Vec3 q) { return norm(p - q) < 1e-12; };
  for (const Tet& t : mesh.tets) {
    int found = 0;
    for (const Vec3& c : corners)
      for (int k = 0; k < 4; ++k) found += same(mesh.points[t.v[k]], c);
    if (found == 4) return true;
  }
  return false;
}

std::vector<std::array<double, 3>> sorted_points(const TetMesh& mesh) {
  std::vector<std::array<double, 3>> points;
  for (const Vec3& p : mesh.points) points.push_back({p.x, p.y, p.z});
  std::sort(points.begin(), points.end());
  return points;
}

TEST(Pump, OneWeightRemovesAHandBuiltSliver) {
  const std::vector<Vec3> points = sliver_in_a_shell(0.03);
  const std::array<Vec3, 4> sliver = {points[0], points[1], points[2], points[3]};
  const AnalyticOracle everything = make_sphere({0, 0, 0}, 2.5);  // the cells near the sliver labelled 1
  for (PumpQuality quality : {PumpQuality::MinDihedral, PumpQuality::RadiusRatio}) {
    PumpCriteria pc;
    pc.quality = quality;
    pc.target = quality == PumpQuality::MinDihedral ? 10 : 0.1;
    const Meshed plain{triangulate(everything, points).to_mesh(), {}, std::nullopt};
    ASSERT_TRUE(has_tet_on(plain.mesh, sliver)) << "the configuration has no sliver abcd";
    const TetQuality q = tet_quality(sliver[0], sliver[1], sliver[2], sliver[3]);
    EXPECT_LT(q.min_dihedral_deg, 10);
    const Meshed r = pump_points(everything, points, pc);
    EXPECT_FALSE(has_tet_on(r.mesh, sliver)) << "the sliver survived pumping";
    EXPECT_EQ(r.pump->pumped, 1) << "one weight suffices here";
    EXPECT_EQ(r.pump->slivers_before, 1);
    EXPECT_EQ(r.pump->slivers_after, 0);
    EXPECT_EQ(r.pump->stopped_by, PumpStop::Target);
    EXPECT_GT(r.pump->min_quality_after, pc.target);
    EXPECT_EQ(sorted_points(r.mesh), sorted_points(plain.mesh)) << "a point moved, or was added or removed";
    const MeshCheck check = check_mesh(r.mesh);
    EXPECT_TRUE(check.ok()) << (check.findings.empty() ? "" : check.findings.front());
    EXPECT_NEAR(check.labels.at(1).volume_mm3, check_mesh(plain.mesh).labels.at(1).volume_mm3, 1e-9) << "the hull changed";
  }
}

TEST(Pump, CancellationStopsIt) {
  struct Cancel : Reporter {
    bool cancel_requested() const override { return true; }
  } cancel;
  try {
    pump_points(make_sphere({0, 0, 0}, 20), sliver_in_a_shell(0.03), PumpCriteria{}, cancel);
    FAIL() << "not cancelled";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Cancelled);
    EXPECT_NE(std::string(e.what()).find("pump"), std::string::npos) << e.what();
  }
}

// Tets whose four vertices are on the boundary (vertices of boundary triangles) and whose smallest
// dihedral angle is below `angle_deg`.
std::int64_t boundary_slivers(const TetMesh& mesh, double angle_deg) {
  std::vector<bool> on_boundary(mesh.points.size(), false);
  for (const Face& f : mesh.faces)
    for (const VertexId v : f.v) on_boundary[v] = true;
  std::int64_t count = 0;
  for (const Tet& t : mesh.tets) {
    if (!(on_boundary[t.v[0]] && on_boundary[t.v[1]] && on_boundary[t.v[2]] && on_boundary[t.v[3]])) continue;
    count += tet_quality(mesh.points[t.v[0]], mesh.points[t.v[1]], mesh.points[t.v[2]], mesh.points[t.v[3]]).min_dihedral_deg < angle_deg;
  }
  return count;
}

// Boundary slivers are what pumping leaves (it may not change the boundary); the refiner's extra rule
// removes them: none below the bound at termination, where without the rule there are some, and every
// label's surface stays a closed manifold. (Smooth analytic shapes give none; the liver's labels do.)
TEST(Refine, BoundarySliversAreRefinedAway) {
  const LabelOracle oracle = liver_oracle();
  RefineCriteria c = coarse_liver_criteria();
  const Meshed plain = mesh_with(oracle, c, PumpCriteria{});
  ASSERT_GT(boundary_slivers(plain.mesh, 10), 0) << "no boundary sliver to remove: the test proves nothing";
  c.boundary_sliver_angle_deg = 10;
  // The criteria hold when refinement ends (pumping then trades radius-edge ratios for dihedral angles).
  expect_valid_and_within_criteria(mesh_with(oracle, c), c);
  const Meshed r = mesh_with(oracle, c, PumpCriteria{});
  EXPECT_EQ(boundary_slivers(r.mesh, 10), 0);
  EXPECT_GT(r.stats.insertions_boundary_sliver, 0);
  const MeshCheck before = check_mesh(plain.mesh), after = check_mesh(r.mesh);
  EXPECT_TRUE(after.ok()) << (after.findings.empty() ? "" : after.findings.front());
  ASSERT_EQ(after.labels.size(), before.labels.size());
  const double voxel_mm3 = 0.617188 * 0.617188 * 1.33333;
  for (const auto& [label, t] : after.labels) {
    EXPECT_EQ(t.euler_characteristic, before.labels.at(label).euler_characteristic) << "label " << label;
    // Labels of 1,000 voxels or more keep their volume; a two-voxel inclusion (label 84) is meshed by a
    // handful of surface points either way.
    if (before.labels.at(label).volume_mm3 >= 1000 * voxel_mm3) {
      EXPECT_NEAR(t.volume_mm3, before.labels.at(label).volume_mm3, 0.02 * before.labels.at(label).volume_mm3) << "label " << label;
    }
  }
  EXPECT_LT(r.mesh.points.size(), plain.mesh.points.size() * 11 / 10) << "more than 10% more vertices";
  // Fewer tets below 10 degrees in all. (The single worst one need not improve: after pumping it is an
  // inner sliver, which this rule does not touch; measured 5.5 -> 4.8 deg here, with 61 -> 26 tets below 10.)
  EXPECT_LT(quality_report(r.mesh).tets_below_10_deg, quality_report(plain.mesh).tets_below_10_deg);
}

TEST(Pump, IsDeterministic) {
  const RefineCriteria c = criteria(1.5);
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 8);
  const Meshed a = mesh_with(sphere, c, PumpCriteria{}), b = mesh_with(sphere, c, PumpCriteria{});
  ASSERT_EQ(a.mesh.tets.size(), b.mesh.tets.size());
  EXPECT_TRUE(a.mesh.points == b.mesh.points);
  for (std::size_t t = 0; t < a.mesh.tets.size(); ++t) EXPECT_EQ(a.mesh.tets[t].v, b.mesh.tets[t].v);
  EXPECT_EQ(a.pump->pumped, b.pump->pumped);
}

TEST(Pump, TimeLimitStopsAndSaysSo) {
  PumpCriteria pc;
  pc.target = 40;           // out of reach: pumping would go on
  pc.time_limit_s = 1e-9;   // stops at the first check
  const Meshed r = mesh_with(make_sphere({0, 0, 0}, 8), criteria(1.0), pc);
  EXPECT_EQ(r.pump->stopped_by, PumpStop::TimeLimit);
  EXPECT_TRUE(check_mesh(r.mesh).ok());
}

TEST(Pump, BadParametersAreRefusedNamingThem) {
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 5);
  Refinement refined = refine(sphere, criteria(2));
  const auto refused = [&](const PumpCriteria& pc) {
    try {
      pump(refined.complex, pc);
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
      return e.parameter();
    }
    return std::string("accepted");
  };
  PumpCriteria pc;
  pc.weight_bound = 0.5;
  EXPECT_EQ(refused(pc), "weight_bound");
  pc.weight_bound = 0.45;
  pc.target = 80;
  EXPECT_EQ(refused(pc), "target");
  pc.target = 15;
  pc.time_limit_s = -1;
  EXPECT_EQ(refused(pc), "time_limit_s");
}

}  // namespace
}  // namespace volmesh

namespace volmesh {
namespace {

// The complex stays consistent through pumping: after refinement and after every single weight change
// (triangulation valid and regular, ids, labels, orthocentres, surface balls).
TEST(Pump, EveryMoveLeavesAValidComplex) {
  const AnalyticOracle nested = make_nested_spheres({0, 0, 0}, 4, 7, 10);
  Refinement refined = refine(nested, criteria(2));
  std::string problem;
  ASSERT_TRUE(refined.complex.is_valid(&problem)) << problem;
  std::int64_t moves = 0;
  const PumpResult r = pump(refined.complex, PumpCriteria{}, null_reporter(), [&](const MeshComplex& complex) {
    ++moves;
    std::string why;
    EXPECT_TRUE(complex.is_valid(&why)) << "after move " << moves << ": " << why;
  });
  EXPECT_GT(moves, 0);
  EXPECT_EQ(moves, r.pumped);
  EXPECT_TRUE(check_mesh(refined.complex.to_mesh()).ok());
}

// The manifold repair runs in rounds; with none allowed, refinement stops where the repair would start, and
// says so.
TEST(Refine, ManifoldRepairRoundsAreCountedAndBounded) {
  const LabelOracle oracle = liver_oracle();
  RefineCriteria c = coarse_liver_criteria();
  c.facet_distance_mm = 1;
  const Meshed repaired = mesh_with(oracle, c);
  ASSERT_GT(repaired.stats.manifold_rounds, 0) << "no repair needed: the test proves nothing";
  EXPECT_GT(repaired.stats.insertions_manifold, 0);
  EXPECT_FALSE(repaired.stats.hit_manifold_round_limit);
  EXPECT_TRUE(check_mesh(repaired.mesh).ok());
  c.max_manifold_rounds = 0;
  const Meshed unrepaired = mesh_with(oracle, c);
  EXPECT_TRUE(unrepaired.stats.hit_manifold_round_limit);
  EXPECT_EQ(unrepaired.stats.manifold_rounds, 0);
  EXPECT_EQ(unrepaired.stats.insertions_manifold, 0);
  const MeshCheck check = check_mesh(unrepaired.mesh);
  EXPECT_GT(check.nonmanifold_edges + check.pinched_vertices, 0) << "the limit was reported with nothing left to repair";
}

}  // namespace
}  // namespace volmesh

namespace volmesh {
namespace {

// Two labels in a checkerboard of four blocks: label 1's blocks touch label 1's only along the voxel edge
// where all four meet, and label 2's likewise. The interpolated labels tie along that edge, so both
// interfaces are pinched there below any sampling: only the manifold fix can decide them.
Volume crossing_blocks() {
  ImageGeometry g;
  g.size = {20, 20, 16};
  g.spacing_mm = {1, 1, 1.2};
  g.direction = rotation({1, 2, 3}, 0.4);
  g.origin_mm = {3, -7, 11};
  return test::label_image(g, [](std::int64_t i, std::int64_t j, std::int64_t k) {
    if (i < 4 || i >= 16 || j < 4 || j >= 16 || k < 4 || k >= 12) return 0;
    return (i < 10) == (j < 10) ? 1 : 2;
  });
}

TEST(ManifoldFix, LabelsCrossingAtAVoxelEdgeComeOutManifold) {
  const Volume image = crossing_blocks();
  const LabelOracle oracle(image, {}, "crossing");
  RefineCriteria c;
  c.facet_size_mm = 1.5;
  c.facet_distance_mm = 1;
  c.cell_size_mm = 2;
  c.min_size_mm = 0.1;
  Refinement refined = refine(oracle, c);
  const TetMesh refined_mesh = refined.complex.to_mesh();
  const MeshCheck before = check_mesh(refined_mesh);
  ASSERT_GT(before.nonmanifold_edges + before.pinched_vertices, 0) << "the crossing came out manifold: the test proves nothing";
  const ManifoldFixResult fix = fix_manifold(refined.complex);
  EXPECT_GT(fix.tets_relabelled, 0);
  EXPECT_FALSE(fix.hit_round_limit);
  EXPECT_EQ(fix.nonmanifold_edges_left + fix.pinched_vertices_left, 0);
  const TetMesh fixed = refined.complex.to_mesh();
  const MeshCheck after = check_mesh(fixed);
  EXPECT_EQ(after.nonmanifold_edges + after.pinched_vertices, 0) << (after.findings.empty() ? "" : after.findings.front());
  // The fix relabels near the crossing only: every tet whose label changed (the triangulation is the same;
  // a tet is known by its corners, and unlabelled tets are not in the meshes) lies within 2 voxels of the
  // edge where the four blocks meet.
  using Corners = std::array<std::array<double, 3>, 4>;
  const auto labels_by_corners = [](const TetMesh& mesh) {
    std::map<Corners, MeshLabel> labels;
    for (const Tet& t : mesh.tets) {
      Corners key;
      for (int k = 0; k < 4; ++k) key[k] = {mesh.points[t.v[k]].x, mesh.points[t.v[k]].y, mesh.points[t.v[k]].z};
      std::sort(key.begin(), key.end());
      labels[key] = t.label;
    }
    return labels;
  };
  const auto old_labels = labels_by_corners(refined_mesh), new_labels = labels_by_corners(fixed);
  std::set<Corners> changed_tets;
  for (const auto& [key, label] : old_labels)
    if (!new_labels.count(key) || new_labels.at(key) != label) changed_tets.insert(key);
  for (const auto& [key, label] : new_labels)
    if (!old_labels.count(key)) changed_tets.insert(key);
  const ImageGeometry& g = image.geometry();
  const Vec3 a = g.index_to_world({9.5, 9.5, 3.5}), b = g.index_to_world({9.5, 9.5, 11.5});
  for (const Corners& key : changed_tets) {
    Vec3 centroid{0, 0, 0};
    for (const auto& p : key) centroid = centroid + 0.25 * Vec3{p[0], p[1], p[2]};
    const double along = std::clamp(dot(centroid - a, b - a) / dot(b - a, b - a), 0.0, 1.0);
    EXPECT_LT(norm(centroid - (a + along * (b - a))), 2.0) << "a tet relabelled far from the crossing, at " << to_string(centroid);
  }
  const std::int64_t changed = static_cast<std::int64_t>(changed_tets.size());
  EXPECT_EQ(changed, fix.tets_relabelled);
  // The fix's own account of what moved matches the volumes; each label keeps its volume to the
  // interpolated labels' accuracy (against the voxels, two blocks of 6 x 6 x 8 voxels of 1.2 mm^3, the
  // interpolated labels round the blocks' edges off: about 6% less).
  ASSERT_EQ(after.labels.size(), 2u);
  for (const Label l : {1, 2}) {
    const double voxels = 2 * 6 * 6 * 8 * 1.2;
    EXPECT_NEAR(after.labels.at(l).volume_mm3, voxels, 0.1 * voxels) << "label " << l;
    const LabelChange moved = fix.changes.count(l) ? fix.changes.at(l) : LabelChange{};
    EXPECT_NEAR(after.labels.at(l).volume_mm3 - before.labels.at(l).volume_mm3, moved.volume_gained_mm3 - moved.volume_lost_mm3, 1e-6) << "label " << l;
  }
  // Pumping after it keeps the fixed surfaces, and leaves a valid mesh.
  pump(refined.complex, PumpCriteria{});
  const MeshCheck pumped = check_mesh(refined.complex.to_mesh());
  EXPECT_TRUE(pumped.ok()) << (pumped.findings.empty() ? "" : pumped.findings.front());
}

TEST(ManifoldFix, LeavesAManifoldMeshAlone) {
  const AnalyticOracle nested = make_nested_spheres({0, 0, 0}, 4, 7, 10);
  Refinement refined = refine(nested, criteria(2));
  const TetMesh before = refined.complex.to_mesh();
  const ManifoldFixResult fix = fix_manifold(refined.complex);
  EXPECT_EQ(fix.tets_relabelled, 0);
  EXPECT_EQ(fix.rounds, 0);
  EXPECT_TRUE(fix.changes.empty());
  const TetMesh after = refined.complex.to_mesh();
  ASSERT_EQ(after.tets.size(), before.tets.size());
  for (std::size_t t = 0; t < after.tets.size(); ++t) EXPECT_EQ(after.tets[t].label, before.tets[t].label);
}

TEST(ManifoldFix, BadCriteriaAreRefused) {
  Refinement refined = refine(make_sphere({0, 0, 0}, 5), criteria(2));
  ManifoldFixCriteria bad;
  bad.max_rounds = -1;
  try {
    fix_manifold(refined.complex, bad);
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.parameter(), "max_rounds");
  }
}

}  // namespace
}  // namespace volmesh

namespace volmesh {
namespace {

// 50 balls of radius 1.0 to 1.3 voxels (0.8 mm voxels), each its own label, at sizes like the command's
// defaults: all are smaller than the facet size, and without the component check 49 of them came out with
// no tet at all. Every one must be in the mesh, as one piece.
TEST(Components, FiftyTinyBallsAreAllInTheMesh) {
  ImageGeometry g;
  g.size = {48, 48, 48};
  g.spacing_mm = {0.8, 0.8, 0.8};
  const auto balls = test::random_balls({5, 5, 42, 1.0, 1.3, 2, 50});
  const LabelOracle oracle(test::ball_label_image(g, balls, false), {}, "tiny balls");
  RefineCriteria c;
  c.facet_size_mm = 1.2;
  c.facet_distance_mm = 0.8;
  c.cell_size_mm = 1.6;
  c.min_size_mm = 0.08;
  c.boundary_sliver_angle_deg = 10;
  c.small_component_points = 0;
  const std::size_t unchecked = check_mesh(mesh_with(oracle, c).mesh).labels.size();
  ASSERT_LT(unchecked, 50u) << "every ball meshed without the check: the test proves nothing";
  c.small_component_points = 64;
  Refinement refined = refine(oracle, c);
  EXPECT_EQ(refined.stats.components_checked, 50);
  EXPECT_GE(refined.stats.components_restored, static_cast<std::int64_t>(50 - unchecked));
  EXPECT_EQ(refined.stats.components_missing, 0);
  fix_manifold(refined.complex);
  pump(refined.complex, PumpCriteria{});
  const MeshCheck check = check_mesh(refined.complex.to_mesh());
  EXPECT_TRUE(check.ok()) << (check.findings.empty() ? "" : check.findings.front());
  ASSERT_EQ(check.labels.size(), 50u);
  for (const auto& [label, topology] : check.labels) {
    EXPECT_EQ(topology.components, 1) << "label " << label;
    EXPECT_EQ(topology.euler_characteristic, 2) << "label " << label;
  }
}

// Two balls of radius 5 voxels joined by a rod one voxel thick (a dumbbell, one component), at facet sizes
// of 2 to 4 voxels: the rod is thinner than the sampling, the refinement alone leaves the balls apart, and
// the split guard inserts surface points along the rod until the mesh has it whole again: one component,
// one sphere-like surface, in the mesh written after pumping.
TEST(Components, ADumbbellWithARodOneVoxelThickStaysInOnePiece) {
  ImageGeometry g;
  g.size = {40, 20, 20};
  g.spacing_mm = {1, 1, 1};
  g.direction = rotation({0, 1, 2}, 0.2);
  const Volume image = test::label_image(g, [](std::int64_t i, std::int64_t j, std::int64_t k) {
    const bool ball = norm(Vec3{double(i) - 10, double(j) - 10, double(k) - 10}) <= 5 || norm(Vec3{double(i) - 30, double(j) - 10, double(k) - 10}) <= 5;
    const bool rod = j == 10 && k == 10 && i >= 10 && i <= 30;
    return ball || rod ? 1 : 0;
  });
  const LabelOracle oracle(image, {}, "dumbbell");
  for (const double size_mm : {2.0, 3.0, 4.0}) {
    RefineCriteria c;
    c.facet_size_mm = size_mm;
    c.facet_distance_mm = 1;
    c.cell_size_mm = 4;
    c.min_size_mm = 0.1;
    Refinement refined = refine(oracle, c);
    EXPECT_EQ(refined.stats.components_split, 1) << "facet size " << size_mm << ": the rod was kept without the guard; the test proves nothing";
    EXPECT_EQ(refined.stats.components_split_left, 0) << "facet size " << size_mm;
    EXPECT_GT(refined.stats.insertions_split, 0) << "facet size " << size_mm;
    fix_manifold(refined.complex);
    pump(refined.complex, PumpCriteria{});
    const MeshCheck check = check_mesh(refined.complex.to_mesh());
    EXPECT_TRUE(check.ok()) << (check.findings.empty() ? "" : check.findings.front());
    ASSERT_EQ(check.labels.count(1), 1u);
    EXPECT_EQ(check.labels.at(1).components, 1) << "facet size " << size_mm;
    EXPECT_EQ(check.labels.at(1).euler_characteristic, 2) << "facet size " << size_mm;
  }
}

// Thin labels lose volume to the chords of their surface: a slab three voxels thick (label 3) and a ring
// of rods two voxels across (label 2), at a facet size of 1.5 voxels and a facet distance of one, like the
// command's defaults: without the volume guard they are 5% and 78% under the oracle's volume of them. With
// it the slab is within the 1% asked, and the ring, whose mesh reaches the minimum size, within 3%.
TEST(Volumes, ThinLabelsAreRefinedToTheirVolume) {
  ImageGeometry g;
  g.size = {32, 32, 24};
  g.spacing_mm = {1, 1, 1};
  const Volume image = test::label_image(g, [](std::int64_t i, std::int64_t j, std::int64_t k) {
    const double r = std::hypot(double(i) - 15.5, double(j) - 15.5);
    if (i >= 6 && i < 26 && j >= 6 && j < 26 && k >= 14 && k < 17) return 3;
    return r >= 8 && r < 10 && k >= 4 && k < 6 ? 2 : 0;
  });
  const LabelOracle oracle(image, {}, "thin labels");
  const std::map<Label, double> target = oracle.component_census([](Label, std::size_t) { return false; }, 4).volume_mm3;
  ASSERT_EQ(target.size(), 2u);
  RefineCriteria c;
  c.facet_size_mm = 1.5;
  c.facet_distance_mm = 1;
  c.cell_size_mm = 2;
  c.min_size_mm = 0.1;
  c.boundary_sliver_angle_deg = 10;
  const auto errors = [&](const MeshCheck& check) {
    std::map<Label, double> error;
    for (const auto& [label, topology] : check.labels) error[label] = std::abs(topology.volume_mm3 / target.at(label) - 1);
    return error;
  };
  const std::map<Label, double> unguarded = errors(check_mesh(refine(oracle, c).complex.to_mesh()));
  ASSERT_GT(unguarded.at(3), 0.01) << "the slab is within 1% without the guard: the test proves nothing";
  ASSERT_GT(unguarded.at(2), 0.03) << "the ring is within 3% without the guard: the test proves nothing";
  c.volume_tolerance = 0.01;
  Refinement refined = refine(oracle, c);
  EXPECT_EQ(refined.stats.volume_labels_refined, 2);
  EXPECT_EQ(refined.stats.volume_labels_off, 0);
  EXPECT_GT(refined.stats.insertions_volume, 0);
  const MeshCheck check = check_mesh(refined.complex.to_mesh());
  const std::map<Label, double> guarded = errors(check);
  EXPECT_LE(guarded.at(3), 0.01);
  EXPECT_LE(guarded.at(2), 0.01);
  EXPECT_TRUE(check.ok()) << (check.findings.empty() ? "" : check.findings.front());
}

}  // namespace
}  // namespace volmesh

namespace volmesh {
namespace {

// A ball of radius 8 cut by the planes x = 0 and y = 0 into four labelled quarters (1-4), inside a shell
// (label 5) out to radius 10: four labels meet along the z axis, three along the quarter circles where the
// planes cut the inner sphere, five at the axis' two ends.
AnalyticOracle quartered_ball() {
  return AnalyticOracle({{[](Vec3 p) { return dot(p, p) - 64; }, 2}, {[](Vec3 p) { return p.x; }, 1}, {[](Vec3 p) { return p.y; }, 1},
                         {[](Vec3 p) { return dot(p, p) - 100; }, 2}},
                        [](const std::vector<bool>& in) {
                          if (in[0]) return in[1] ? (in[2] ? 1 : 2) : (in[2] ? 3 : 4);
                          return in[3] ? 5 : 0;
                        },
                        {{-11, -11, -11}, {11, 11, 11}}, {1, 2, 3, 4, 5});
}

// The quartered ball's junction curves: the z axis inside the ball (the four quarters) and the two great
// circles of the inner sphere in the cutting planes (two quarters and the shell).
double distance_to_quartered_ball_junctions(Vec3 p) {
  const double axis = std::abs(p.z) <= 8 ? std::hypot(p.x, p.y) : norm(p - Vec3{0, 0, p.z > 0 ? 8.0 : -8.0});
  const double circle_x = std::hypot(p.x, std::hypot(p.y, p.z) - 8), circle_y = std::hypot(p.y, std::hypot(p.x, p.z) - 8);
  return std::min({axis, circle_x, circle_y});
}

// The mesh's junction edges: edges of boundary faces of three label pairs or more.
std::vector<std::array<VertexId, 2>> junction_edges(const TetMesh& mesh) {
  std::map<std::array<VertexId, 2>, std::set<std::pair<MeshLabel, MeshLabel>>> pairs;
  for (const Face& f : mesh.faces)
    for (int i = 0; i < 3; ++i) {
      const VertexId a = f.v[i], b = f.v[(i + 1) % 3];
      pairs[{std::min(a, b), std::max(a, b)}].insert({std::min(f.inside, f.outside), std::max(f.inside, f.outside)});
    }
  std::vector<std::array<VertexId, 2>> out;
  for (const auto& [edge, p] : pairs)
    if (p.size() >= 3) out.push_back(edge);
  return out;
}

double distance_to_segment(Vec3 p, Vec3 a, Vec3 b) {
  const double t = std::clamp(dot(p - a, b - a) / dot(b - a, b - a), 0.0, 1.0);
  return norm(p - (a + t * (b - a)));
}

TEST(Junctions, FourLabelsMeetingAlongCurvesComeOutManifold) {
  const AnalyticOracle oracle = quartered_ball();
  RefineCriteria c = criteria(1.5);
  c.boundary_sliver_angle_deg = 10;
  c.min_size_mm = 0.05;
  c.junction_distance_mm = c.facet_distance_mm;
  Refinement refined = refine(oracle, c);
  fix_manifold(refined.complex);
  pump(refined.complex, PumpCriteria{});
  const TetMesh mesh = refined.complex.to_mesh();
  const MeshCheck check = check_mesh(mesh);
  EXPECT_TRUE(check.ok()) << (check.findings.empty() ? "" : check.findings.front());
  ASSERT_EQ(check.labels.size(), 5u);
  for (const Label l : {1, 2, 3, 4}) {
    EXPECT_EQ(check.labels.at(l).components, 1) << "label " << l;
    EXPECT_EQ(check.labels.at(l).euler_characteristic, 2) << "label " << l;
    const double quarter = kPi * 512 / 3;
    EXPECT_NEAR(check.labels.at(l).volume_mm3, quarter, 0.03 * quarter) << "label " << l;
  }
  EXPECT_EQ(check.labels.at(5).components, 1);
  EXPECT_EQ(check.labels.at(5).euler_characteristic, 4);  // the shell: two spheres
  const double shell = 4 * kPi * (1000 - 512) / 3;
  EXPECT_NEAR(check.labels.at(5).volume_mm3, shell, 0.03 * shell);
  // The junction curves are mesh edges within a facet distance of the true curves, and every point of the
  // true curves is that close to one of them.
  const std::vector<std::array<VertexId, 2>> junctions = junction_edges(mesh);
  ASSERT_FALSE(junctions.empty());
  double farthest_edge_mm = 0;
  for (const auto& e : junctions) farthest_edge_mm = std::max(farthest_edge_mm, distance_to_quartered_ball_junctions(0.5 * (mesh.points[e[0]] + mesh.points[e[1]])));
  EXPECT_LE(farthest_edge_mm, c.facet_distance_mm);
  double farthest_curve_mm = 0;
  for (int i = 0; i <= 200; ++i) {
    const double t = kPi * i / 200;
    for (const Vec3 p : {Vec3{0, 0, -8 + 16.0 * i / 200}, Vec3{0, 8 * std::cos(2 * t), 8 * std::sin(2 * t)}, Vec3{8 * std::cos(2 * t), 0, 8 * std::sin(2 * t)}}) {
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& e : junctions) nearest = std::min(nearest, distance_to_segment(p, mesh.points[e[0]], mesh.points[e[1]]));
      farthest_curve_mm = std::max(farthest_curve_mm, nearest);
    }
  }
  EXPECT_LE(farthest_curve_mm, c.facet_distance_mm);
  EXPECT_EQ(refined.stats.junction_edges_unlocated, 0);
}

}  // namespace
}  // namespace volmesh

namespace volmesh {
namespace {

// Thin and cut structures of a label map at sizes like the command's defaults (facet size 1.5 voxels,
// distance 1): a spherical shell two voxels thick stays one shell (no hole punched through: Euler
// characteristic 4, two spheres), and a block cut by the image's border is closed by the background
// around the image (one sphere-like surface).
TEST(ThinStructures, AShellTwoVoxelsThickAndABlockAtTheBorderKeepTheirTopology) {
  ImageGeometry g;
  g.size = {40, 40, 40};
  g.spacing_mm = {0.9, 0.9, 1.1};
  g.direction = rotation({1, 1, 0}, 0.3);
  const Volume image = test::label_image(g, [](std::int64_t i, std::int64_t j, std::int64_t k) {
    if (i < 6 && j >= 10 && j < 30 && k >= 10 && k < 30) return 2;  // touches the border i = 0
    const double r = norm(Vec3{double(i) - 24, double(j) - 19.5, double(k) - 19.5});
    return r >= 10 && r < 12 ? 1 : 0;
  });
  const LabelOracle oracle(image, {}, "thin");
  RefineCriteria c;
  c.facet_size_mm = 1.5;
  c.facet_distance_mm = 1.1;
  c.cell_size_mm = 2.2;
  c.min_size_mm = 0.09;
  c.boundary_sliver_angle_deg = 10;
  Refinement refined = refine(oracle, c);
  fix_manifold(refined.complex);
  pump(refined.complex, PumpCriteria{});
  const MeshCheck check = check_mesh(refined.complex.to_mesh());
  EXPECT_TRUE(check.ok()) << (check.findings.empty() ? "" : check.findings.front());
  ASSERT_EQ(check.labels.size(), 2u);
  EXPECT_EQ(check.labels.at(1).components, 1);
  EXPECT_EQ(check.labels.at(1).euler_characteristic, 4);
  EXPECT_EQ(check.labels.at(2).components, 1);
  EXPECT_EQ(check.labels.at(2).euler_characteristic, 2);
}

// --- Threads: refinement and pumping run in batches whose result does not depend on the thread count.

// The same mesh, to the bit: points, tets, labels, faces, and the same counts of what refinement and
// pumping did.
void expect_same_meshes(const Meshed& a, const Meshed& b, const std::string& what) {
  ASSERT_EQ(a.mesh.points.size(), b.mesh.points.size()) << what;
  ASSERT_EQ(a.mesh.tets.size(), b.mesh.tets.size()) << what;
  ASSERT_EQ(a.mesh.faces.size(), b.mesh.faces.size()) << what;
  EXPECT_TRUE(a.mesh.points == b.mesh.points) << what;  // exact doubles
  for (std::size_t t = 0; t < a.mesh.tets.size(); ++t) {
    ASSERT_EQ(a.mesh.tets[t].v, b.mesh.tets[t].v) << what << ", tet " << t;
    ASSERT_EQ(a.mesh.tets[t].label, b.mesh.tets[t].label) << what << ", tet " << t;
  }
  for (std::size_t f = 0; f < a.mesh.faces.size(); ++f) {
    ASSERT_EQ(a.mesh.faces[f].v, b.mesh.faces[f].v) << what << ", face " << f;
    ASSERT_EQ(a.mesh.faces[f].inside, b.mesh.faces[f].inside) << what << ", face " << f;
    ASSERT_EQ(a.mesh.faces[f].outside, b.mesh.faces[f].outside) << what << ", face " << f;
  }
  EXPECT_EQ(a.stats.vertices, b.stats.vertices) << what;
  EXPECT_EQ(a.stats.insertions_r2, b.stats.insertions_r2) << what;
  EXPECT_EQ(a.stats.insertions_r31, b.stats.insertions_r31) << what;
  EXPECT_EQ(a.stats.insertions_r32, b.stats.insertions_r32) << what;
  ASSERT_EQ(a.pump.has_value(), b.pump.has_value()) << what;
  if (a.pump) {
    EXPECT_EQ(a.pump->pumped, b.pump->pumped) << what;
    EXPECT_EQ(a.pump->slivers_after, b.pump->slivers_after) << what;
  }
}

void expect_same_for_one_two_and_four_threads(const Oracle& oracle, const RefineCriteria& c) {
  const Meshed one = mesh_with(oracle, c, PumpCriteria{}, null_reporter(), 1);
  ASSERT_GT(one.mesh.tets.size(), 1000u);  // enough batches to interleave
  for (const int threads : {2, 4}) expect_same_meshes(one, mesh_with(oracle, c, PumpCriteria{}, null_reporter(), threads), std::to_string(threads) + " threads");
}

TEST(Threads, SphereIsTheSameForOneTwoAndFourThreads) { expect_same_for_one_two_and_four_threads(make_sphere({1, 2, 3}, 10), criteria(1.5)); }

TEST(Threads, NestedLabelsAreTheSameForOneTwoAndFourThreads) {
  expect_same_for_one_two_and_four_threads(make_nested_spheres({0, 0, 0}, 4, 7, 10), criteria(1.2));
}

TEST(Threads, LiverIsTheSameForOneTwoAndFourThreads) { expect_same_for_one_two_and_four_threads(liver_oracle(), coarse_liver_criteria()); }

TEST(Threads, FiftyBallsAreTheSameForOneTwoAndFourThreads) {
  ImageGeometry g;
  g.size = {56, 56, 56};
  const LabelOracle oracle(test::ball_label_image(g, test::random_balls({17, 6, 50, 2, 3.5, 3}), false), {}, "balls");
  RefineCriteria c = criteria(1.0);
  c.facet_distance_mm = 0.3;
  expect_same_for_one_two_and_four_threads(oracle, c);
}

// What the sequential tests assert of a refined mesh holds with 2 and 4 threads too: valid, the criteria
// met on termination, the topology of the shapes.
TEST(Threads, InvariantsHoldWithTwoAndFourThreads) {
  for (const int threads : {2, 4}) {
    const RefineCriteria c = criteria(1.5);
    const Meshed sphere = mesh_with(make_sphere({1, 2, 3}, 10), c, std::nullopt, null_reporter(), threads);
    expect_valid_and_within_criteria(sphere, c);
    EXPECT_EQ(check_mesh(sphere.mesh).labels.at(1).euler_characteristic, 2) << threads << " threads";

    const RefineCriteria ct = criteria(1.2);
    const Meshed torus = mesh_with(make_torus({0, 0, 0}, 6, 2.5), ct, std::nullopt, null_reporter(), threads);
    expect_valid_and_within_criteria(torus, ct);
    EXPECT_EQ(check_mesh(torus.mesh).labels.at(1).euler_characteristic, 0) << threads << " threads";

    const Meshed nested = mesh_with(make_nested_spheres({0, 0, 0}, 4, 7, 10), c, PumpCriteria{}, null_reporter(), threads);
    const MeshCheck check = check_mesh(nested.mesh);
    EXPECT_TRUE(check.ok()) << (check.findings.empty() ? "" : check.findings.front());
    ASSERT_EQ(check.labels.size(), 3u);
    EXPECT_EQ(check.labels.at(1).euler_characteristic, 2) << threads << " threads";
    EXPECT_EQ(check.labels.at(2).euler_characteristic, 4) << threads << " threads";
    EXPECT_EQ(check.labels.at(3).euler_characteristic, 4) << threads << " threads";
    EXPECT_GE(nested.pump->min_quality_after, nested.pump->min_quality_before) << threads << " threads";
  }
}

// Cancelled in the middle of a run (not before it starts), refinement and pumping stop with Cancelled on
// 4 threads, the other threads included.
TEST(Threads, CancellationStopsAParallelRun) {
  struct CancelLater : Reporter {
    explicit CancelLater(std::string_view stage) : stage(stage) {}
    std::string stage;
    mutable int asked = 0;
    bool started = false;
    void progress(std::string_view s, double, std::string_view) override { started = started || s == stage; }
    bool cancel_requested() const override { return started && ++asked > 0; }
  };
  for (const char* stage : {"refine", "pump"}) {
    CancelLater cancel(stage);
    try {
      mesh_with(make_sphere({0, 0, 0}, 10), criteria(0.7), PumpCriteria{}, cancel, 4);
      FAIL() << stage << ": not cancelled";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::Cancelled) << stage;
      EXPECT_NE(std::string(e.what()).find(stage), std::string::npos) << e.what();
      EXPECT_EQ(cancel.asked, 1) << stage;  // the first check after the stage's first progress report
    }
  }
}

// The vertex limit stops a parallel run at the limit, not past it (a batch is cut to the room left), with
// the same mesh as one thread; so does the pumping time limit.
TEST(Threads, LimitsStopAParallelRunCleanly) {
  RefineCriteria c = criteria(0.3);
  c.max_vertices = 2000;
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 5);
  const Meshed one = mesh_with(sphere, c, std::nullopt, null_reporter(), 1);
  const Meshed four = mesh_with(sphere, c, std::nullopt, null_reporter(), 4);
  EXPECT_TRUE(four.stats.hit_max_vertices);
  EXPECT_LE(four.stats.vertices, 2000);
  EXPECT_GE(four.stats.vertices, 2000 - 64);  // within one batch of it
  expect_same_meshes(one, four, "max_vertices");
  EXPECT_TRUE(check_mesh(four.mesh).ok());

  Refinement refined = refine(make_sphere({0, 0, 0}, 8), criteria(0.8), null_reporter(), 4);
  PumpCriteria pc;
  pc.target = 40;  // unreachable: it runs until the limit
  pc.time_limit_s = 0.05;
  const PumpResult r = pump(refined.complex, pc, null_reporter(), {}, 4);
  EXPECT_EQ(r.stopped_by, PumpStop::TimeLimit);
  EXPECT_LT(r.seconds, 2.0);
  EXPECT_TRUE(refined.complex.is_valid());
}

// Twenty runs on four threads (more than this machine's cores: the threads interleave differently each
// time) give one mesh.
TEST(Threads, TwentyParallelRunsGiveOneMesh) {
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 5);
  const RefineCriteria c = criteria(0.9);
  const Meshed first = mesh_with(sphere, c, PumpCriteria{}, null_reporter(), 4);
  ASSERT_GT(first.mesh.tets.size(), 2000u);
  for (int run = 1; run < 20; ++run) expect_same_meshes(first, mesh_with(sphere, c, PumpCriteria{}, null_reporter(), 4), "run " + std::to_string(run));
}

}  // namespace
}  // namespace volmesh
