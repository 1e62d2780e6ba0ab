// Vertex perturbation (perturb.hpp): connectivity and labels unchanged, the minimum dihedral angle never
// lower, moved surface vertices still on the true surface, junction vertices where they were.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <set>
#include <string>

#include "pipeline_order.hpp"
#include "volmesh/core/error.hpp"
#include "volmesh/image/io.hpp"
#include "volmesh/mesh/check.hpp"
#include "volmesh/mesh/quality.hpp"
#include "volmesh/mesher/manifold.hpp"
#include "volmesh/mesher/perturb.hpp"
#include "volmesh/mesher/pump.hpp"
#include "volmesh/mesher/refine.hpp"
#include "volmesh/oracle/analytic.hpp"
#include "volmesh/oracle/label_oracle.hpp"

namespace volmesh {
namespace {

using test::criteria;
using test::refined_and_pumped;

// The vertices of the boundary and interface triangles.
std::vector<char> surface_vertices(const TetMesh& mesh) {
  std::vector<char> on_surface(mesh.points.size(), 0);
  for (const Face& f : mesh.faces)
    for (VertexId v : f.v) on_surface[v] = 1;
  return on_surface;
}

// 0 where a label map's oracle changes label within a hair of grid point `p` (p is on a surface), else 1.
double off_label_surface(const Oracle& oracle, Vec3 p) {
  for (const Vec3 d : {Vec3{1e-7, 0, 0}, Vec3{0, 1e-7, 0}, Vec3{0, 0, 1e-7}, Vec3{1e-7, 1e-7, 1e-7}})
    if (oracle.subdomain_at(p + d) != oracle.subdomain_at(p - 1.0 * d)) return 0.0;
  return 1.0;
}

// The bundled liver, and coarse criteria that mesh it in about a second.
LabelOracle liver_oracle() { return LabelOracle(read_volume(std::string(VOLMESH_TESTDATA_DIR) + "/liver.inr.gz"), {}, "liver"); }
RefineCriteria coarse_liver_criteria() {
  RefineCriteria c;
  c.facet_size_mm = 6;
  c.facet_distance_mm = 2;
  c.cell_size_mm = 8;
  c.radius_edge = 3;
  return c;
}

bool same_connectivity(const TetMesh& a, const TetMesh& b) {
  if (a.points.size() != b.points.size() || a.tets.size() != b.tets.size() || a.faces.size() != b.faces.size()) return false;
  for (std::size_t i = 0; i < a.tets.size(); ++i)
    if (a.tets[i].v != b.tets[i].v || a.tets[i].label != b.tets[i].label) return false;
  for (std::size_t i = 0; i < a.faces.size(); ++i)
    if (a.faces[i].v != b.faces[i].v || a.faces[i].inside != b.faces[i].inside || a.faces[i].outside != b.faces[i].outside) return false;
  return true;
}

// Perturbs a copy of `mesh` and checks what every perturbation must keep. `surface_error(p)`: distance of a
// point to the true surface, for the vertices that moved and are on a surface.
PerturbResult expect_perturbation_keeps_the_mesh(const TetMesh& mesh, const Oracle& oracle, const std::function<double(Vec3)>& surface_error,
                                                 double facet_distance_mm) {
  TetMesh moved = mesh;
  PerturbCriteria pc;
  pc.facet_distance_mm = facet_distance_mm;
  pc.contract_ratio = pc.worst_contract_ratio = 0;  // the moves alone: vertex numbering kept
  const PerturbResult r = perturb(moved, oracle, pc);
  EXPECT_EQ(r.edges_contracted, 0);
  EXPECT_TRUE(same_connectivity(mesh, moved)) << "tets, faces or labels changed";
  const MeshCheck before = check_mesh(mesh), after = check_mesh(moved);
  EXPECT_TRUE(after.ok()) << (after.findings.empty() ? "" : after.findings.front());
  EXPECT_EQ(after.inverted_tets, 0);
  for (const auto& [label, t] : before.labels) {
    EXPECT_EQ(after.labels.at(label).euler_characteristic, t.euler_characteristic) << "label " << label;
    EXPECT_EQ(after.labels.at(label).components, t.components) << "label " << label;
    // Surface vertices slide on the true surface, so a label's volume changes only by what its chords cut
    // off the surface: 1%, or for a component of a few voxels (the liver's label 84: 2 voxels) a fiftieth of
    // its area times the facet distance, the chords' deviation bound.
    const double tolerance = std::max(0.01 * t.volume_mm3, 0.02 * t.boundary_area_mm2 * facet_distance_mm);
    EXPECT_NEAR(after.labels.at(label).volume_mm3, t.volume_mm3, tolerance) << "label " << label;
  }
  const QualityReport q0 = quality_report(mesh), q1 = quality_report(moved);
  EXPECT_GE(q1.min_dihedral_deg, q0.min_dihedral_deg);
  EXPECT_NEAR(r.min_dihedral_before_deg, q0.min_dihedral_deg, 1e-9);
  EXPECT_NEAR(r.min_dihedral_after_deg, q1.min_dihedral_deg, 1e-9);
  EXPECT_LE(r.slivers_after, r.slivers_before);
  const std::vector<char> on_surface = surface_vertices(mesh);
  std::int64_t moved_count = 0;
  double displacement = 0;
  for (VertexId v = 0; v < mesh.points.size(); ++v) {
    if (mesh.points[v] == moved.points[v]) continue;
    ++moved_count;
    displacement = std::max(displacement, norm(moved.points[v] - mesh.points[v]));
    if (on_surface[v]) {
      EXPECT_LT(surface_error(moved.points[v]), 1e-6) << "vertex " << v << " left the surface";
    }
  }
  EXPECT_EQ(moved_count, r.vertices_moved);
  EXPECT_DOUBLE_EQ(displacement, r.max_displacement_mm);
  return r;
}

TEST(Perturb, SphereLosesSliversAndKeepsItsSurface) {
  const AnalyticOracle sphere = make_sphere({1, 2, 3}, 10);
  // Which slivers pumping leaves, and whether any has a surface vertex, changes with the smallest change in
  // the refinement (at 1.4 mm one build left 11 slivers with 5 surface moves, the next none on the surface);
  // so several sizes, each perturbed with the same guarantees, those with slivers left losing some, and
  // surface moves among them all, so both kinds of move are tried.
  std::int64_t with_slivers = 0, surface_moves = 0;
  for (const double size_mm : {1.3, 1.4, 1.5, 1.6}) {
    SCOPED_TRACE(size_mm);
    const RefineCriteria c = criteria(size_mm);
    const TetMesh mesh = refined_and_pumped(sphere, c);
    const PerturbResult r = expect_perturbation_keeps_the_mesh(
        mesh, sphere,
        [](Vec3 p) {
          return std::abs(norm(p - Vec3{1, 2, 3}) - 10);
        },
        c.facet_distance_mm);
    if (r.slivers_before == 0) continue;
    ++with_slivers;
    EXPECT_LT(r.slivers_after, r.slivers_before);
    EXPECT_GT(r.min_dihedral_after_deg, r.min_dihedral_before_deg);
    surface_moves += r.surface_vertices_moved;
  }
  EXPECT_GE(with_slivers, 2);
  EXPECT_GT(surface_moves, 0);
}

TEST(Perturb, NestedLabelsKeepTheirInterfaces) {
  const AnalyticOracle nested = make_nested_spheres({0, 0, 0}, 4, 7, 10);
  const RefineCriteria c = criteria(1.5);
  const auto nearest_sphere = [](Vec3 p) { return std::min({std::abs(norm(p) - 4), std::abs(norm(p) - 7), std::abs(norm(p) - 10)}); };
  const PerturbResult r = expect_perturbation_keeps_the_mesh(refined_and_pumped(nested, c), nested, nearest_sphere, c.facet_distance_mm);
  EXPECT_LT(r.slivers_after, r.slivers_before);
}

TEST(Perturb, LiverKeepsItsInterfaces) {
  const LabelOracle liver = liver_oracle();
  RefineCriteria c = coarse_liver_criteria();
  c.boundary_sliver_angle_deg = 10;
  // The liver's grid frame is the world (INR: no origin, no direction).
  const auto off_surface = [&liver](Vec3 p) { return off_label_surface(liver, p); };
  const PerturbResult r = expect_perturbation_keeps_the_mesh(refined_and_pumped(liver, c), liver, off_surface, c.facet_distance_mm);
  EXPECT_LT(r.slivers_after, r.slivers_before);
  EXPECT_GT(r.min_dihedral_after_deg, r.min_dihedral_before_deg);
}

// An image rotated, anisotropic and offset (the oracle's grid frame is not the world): two labels, a
// ball in a box; moved surface vertices must still be on the surface, found through the image geometry.
TEST(Perturb, RotatedAnisotropicImageKeepsItsSurfaces) {
  ImageGeometry g;
  g.size = {30, 26, 22};
  g.spacing_mm = {0.8, 1.0, 1.3};
  g.origin_mm = {10, -5, 3};
  g.direction = rotation({1, 2, 3}, 0.4);
  std::vector<std::uint8_t> v(static_cast<std::size_t>(g.voxel_count()), 0);
  std::size_t n = 0;
  for (std::int64_t k = 0; k < g.size[2]; ++k)
    for (std::int64_t j = 0; j < g.size[1]; ++j)
      for (std::int64_t i = 0; i < g.size[0]; ++i, ++n) {
        const Vec3 x{0.8 * (i - 15.0), 1.0 * (j - 13.0), 1.3 * (k - 11.0)};
        if (norm(x) < 6)
          v[n] = 2;
        else if (std::abs(x.x) < 10 && std::abs(x.y) < 9 && std::abs(x.z) < 11)
          v[n] = 1;
      }
  const LabelOracle oracle(Volume(g, std::move(v)), {}, "rotated");
  RefineCriteria c = criteria(2);
  c.min_size_mm = 0.1;
  const auto off_surface = [&](Vec3 world) {
    const Vec3 index = g.world_to_index(world);
    return off_label_surface(oracle, {index.x * 0.8, index.y * 1.0, index.z * 1.3});
  };
  const PerturbResult r = expect_perturbation_keeps_the_mesh(refined_and_pumped(oracle, c), oracle, off_surface, c.facet_distance_mm);
  EXPECT_GT(r.surface_vertices_moved, 0);
  EXPECT_GT(r.min_dihedral_after_deg, r.min_dihedral_before_deg);
}

TEST(Perturb, JunctionVerticesStayWhereTheyAre) {
  // A ball cut by the planes x = 0 and y = 0 into four labels: three or four labels meet along the z axis
  // and the quarter circles.
  const AnalyticOracle ball({{[](Vec3 p) { return dot(p, p) - 64; }, 2}, {[](Vec3 p) { return p.x; }, 1}, {[](Vec3 p) { return p.y; }, 1}},
                            [](const std::vector<bool>& in) { return in[0] ? (in[1] ? (in[2] ? 1 : 2) : (in[2] ? 3 : 4)) : 0; },
                            {{-9, -9, -9}, {9, 9, 9}}, {1, 2, 3, 4});
  const RefineCriteria c = criteria(1.5);
  const TetMesh mesh = refined_and_pumped(ball, c);
  TetMesh moved = mesh;
  const PerturbResult r = perturb(moved, ball);
  EXPECT_GT(r.fixed_vertices, 0);
  EXPECT_GT(r.vertices_moved, 0);
  std::vector<std::set<MeshLabel>> labels(mesh.points.size());
  for (const Face& f : mesh.faces)
    for (VertexId v : f.v) labels[v].insert({f.inside, f.outside});
  std::int64_t junction = 0;
  for (VertexId v = 0; v < mesh.points.size(); ++v) {
    if (labels[v].size() < 3) continue;
    ++junction;
    EXPECT_TRUE(moved.points[v] == mesh.points[v]) << "junction vertex " << v << " moved";
  }
  EXPECT_GT(junction, 0);
  EXPECT_TRUE(check_mesh(moved).ok());
  EXPECT_GE(quality_report(moved).min_dihedral_deg, quality_report(mesh).min_dihedral_deg);
}

// A cube inscribed in a sphere, split into 12 tets from one interior vertex that sits a hair above the
// bottom face: the two tets on that face are flat. Moving the interior vertex is the only fix (the
// corners are on the sphere, which is the surface).
TetMesh cube_with_a_flat_fan() {
  TetMesh m;
  for (int k = 0; k < 8; ++k) m.points.push_back({k & 1 ? 1.0 : -1.0, k & 2 ? 1.0 : -1.0, k & 4 ? 1.0 : -1.0});
  m.points.push_back({0.1, -0.05, -0.999});
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};  // outward
  for (const auto& q : quads)
    for (const auto& tri : {std::array<int, 3>{q[0], q[1], q[2]}, std::array<int, 3>{q[0], q[2], q[3]}}) {
      Tet t;
      // With (a, b, c) outward and point 8 inside, (8, a, b, c) is positive.
      t.v = {8, static_cast<VertexId>(tri[0]), static_cast<VertexId>(tri[1]), static_cast<VertexId>(tri[2])};
      t.label = 1;
      m.tets.push_back(t);
    }
  m.faces = derive_faces(m);
  return m;
}

TEST(Perturb, MovesTheInteriorVertexOfAHandBuiltSliver) {
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, std::sqrt(3.0));
  TetMesh mesh = cube_with_a_flat_fan();
  const MeshCheck check = check_mesh(mesh);
  ASSERT_TRUE(check.ok()) << (check.findings.empty() ? "" : check.findings.front());
  ASSERT_LT(quality_report(mesh).min_dihedral_deg, 1);
  const PerturbResult r = expect_perturbation_keeps_the_mesh(
      mesh, sphere, [](Vec3 p) { return std::abs(norm(p) - std::sqrt(3.0)); }, 0);
  EXPECT_GE(r.vertices_moved, 1);
  EXPECT_GT(r.min_dihedral_after_deg, 15);
  EXPECT_EQ(r.stopped_by, PerturbStop::Target);
}

