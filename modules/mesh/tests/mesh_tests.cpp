#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>
#include <map>
#include <set>

#include "volmesh/core/error.hpp"
#include "volmesh/mesh/check.hpp"
#include "volmesh/mesh/primitives.hpp"
#include "volmesh/mesh/quadratic.hpp"
#include "volmesh/mesh/quality.hpp"
#include "volmesh/mesh/surface_topology.hpp"
#include "volmesh/mesh/tissue_surface.hpp"

namespace volmesh {
namespace {

TetMesh two_label_box() {
  return make_box_mesh({0, 0, 0}, {2, 1, 1}, {8, 4, 4}, [](Vec3 c) { return c.x < 1 ? 3 : 7; });
}

TEST(Quality, RegularTetrahedron) {
  const Vec3 a{1, 1, 1}, b{1, -1, -1}, c{-1, 1, -1}, d{-1, -1, 1};
  const TetQuality q = orientation(a, b, c, d) > 0 ? tet_quality(a, b, c, d) : tet_quality(a, b, d, c);
  EXPECT_NEAR(q.min_dihedral_deg, std::acos(1.0 / 3) * 180 / kPi, 1e-9);  // 70.53 degrees
  EXPECT_NEAR(q.max_dihedral_deg, q.min_dihedral_deg, 1e-9);
  EXPECT_NEAR(q.radius_ratio, 1.0 / 3, 1e-12);
  EXPECT_NEAR(q.radius_edge, std::sqrt(6.0) / 4, 1e-12);
}

TEST(Quality, SliverHasTinyAndHugeDihedralsAndNoRadiusRatio) {
  // Four nearly coplanar points around a square: the classic sliver.
  const TetQuality q = tet_quality({0, 0, 0}, {1, 0, 0.01}, {1, 1, 0}, {0, 1, 0.01});
  const TetQuality r = q.min_dihedral_deg > 0 ? q : tet_quality({0, 0, 0}, {1, 0, 0.01}, {0, 1, 0.01}, {1, 1, 0});
  EXPECT_LT(r.min_dihedral_deg, 3);
  EXPECT_GT(r.max_dihedral_deg, 175);
  EXPECT_LT(r.radius_ratio, 0.02);
}

TEST(Quality, MinDihedralAloneIsTetQualitysToTheBit) {
  // The passes that need only the smallest angle (pumping, the boundary-sliver rule) must decide as the
  // full measure would: the same bits, on well-shaped, flat, degenerate and inverted tets.
  std::uint64_t state = 12345;
  const auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
  };
  std::vector<std::array<Vec3, 4>> tets = {{{{0, 0, 0}, {1, 0, 0.01}, {1, 1, 0}, {0, 1, 0.01}}},
                                           {{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}}},  // a face of zero area
                                           {{{0, 0, 0}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}};
  for (int k = 0; k < 1000; ++k) tets.push_back({{{next(), next(), next()}, {next(), next(), next()}, {next(), next(), next()}, {next(), next(), 1e-3 * next()}}});
  for (const auto& t : tets) {
    const double alone = min_dihedral_deg(t[0], t[1], t[2], t[3]), full = tet_quality(t[0], t[1], t[2], t[3]).min_dihedral_deg;
    EXPECT_TRUE(alone == full || (std::isnan(alone) && std::isnan(full))) << alone << " " << full;
  }
}

TEST(BoxMesh, IsValidWithTwoClosedLabels) {
  const TetMesh mesh = two_label_box();
  EXPECT_EQ(mesh.tets.size(), 8u * 4 * 4 * 6);
  const MeshCheck check = check_mesh(mesh);
  EXPECT_TRUE(check.ok()) << (check.findings.empty() ? "" : check.findings.front());
  ASSERT_EQ(check.labels.size(), 2u);
  for (const auto& [label, topology] : check.labels) {
    EXPECT_EQ(topology.components, 1) << label;
    EXPECT_EQ(topology.surface_components, 1) << label;
    EXPECT_EQ(topology.euler_characteristic, 2) << label;  // a closed sphere-like surface
    EXPECT_NEAR(topology.volume_mm3, 1.0, 1e-12) << label;
    EXPECT_NEAR(topology.boundary_area_mm2, 6.0, 1e-12) << label;
  }
  EXPECT_EQ(face_label_pairs(mesh), (std::vector<std::array<MeshLabel, 2>>{{3, 0}, {3, 7}, {7, 0}}));
  // Interface normals point from 3 (x < 1) into 7.
  for (const Face& f : mesh.faces)
    if (f.outside == 7) {
      const Vec3 n = cross(mesh.points[f.v[1]] - mesh.points[f.v[0]], mesh.points[f.v[2]] - mesh.points[f.v[0]]);
      EXPECT_GT(n.x, 0);
    }
}

TEST(BallMesh, BoundaryOnTheSphereAndVolumeClose) {
  const Vec3 c{10, -4, 2};
  const TetMesh ball = make_ball_mesh(c, 5, 10);
  const MeshCheck check = check_mesh(ball);
  EXPECT_TRUE(check.ok()) << (check.findings.empty() ? "" : check.findings.front());
  EXPECT_EQ(check.labels.at(1).euler_characteristic, 2);
  EXPECT_NEAR(check.labels.at(1).volume_mm3, 4.0 / 3 * kPi * 125, 0.03 * 4.0 / 3 * kPi * 125);
  const DistanceStats d = boundary_distance(ball, [&](Vec3 p) { return norm(p - c) - 5; });
  EXPECT_GT(d.samples, 0);
  EXPECT_LT(d.max_mm, 0.2);  // chords of a 5 mm sphere at this resolution
  for (const Face& f : ball.faces)
    for (VertexId v : f.v) EXPECT_NEAR(norm(ball.points[v] - c), 5, 1e-12);
  const QualityReport q = quality_report(ball);
  EXPECT_EQ(q.tets, static_cast<std::int64_t>(ball.tets.size()));
  // The cube-to-sphere map flattens the tets at the cube's corners: measured 2.4 degrees at n = 10.
  EXPECT_GT(q.min_dihedral_deg, 1);
  std::int64_t total = 0;
  for (auto n : q.radius_ratio.counts) total += n;
  EXPECT_EQ(total, q.tets);
}

// Issue 15, row 15: a cancel during the check (seconds on a large mesh, after the last mesher stage) waited
// for all of it. The check polls the reporter and reports its progress.
// The volume a closed, outward-oriented triangle surface encloses (the divergence theorem): the tissue's.
double enclosed_volume(const TissueSurface& s) {
  double six_v = 0;
  for (const auto& t : s.triangles) six_v += dot(s.points[t[0]], cross(s.points[t[1]], s.points[t[2]]));
  return six_v / 6;
}

std::vector<SurfaceTriangle> keyed(const TissueSurface& s) {
  std::vector<SurfaceTriangle> triangles;
  for (const auto& t : s.triangles) triangles.push_back({s.mesh_vertex[t[0]], s.mesh_vertex[t[1]], s.mesh_vertex[t[2]]});
  return triangles;
}

// Euler characteristic V - E + F of a triangle surface.
int euler_characteristic(const TissueSurface& s) {
  std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
  for (const auto& t : s.triangles)
    for (int k = 0; k < 3; ++k) edges.insert({std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3])});
  return static_cast<int>(s.points.size()) - static_cast<int>(edges.size()) + static_cast<int>(s.triangles.size());
}

