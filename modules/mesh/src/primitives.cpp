#include "volmesh/mesh/primitives.hpp"

#include <algorithm>
#include <cmath>

namespace volmesh {

TetMesh make_box_mesh(Vec3 lo, Vec3 hi, std::array<int, 3> n, const std::function<MeshLabel(Vec3)>& label_of) {
  TetMesh mesh;
  const auto id = [&](int i, int j, int k) { return static_cast<VertexId>(i + (n[0] + 1) * (j + (n[1] + 1) * k)); };
  for (int k = 0; k <= n[2]; ++k)
    for (int j = 0; j <= n[1]; ++j)
      for (int i = 0; i <= n[0]; ++i)
        mesh.points.push_back({lo.x + (hi.x - lo.x) * i / n[0], lo.y + (hi.y - lo.y) * j / n[1], lo.z + (hi.z - lo.z) * k / n[2]});
  // Kuhn: one tet per permutation of the axes, walking from corner (0,0,0) to (1,1,1) one axis at a time.
  const int permutations[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i)
        for (const auto& p : permutations) {
          int at[3] = {i, j, k};
          Tet t;
          t.v[0] = id(at[0], at[1], at[2]);
          for (int s = 0; s < 3; ++s) {
            ++at[p[s]];
            t.v[s + 1] = id(at[0], at[1], at[2]);
          }
          if (signed_volume(mesh, t) < 0) std::swap(t.v[2], t.v[3]);
          const Vec3 centroid = 0.25 * (mesh.points[t.v[0]] + mesh.points[t.v[1]] + mesh.points[t.v[2]] + mesh.points[t.v[3]]);
          t.label = label_of(centroid);
          mesh.tets.push_back(t);
        }
  mesh.faces = derive_faces(mesh);
  return mesh;
}

TetMesh make_ball_mesh(Vec3 center, double radius_mm, int n) {
  TetMesh mesh = make_box_mesh({-1, -1, -1}, {1, 1, 1}, {n, n, n}, [](Vec3) { return 1; });
  for (Vec3& p : mesh.points) {
    // The cube-to-sphere map: the cube's surface goes onto the unit sphere, its interior smoothly inside.
    const double x2 = p.x * p.x, y2 = p.y * p.y, z2 = p.z * p.z;
    const Vec3 q{p.x * std::sqrt(1 - y2 / 2 - z2 / 2 + y2 * z2 / 3), p.y * std::sqrt(1 - z2 / 2 - x2 / 2 + z2 * x2 / 3),
                 p.z * std::sqrt(1 - x2 / 2 - y2 / 2 + x2 * y2 / 3)};
    p = center + radius_mm * q;
  }
  fix_orientation(mesh);
  mesh.faces = derive_faces(mesh);
  return mesh;
}

}  // namespace volmesh