// Splits tet `t` at a point a hair from its first vertex: three of the four new tets are slivers or needles
// with an edge 1e-4 of the others, that no vertex move can fix.
TetMesh with_a_near_duplicate(TetMesh mesh, std::size_t t) {
  const Tet tet = mesh.tets[t];
  const Vec3 centroid = 0.25 * (mesh.points[tet.v[0]] + mesh.points[tet.v[1]] + mesh.points[tet.v[2]] + mesh.points[tet.v[3]]);
  const Vec3 a = mesh.points[tet.v[0]];
  const VertexId e = static_cast<VertexId>(mesh.points.size());
  mesh.points.push_back(a + (1e-4 / norm(centroid - a)) * (centroid - a));
  mesh.tets.erase(mesh.tets.begin() + static_cast<std::ptrdiff_t>(t));
  for (int k = 0; k < 4; ++k) {
    Tet part = tet;
    part.v[k] = e;
    mesh.tets.push_back(part);
  }
  mesh.faces = derive_faces(mesh);
  return mesh;
}

TEST(Perturb, ContractsTheEdgeOfAVertexInsertedAHairFromAnother) {
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 8);
  const TetMesh clean = refined_and_pumped(sphere, criteria(2));
  // An interior tet, so that the new vertex and its neighbour are both inside.
  const std::vector<char> on_surface = surface_vertices(clean);
  std::size_t t = 0;
  while (on_surface[clean.tets[t].v[0]] || on_surface[clean.tets[t].v[1]] || on_surface[clean.tets[t].v[2]] || on_surface[clean.tets[t].v[3]]) ++t;
  TetMesh mesh = with_a_near_duplicate(clean, t);
  const MeshCheck before = check_mesh(mesh);
  ASSERT_TRUE(before.ok()) << (before.findings.empty() ? "" : before.findings.front());
  ASSERT_LT(quality_report(mesh).min_dihedral_deg, 0.1);
  const PerturbResult r = perturb(mesh, sphere);
  EXPECT_GE(r.edges_contracted, 1);
  EXPECT_EQ(mesh.points.size(), clean.points.size() + 1 - static_cast<std::size_t>(r.edges_contracted));
  const MeshCheck after = check_mesh(mesh);
  EXPECT_TRUE(after.ok()) << (after.findings.empty() ? "" : after.findings.front());
  EXPECT_EQ(after.labels.at(1).euler_characteristic, 2);
  EXPECT_EQ(after.labels.at(1).components, 1);
  EXPECT_NEAR(after.labels.at(1).volume_mm3, before.labels.at(1).volume_mm3, 0.01 * before.labels.at(1).volume_mm3);
  EXPECT_GE(r.min_dihedral_after_deg, quality_report(clean).min_dihedral_deg);
  EXPECT_NEAR(r.min_dihedral_after_deg, quality_report(mesh).min_dihedral_deg, 1e-9);
}