TEST(TissueSurface, EachTissueOfTheBoxIsClosedOutwardAndEnclosesItsVolume) {
  const TetMesh mesh = two_label_box();
  std::map<MeshLabel, TissueSurface> surfaces;
  for (const MeshLabel label : {3, 7}) {
    const TissueSurface s = tissue_surface(mesh, label);
    EXPECT_TRUE(nonmanifold_edges(keyed(s)).empty()) << label;
    EXPECT_TRUE(pinched_vertices(keyed(s)).empty()) << label;
    EXPECT_EQ(euler_characteristic(s), 2) << label;
    // Outward: a positive enclosed volume, and it is the tissue's (1 mm^3 each).
    EXPECT_NEAR(enclosed_volume(s), 1.0, 1e-12) << label;
    for (std::size_t i = 0; i < s.points.size(); ++i) EXPECT_EQ(s.points[i], mesh.points[s.mesh_vertex[i]]);
    surfaces.emplace(label, s);
  }
  // The interface x = 1 is in both, with the same mesh vertices and opposite orientations.
  std::set<SurfaceTriangle> from_3, from_7;
  const auto rotated_min_first = [](SurfaceTriangle t) {
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    return t;
  };
  for (const MeshLabel label : {3, 7}) {
    const TissueSurface& s = surfaces.at(label);
    const std::vector<SurfaceTriangle> triangles = keyed(s);
    for (std::size_t i = 0; i < triangles.size(); ++i) {
      if (s.neighbour[i] == 0) continue;
      EXPECT_EQ(s.neighbour[i], label == 3 ? 7 : 3);
      SurfaceTriangle t = triangles[i];
      if (label == 7) std::swap(t[1], t[2]);  // seen from 3
      (label == 3 ? from_3 : from_7).insert(rotated_min_first(t));
    }
  }
  EXPECT_EQ(from_3.size(), 2u * 4 * 4);  // the interface's 4 x 4 squares, two triangles each
  EXPECT_EQ(from_3, from_7);
  EXPECT_THROW(tissue_surface(mesh, 5), Error);
}

