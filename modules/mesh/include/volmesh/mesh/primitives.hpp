// Simple meshes made directly, for tests, examples and the checks of exporters against real solvers.
#pragma once

#include <functional>

#include "volmesh/mesh/tet_mesh.hpp"

namespace volmesh {

// The box [lo, hi] cut into n[0] x n[1] x n[2] cubes, each split into 6 tets along its main diagonal
// (Kuhn's subdivision, conforming across cubes). Each tet gets label_of(its centroid); faces derived.
TetMesh make_box_mesh(Vec3 lo, Vec3 hi, std::array<int, 3> n, const std::function<MeshLabel(Vec3)>& label_of);

// A ball: the box mesh of [-1, 1]^3 with n cubes per axis mapped onto the ball by the smooth cube-to-sphere
// map, so the boundary vertices lie exactly on the sphere. Label 1, faces derived.
TetMesh make_ball_mesh(Vec3 center, double radius_mm, int n);

}  // namespace volmesh