// A sliver laid flat on the outside of a sphere mesh, over two boundary faces sharing an edge: moves
// cannot fix it (kept negligible here), the flip gives it to the outside, and the surface is the sphere's
// again.
TEST(Perturb, ASliverFlatOnTheSurfaceIsFlippedAway) {
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, 8);
  const TetMesh clean = refined_and_pumped(sphere, criteria(2));
  // Two boundary faces sharing an edge (c, d): (c, d, a) and (c, d, b).
  std::map<std::pair<VertexId, VertexId>, std::vector<std::size_t>> faces_of_edge;
  for (std::size_t i = 0; i < clean.faces.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const VertexId x = clean.faces[i].v[k], y = clean.faces[i].v[(k + 1) % 3];
      faces_of_edge[{std::min(x, y), std::max(x, y)}].push_back(i);
    }
  // Not a structured binding: the lambda below captures the edge, which C++17 forbids for a binding (clang).
  const std::pair<VertexId, VertexId> edge = faces_of_edge.begin()->first;
  const std::vector<std::size_t>& two = faces_of_edge.begin()->second;
  ASSERT_EQ(two.size(), 2u);
  const auto third = [&](const Face& f) {
    for (VertexId v : f.v)
      if (v != edge.first && v != edge.second) return v;
    return f.v[0];
  };
  const VertexId a = third(clean.faces[two[0]]), b = third(clean.faces[two[1]]), c = edge.first, d = edge.second;
  TetMesh mesh = clean;
  Tet sliver;
  sliver.v = {a, b, c, d};
  sliver.label = 1;
  if (orientation(mesh.points[a], mesh.points[b], mesh.points[c], mesh.points[d]) < 0) std::swap(sliver.v[2], sliver.v[3]);
  mesh.tets.push_back(sliver);
  mesh.faces = derive_faces(mesh);
  const MeshCheck before = check_mesh(mesh);
  ASSERT_TRUE(before.ok()) << (before.findings.empty() ? "" : before.findings.front());
  const Vec3 q[4] = {mesh.points[sliver.v[0]], mesh.points[sliver.v[1]], mesh.points[sliver.v[2]], mesh.points[sliver.v[3]]};
  const double sliver_deg = tet_quality(q[0], q[1], q[2], q[3]).min_dihedral_deg;
  PerturbCriteria pc;
  pc.target_deg = std::max(15.0, sliver_deg + 1);
  pc.max_step = 1e-9;  // no move can gain 1%
  pc.contract_ratio = pc.worst_contract_ratio = 0;
  const PerturbResult r = perturb(mesh, sphere, pc);
  EXPECT_EQ(r.vertices_moved, 0);
  EXPECT_GE(r.boundary_slivers_flipped, 1);
  const MeshCheck after = check_mesh(mesh);
  EXPECT_TRUE(after.ok()) << (after.findings.empty() ? "" : after.findings.front());
  EXPECT_EQ(after.labels.at(1).euler_characteristic, 2);
  EXPECT_EQ(after.labels.at(1).components, 1);
  for (const Tet& t : mesh.tets) {
    std::array<Vec3, 4> corners;
    for (int k = 0; k < 4; ++k) corners[k] = mesh.points[t.v[k]];
    int shared = 0;
    for (const Vec3& p : corners) shared += p == q[0] || p == q[1] || p == q[2] || p == q[3];
    EXPECT_LT(shared, 4) << "the sliver is still there";
  }
}