TEST(TissueSurface, BallIsOneClosedSphereAroundItsVolume) {
  const TetMesh ball = make_ball_mesh({1, -2, 3}, 5, 6);
  const TissueSurface s = tissue_surface(ball, 1);
  EXPECT_TRUE(nonmanifold_edges(keyed(s)).empty());
  EXPECT_EQ(euler_characteristic(s), 2);
  double volume = 0;
  for (const Tet& t : ball.tets) volume += signed_volume(ball, t);
  EXPECT_NEAR(enclosed_volume(s), volume, 1e-9 * volume);  // the divergence theorem: exact up to rounding
  for (const int n : s.neighbour) EXPECT_EQ(n, 0);
}

TEST(Check, PollsTheReporterForCancel) {
  struct Recording : Reporter {
    int polls_until_cancel = 1 << 30;
    mutable int polls = 0;
    double last_fraction = -1;
    bool cancel_requested() const override { return ++polls > polls_until_cancel; }
    void progress(std::string_view stage, double fraction, std::string_view) override {
      EXPECT_EQ(stage, "check");
      EXPECT_GE(fraction, last_fraction);
      last_fraction = fraction;
    }
  };
  const TetMesh ball = make_ball_mesh({0, 0, 0}, 1.0, 6);
  Recording counting;
  check_mesh(ball, counting);
  EXPECT_EQ(counting.last_fraction, 1);
  EXPECT_GE(counting.polls, 5) << "the check's passes are not polled";
  for (int k = 0; k < counting.polls; ++k) {
    Recording cancelling;
    cancelling.polls_until_cancel = k;
    try {
      check_mesh(ball, cancelling);
      ADD_FAILURE() << "cancel at poll " << k << " ignored";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::Cancelled);
    }
  }
}

