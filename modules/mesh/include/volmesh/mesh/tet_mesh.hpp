// TetMesh: the labeled tetrahedral mesh every stage after the refiner works on, in the patient's world
// coordinates (LPS, mm).
//
// Conventions every writer and reader keeps:
// - a tet (v0, v1, v2, v3) is positively oriented: det(v1 - v0, v2 - v0, v3 - v0) > 0 (Gmsh's and VTK's
//   node order for a linear tetrahedron);
// - a face (v0, v1, v2) separates label `inside` from label `outside` (0 = outside every tissue) and its
//   normal (v1 - v0) x (v2 - v0) points from `inside` into `outside`; for an interface between two
//   tissues, `inside` is the smaller label.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "volmesh/core/geometry.hpp"

namespace volmesh {

using MeshLabel = std::int32_t;
using VertexId = std::uint32_t;

struct Tet {
  std::array<VertexId, 4> v{};
  MeshLabel label = 0;
};

struct Face {
  std::array<VertexId, 3> v{};
  MeshLabel inside = 0;
  MeshLabel outside = 0;
};

struct TetMesh {
  std::vector<Vec3> points;  // world, mm
  std::vector<Tet> tets;
  std::vector<Face> faces;   // boundary and interface triangles
};

// Six times the signed volume of (a, b, c, d): positive for a positively oriented tet.
double orientation(Vec3 a, Vec3 b, Vec3 c, Vec3 d);
double signed_volume(const TetMesh& mesh, const Tet& tet);

// The boundary and interface triangles implied by the tets: every face with tets of different labels on its
// two sides, or a tet on one side only (outside = 0), oriented by the conventions above, sorted by
// (inside, outside, vertices) so the result is deterministic.
std::vector<Face> derive_faces(const TetMesh& mesh);

// For mesh builders that know their tets' adjacency (the refiner) and so need not derive faces: the face of
// `tet` opposite its local vertex `opposite`, oriented out of the (positively oriented) tet, inside = the
// tet's label; and the order derive_faces returns faces in.
Face outward_face(const Tet& tet, int opposite, MeshLabel outside);
void sort_faces(std::vector<Face>& faces);

// Flips tets of negative orientation (swapping v2 and v3) and faces whose normal points into `inside`, for
// meshes made in a mirrored frame (a reflecting image direction). Returns how many tets were flipped.
std::size_t fix_orientation(TetMesh& mesh);

// The distinct tet labels, increasing; and the distinct (inside, outside) face label pairs, increasing.
std::vector<MeshLabel> tet_labels(const TetMesh& mesh);
std::vector<std::array<MeshLabel, 2>> face_label_pairs(const TetMesh& mesh);

}  // namespace volmesh