// With contraction on (the default), on the liver: every label keeps its topology, and the mesh its validity.
TEST(Perturb, ContractionKeepsEveryLabelsTopologyOnTheLiver) {
  const LabelOracle liver = liver_oracle();
  RefineCriteria c;
  c.facet_size_mm = 3;
  c.facet_distance_mm = 1;
  c.cell_size_mm = 5;
  c.radius_edge = 3;
  c.boundary_sliver_angle_deg = 10;
  const TetMesh mesh = refined_and_pumped(liver, c);
  TetMesh done = mesh;
  PerturbCriteria pc;
  pc.facet_distance_mm = c.facet_distance_mm;
  const PerturbResult r = perturb(done, liver, pc);
  EXPECT_EQ(done.points.size(), mesh.points.size() - static_cast<std::size_t>(r.edges_contracted));
  const MeshCheck before = check_mesh(mesh), after = check_mesh(done);
  EXPECT_TRUE(after.ok()) << (after.findings.empty() ? "" : after.findings.front());
  for (const auto& [label, t] : before.labels) {
    EXPECT_EQ(after.labels.at(label).euler_characteristic, t.euler_characteristic) << "label " << label;
    EXPECT_EQ(after.labels.at(label).components, t.components) << "label " << label;
  }
  EXPECT_GE(r.min_dihedral_after_deg, r.min_dihedral_before_deg);
  EXPECT_LT(r.slivers_after, r.slivers_before);
}