TEST(Check, FindsEachDefect) {
  {
    TetMesh m = two_label_box();
    std::swap(m.tets[5].v[0], m.tets[5].v[1]);
    const MeshCheck c = check_mesh(m);
    EXPECT_EQ(c.inverted_tets, 1);
    EXPECT_FALSE(c.ok());
    ASSERT_FALSE(c.findings.empty());
    EXPECT_NE(c.findings.front().find("first: 5"), std::string::npos) << c.findings.front();
  }
  {
    TetMesh m = two_label_box();
    m.faces.pop_back();
    EXPECT_EQ(check_mesh(m).missing_faces, 1);
  }
  {
    TetMesh m = two_label_box();
    std::swap(m.faces[0].v[1], m.faces[0].v[2]);
    EXPECT_EQ(check_mesh(m).misoriented_faces, 1);
  }
  {
    TetMesh m = two_label_box();
    Face wrong = m.faces[0];
    wrong.outside = 99;  // a label change that is not there
    m.faces.push_back(wrong);
    EXPECT_EQ(check_mesh(m).spurious_faces, 1);
  }
  {
    TetMesh m = two_label_box();
    m.points.push_back({5, 5, 5});
    EXPECT_EQ(check_mesh(m).unused_vertices, 1);
  }
  {
    TetMesh m = two_label_box();
    m.tets.push_back(m.tets[0]);
    EXPECT_GE(check_mesh(m).overshared_faces, 1);
  }
  {
    TetMesh m = two_label_box();
    m.tets[0].v[3] = 100000;
    EXPECT_EQ(check_mesh(m).bad_vertex_ids, 1);
  }
  {
    // Two cubes touching along an edge only: that edge is pinched (four triangles of one label's surface).
    TetMesh m = make_box_mesh({0, 0, 0}, {2, 2, 1}, {2, 2, 1}, [](Vec3 c) { return (c.x < 1) == (c.y < 1) ? 1 : 0; });
    m.tets.erase(std::remove_if(m.tets.begin(), m.tets.end(), [](const Tet& t) { return t.label == 0; }), m.tets.end());
    m.faces = derive_faces(m);
    EXPECT_GT(check_mesh(m).nonmanifold_edges, 0);
  }
  {
    // Two cubes touching at one corner only: edges are fine, the shared vertex is pinched.
    TetMesh m = make_box_mesh({0, 0, 0}, {2, 2, 2}, {2, 2, 2}, [](Vec3 c) { return (c.x < 1 && c.y < 1 && c.z < 1) || (c.x > 1 && c.y > 1 && c.z > 1) ? 1 : 0; });
    m.tets.erase(std::remove_if(m.tets.begin(), m.tets.end(), [](const Tet& t) { return t.label == 0; }), m.tets.end());
    m.faces = derive_faces(m);
    const MeshCheck c = check_mesh(m);
    EXPECT_EQ(c.nonmanifold_edges, 0);
    EXPECT_EQ(c.pinched_vertices, 1);
    EXPECT_FALSE(c.ok());
  }
}

TEST(Orientation, MirroredMeshIsFixed) {
  TetMesh m = two_label_box();
  for (Vec3& p : m.points) p.x = -p.x;  // a reflection turns every tet inside out
  EXPECT_EQ(check_mesh(m).inverted_tets, static_cast<std::int64_t>(m.tets.size()));
  EXPECT_EQ(fix_orientation(m), m.tets.size());
  const MeshCheck c = check_mesh(m);
  EXPECT_TRUE(c.ok()) << (c.findings.empty() ? "" : c.findings.front());
}

// A 10-node tet with its edge nodes at the midpoints of (0,0,0), (2,0,0), (0,3,0), (0,0,1.5), then each
// moved by `bend` times a fixed, different direction: curved but (for small bends) valid.
TetNodes bent_tet(double bend) {
  TetNodes x;
  x[0] = {0, 0, 0}, x[1] = {2, 0, 0}, x[2] = {0, 3, 0}, x[3] = {0, 0, 1.5};
  const Vec3 directions[6] = {{0.3, -1, 0.2}, {1, 0.7, -0.4}, {-1, 0.2, 0.5}, {0.4, 0.9, -0.3}, {-0.6, 0.1, 1}, {0.2, -0.5, 0.8}};
  for (int e = 0; e < 6; ++e) x[4 + e] = 0.5 * (x[kTetEdges[e][0]] + x[kTetEdges[e][1]]) + bend * directions[e];
  return x;
}

TEST(QuadraticTet, StraightTetHasEveryBernsteinCoefficientSixTimesItsVolume) {
  const TetNodes x = bent_tet(0);
  const double six_v = orientation(x[0], x[1], x[2], x[3]);
  for (const double c : jacobian_bernstein(x)) EXPECT_NEAR(c, six_v, 1e-12);
  EXPECT_NEAR(curved_volume(x), six_v / 6, 1e-12);
  EXPECT_NEAR(jacobian_bounds(x).ratio(), 1, 1e-12);
  EXPECT_TRUE(is_straight(x));
  EXPECT_FALSE(is_straight(bent_tet(1e-9)));
}

