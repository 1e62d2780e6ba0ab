// One closed surface per tissue (issue 16): the triangles that bound one label's tets, oriented outward
// from that tissue, for writing one model per segment (what Slicer users load as a closed model).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "volmesh/mesh/tet_mesh.hpp"

namespace volmesh {

struct TissueSurface {
  MeshLabel label = 0;
  std::vector<Vec3> points;                             // world, mm: the mesh's points the surface uses
  std::vector<VertexId> mesh_vertex;                    // points[i] is mesh.points[mesh_vertex[i]], increasing
  std::vector<std::array<std::uint32_t, 3>> triangles;  // into points, normal (v1 - v0) x (v2 - v0) outward
  std::vector<MeshLabel> neighbour;                     // per triangle, the label across it (0: outside)
};

// The boundary of `label`'s tets: every face of mesh.faces with `label` on one side, turned where needed so
// that its normal leaves the tissue. An interface is in the surfaces of both its tissues, with the same
// vertices and opposite orientations. Closed when the tissue's boundary is (check_mesh). Deterministic:
// triangles in the order of mesh.faces. Throws Error(InvalidArgument) if no face has `label` on a side.
TissueSurface tissue_surface(const TetMesh& mesh, MeshLabel label);

}  // namespace volmesh