TEST(Perturb, IsDeterministic) {
  const LabelOracle liver = liver_oracle();
  const TetMesh mesh = refined_and_pumped(liver, coarse_liver_criteria());
  TetMesh a = mesh, b = mesh;
  perturb(a, liver);
  perturb(b, liver);
  EXPECT_TRUE(a.points == b.points);
  ASSERT_EQ(a.tets.size(), b.tets.size());
  for (std::size_t i = 0; i < a.tets.size(); ++i) EXPECT_EQ(a.tets[i].v, b.tets[i].v);
}

TEST(Perturb, CancellationStopsItWithAValidMesh) {
  struct Cancel : Reporter {
    bool cancel_requested() const override { return true; }
  } cancel;
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, std::sqrt(3.0));
  TetMesh mesh = cube_with_a_flat_fan();
  try {
    perturb(mesh, sphere, PerturbCriteria{}, cancel);
    FAIL() << "not cancelled";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Cancelled);
    EXPECT_NE(std::string(e.what()).find("perturb"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(check_mesh(mesh).ok());
}

TEST(Perturb, BadCriteriaAreRefusedNamingTheField) {
  const AnalyticOracle sphere = make_sphere({0, 0, 0}, std::sqrt(3.0));
  TetMesh mesh = cube_with_a_flat_fan();
  const auto refused = [&](const PerturbCriteria& pc) {
    try {
      perturb(mesh, sphere, pc);
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
      return e.parameter();
    }
    return std::string("accepted");
  };
  const auto with = [](const std::function<void(PerturbCriteria&)>& change) {
    PerturbCriteria pc;
    change(pc);
    return pc;
  };
  EXPECT_EQ(refused(with([](PerturbCriteria& pc) { pc.target_deg = 0; })), "target_deg");
  EXPECT_EQ(refused(with([](PerturbCriteria& pc) { pc.target_deg = 75; })), "target_deg");
  EXPECT_EQ(refused(with([](PerturbCriteria& pc) { pc.max_passes = 0; })), "max_passes");
  EXPECT_EQ(refused(with([](PerturbCriteria& pc) { pc.max_step = 1; })), "max_step");
  EXPECT_EQ(refused(with([](PerturbCriteria& pc) { pc.facet_distance_mm = -1; })), "facet_distance_mm");
  EXPECT_EQ(refused(with([](PerturbCriteria& pc) { pc.contract_ratio = 1; })), "contract_ratio");
  EXPECT_EQ(refused(with([](PerturbCriteria& pc) { pc.worst_contract_ratio = -0.1; })), "worst_contract_ratio");
  EXPECT_EQ(refused(with([](PerturbCriteria& pc) { pc.time_limit_s = std::nan(""); })), "time_limit_s");
  EXPECT_TRUE(mesh.points == cube_with_a_flat_fan().points) << "a refused call moved vertices";
}

}  // namespace
}  // namespace volmesh