TEST(QuadraticTet, BernsteinBoundsHoldEverywhereAndAreSharpAtTheCorners) {
  for (const double bend : {0.05, 0.2, 0.5}) {
    const TetNodes x = bent_tet(bend);
    const std::array<double, 20> c = jacobian_bernstein(x);
    const JacobianBounds b = jacobian_bounds(x);
    // Corners: (g1, g2, g3) = (0,0,0) is vertex 0, (0,0,3) vertex 3, (0,3,0) vertex 2, (3,0,0) vertex 1.
    EXPECT_NEAR(c[0], jacobian_at(x, {0, 0, 0}), 1e-9);
    EXPECT_NEAR(c[3], jacobian_at(x, {0, 0, 1}), 1e-9);
    EXPECT_NEAR(c[9], jacobian_at(x, {0, 1, 0}), 1e-9);
    EXPECT_NEAR(c[19], jacobian_at(x, {1, 0, 0}), 1e-9);
    double lo = 1e300, hi = -1e300;
    for (int i = 0; i <= 20; ++i)
      for (int j = 0; i + j <= 20; ++j)
        for (int k = 0; i + j + k <= 20; ++k) {
          const double J = jacobian_at(x, {i / 20.0, j / 20.0, k / 20.0});
          lo = std::min(lo, J), hi = std::max(hi, J);
        }
    EXPECT_LE(b.min, lo + 1e-9) << bend;
    EXPECT_GE(b.max, hi - 1e-9) << bend;
    EXPECT_NE(lo, hi) << "the bend must make J vary";
  }
}

TEST(QuadraticTet, CurvedVolumeIsTheIntegralOfTheJacobian) {
  // Keast's 5-point rule is exact for cubics, and J is cubic: the same integral by another road.
  const TetNodes x = bent_tet(0.3);
  const double a = 0.5, b = 1.0 / 6;
  double integral = -0.8 * jacobian_at(x, {0.25, 0.25, 0.25});
  for (const Vec3 xi : {Vec3{b, b, b}, Vec3{a, b, b}, Vec3{b, a, b}, Vec3{b, b, a}}) integral += 0.45 * jacobian_at(x, xi);
  EXPECT_NEAR(curved_volume(x), integral / 6, 1e-12);
  EXPECT_GT(std::abs(curved_volume(x) - curved_volume(bent_tet(0))), 1e-3) << "curving must change the volume";
}

TEST(QuadraticTet, EdgeNodeBeyondTheQuarterPointInvertsTheElementAtTheVertex) {
  // Along edge (0, 1) the map is s -> quadratic through x0, m, x1; with m past 3/4 of the edge its
  // derivative changes sign before vertex 1 (the quarter-point element's singularity, moved inside).
  TetNodes x = bent_tet(0);
  x[4 + 0] = {1.8, 0, 0};
  EXPECT_LT(jacobian_bounds(x).min, 0);
  EXPECT_LT(jacobian_at(x, {1, 0, 0}), 0);
  EXPECT_GT(jacobian_at(x, {0, 0, 0}), 0);
}

TEST(QuadraticMesh, MidpointNodesAreSharedByEveryTetAndFaceAroundAnEdge) {
  TetMesh m = two_label_box();
  ASSERT_FALSE(m.quadratic());
  add_midpoint_nodes(m);
  ASSERT_TRUE(m.quadratic());
  const std::vector<std::array<VertexId, 2>> edges = mesh_edges(m);
  EXPECT_EQ(m.edge_nodes.points.size(), edges.size());
  // V - E + F - T = 1 for a box filled with tets (a ball): E from the edges' count.
  std::set<std::array<VertexId, 3>> all_faces;
  for (const Tet& t : m.tets)
    for (int f = 0; f < 4; ++f) {
      std::array<VertexId, 3> k{t.v[(f + 1) % 4], t.v[(f + 2) % 4], t.v[(f + 3) % 4]};
      std::sort(k.begin(), k.end());
      all_faces.insert(k);
    }
  EXPECT_EQ(static_cast<std::int64_t>(m.points.size()) - static_cast<std::int64_t>(edges.size()) + static_cast<std::int64_t>(all_faces.size()) -
                static_cast<std::int64_t>(m.tets.size()),
            1);
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    const auto ids = m.tet_nodes(t);
    for (int e = 0; e < 6; ++e) {
      const Vec3 mid = 0.5 * (m.points[ids[kTetEdges[e][0]]] + m.points[ids[kTetEdges[e][1]]]);
      EXPECT_LT(norm(m.node(ids[4 + e]) - mid), 1e-12);
    }
  }
  ASSERT_EQ(m.edge_nodes.face_edges.size(), m.faces.size());
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const auto ids = m.face_nodes(f);
    for (int e = 0; e < 3; ++e) {
      const Vec3 mid = 0.5 * (m.points[ids[kFaceEdges[e][0]]] + m.points[ids[kFaceEdges[e][1]]]);
      EXPECT_LT(norm(m.node(ids[3 + e]) - mid), 1e-12);
    }
  }
  const CurvedQuality q = curved_quality(m);
  EXPECT_EQ(q.tets, static_cast<std::int64_t>(m.tets.size()));
  EXPECT_EQ(q.not_valid, 0);
  EXPECT_NEAR(q.min_jacobian_ratio, 1, 1e-9);
  EXPECT_NEAR(q.volume_mm3, 2, 1e-9);
}

TEST(QuadraticMesh, BallWithBoundaryNodesOnTheSphereHasAFarSmallerVolumeError) {
  const Vec3 c{10, -4, 2};
  const double r = 5, exact = 4.0 / 3 * kPi * r * r * r;
  TetMesh ball = make_ball_mesh(c, r, 6);
  add_midpoint_nodes(ball);
  const double straight = curved_quality(ball).volume_mm3;
  for (std::size_t f = 0; f < ball.faces.size(); ++f)
    for (int e = 0; e < 3; ++e) {
      Vec3& p = ball.edge_nodes.points[ball.edge_nodes.face_edges[f][e]];
      p = c + (r / norm(p - c)) * (p - c);
    }
  const CurvedQuality curved = curved_quality(ball);
  EXPECT_EQ(curved.not_valid, 0);
  EXPECT_GT(curved.min_jacobian_ratio, 0);
  EXPECT_LT(std::abs(curved.volume_mm3 - exact) * 10, std::abs(straight - exact)) << curved.volume_mm3 << " vs " << straight << ", exact " << exact;
}

TEST(Check, NodePastTheQuarterPointMakesTheCurvedTetsAroundItsEdgeNotValid) {
  TetMesh m = two_label_box();
  add_midpoint_nodes(m);
  EXPECT_TRUE(check_mesh(m).ok());
  EXPECT_NEAR(check_mesh(m).labels.at(3).volume_mm3, 1, 1e-9);
  // Edge (0, 1) of tet 0: its node to 9/10 of the way, which inverts the tet at vertex 1 (quarter point).
  const auto ids = m.tet_nodes(0);
  const Vec3 a = m.points[ids[0]], b = m.points[ids[1]];
  m.edge_nodes.points[m.edge_nodes.tet_edges[0][0]] = a + 0.9 * (b - a);
  const MeshCheck c = check_mesh(m);
  EXPECT_GE(c.curved_not_valid, 1);
  EXPECT_EQ(c.inverted_tets, 0) << "the vertices' tets are fine";
  EXPECT_FALSE(c.ok());
  ASSERT_FALSE(c.findings.empty());
  EXPECT_NE(c.findings.front().find("curved tets whose Jacobian is not proved positive (first: 0)"), std::string::npos) << c.findings.front();
  // A node id beyond the list is a bad id, not a crash.
  m.edge_nodes.tet_edges[1][2] = static_cast<std::uint32_t>(m.edge_nodes.points.size());
  EXPECT_GE(check_mesh(m).bad_vertex_ids, 1);
}

TEST(Orientation, MirroredQuadraticMeshKeepsEachEdgeNodeOnItsEdge) {
  TetMesh m = two_label_box();
  add_midpoint_nodes(m);
  for (Vec3& p : m.points) p.x = -p.x;
  for (Vec3& p : m.edge_nodes.points) p.x = -p.x;
  EXPECT_EQ(fix_orientation(m), m.tets.size());
  EXPECT_EQ(curved_quality(m).not_valid, 0);
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    const auto ids = m.tet_nodes(t);
    for (int e = 0; e < 6; ++e)
      EXPECT_LT(norm(m.node(ids[4 + e]) - 0.5 * (m.points[ids[kTetEdges[e][0]]] + m.points[ids[kTetEdges[e][1]]])), 1e-12);
  }
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const auto ids = m.face_nodes(f);
    for (int e = 0; e < 3; ++e)
      EXPECT_LT(norm(m.node(ids[3 + e]) - 0.5 * (m.points[ids[kFaceEdges[e][0]]] + m.points[ids[kFaceEdges[e][1]]])), 1e-12);
  }
}

TEST(Histogram, ClampsAndCounts) {
  Histogram h{0, 10, std::vector<std::int64_t>(5)};
  for (double v : {-1.0, 0.0, 1.9, 2.0, 9.99, 10.0, 42.0}) h.add(v);
  EXPECT_EQ(h.counts, (std::vector<std::int64_t>{3, 1, 0, 0, 3}));
}

// The per-tet passes run on threads in fixed chunks: the check and the quality figures, floating-point sums
// included, are the same bits for any thread count.
TEST(CheckMesh, FiguresAreTheSameForAnyThreadCount) {
  // 30 x 20 x 20 boxes of 6 tets: 72,000 tets, several chunks; two labels, one with a jagged boundary.
  const TetMesh mesh = make_box_mesh({0, 0, 0}, {3, 2, 2}, {30, 20, 20}, [](Vec3 c) { return c.x + 0.3 * std::sin(5 * c.y) < 1.4 ? 3 : 7; });
  const MeshCheck one = check_mesh(mesh, null_reporter(), 1);
  const QualityReport q1 = quality_report(mesh, 1);
  ASSERT_EQ(one.labels.size(), 2u);
  for (const int threads : {2, 4, 0}) {
    const MeshCheck other = check_mesh(mesh, null_reporter(), threads);
    ASSERT_EQ(other.labels.size(), one.labels.size());
    for (const auto& [label, l] : one.labels) {
      EXPECT_EQ(other.labels.at(label).tets, l.tets);
      EXPECT_EQ(other.labels.at(label).volume_mm3, l.volume_mm3) << threads << " threads";
      EXPECT_EQ(other.labels.at(label).euler_characteristic, l.euler_characteristic);
    }
    EXPECT_EQ(other.findings, one.findings);
    const QualityReport q = quality_report(mesh, threads);
    EXPECT_EQ(q.mean_radius_ratio, q1.mean_radius_ratio) << threads << " threads";
    EXPECT_EQ(q.min_dihedral_deg, q1.min_dihedral_deg);
    EXPECT_EQ(q.min_dihedral.counts, q1.min_dihedral.counts);
    EXPECT_EQ(q.radius_ratio.counts, q1.radius_ratio.counts);
  }
  double volume = 0;
  for (const auto& [label, l] : one.labels) volume += l.volume_mm3;
  EXPECT_NEAR(volume, 12.0, 1e-9);
}

TEST(CheckMesh, InvertedTetsAreFoundInAnyChunkWithTheFirstNamed) {
  TetMesh mesh = make_box_mesh({0, 0, 0}, {3, 2, 2}, {30, 20, 20}, [](Vec3) { return 1; });
  for (const std::size_t t : {70000u, 9000u}) std::swap(mesh.tets[t].v[2], mesh.tets[t].v[3]);
  for (const int threads : {1, 2}) {
    const MeshCheck r = check_mesh(mesh, null_reporter(), threads);
    EXPECT_EQ(r.inverted_tets, 2);
    ASSERT_FALSE(r.findings.empty());
    EXPECT_NE(r.findings.front().find("9000"), std::string::npos) << r.findings.front();
  }
}

}  // namespace
}  // namespace volmesh
