#include "volmesh/mesh/tissue_surface.hpp"

#include <algorithm>
#include <limits>
#include <string>

#include "volmesh/core/error.hpp"

namespace volmesh {

TissueSurface tissue_surface(const TetMesh& mesh, MeshLabel label) {
  TissueSurface surface;
  surface.label = label;
  // A face's normal points from `inside` into `outside` (tet_mesh.hpp): kept for the inside tissue,
  // reversed (two vertices swapped) for the outside one.
  std::vector<std::array<VertexId, 3>> faces;
  for (const Face& f : mesh.faces) {
    if (f.inside == label && f.outside != label) {
      faces.push_back(f.v);
      surface.neighbour.push_back(f.outside);
    } else if (f.outside == label && f.inside != label) {
      faces.push_back({f.v[0], f.v[2], f.v[1]});
      surface.neighbour.push_back(f.inside);
    }
  }
  if (faces.empty())
    throw Error(ErrorCode::InvalidArgument, "label " + std::to_string(label) + ": no boundary or interface triangle has it on a side");
  for (const auto& f : faces)
    for (const VertexId v : f) {
      if (v >= mesh.points.size())
        throw Error(ErrorCode::InvalidArgument, "label " + std::to_string(label) + ": a face names vertex " + std::to_string(v) + " of " +
                                                    std::to_string(mesh.points.size()));
      surface.mesh_vertex.push_back(v);
    }
  std::sort(surface.mesh_vertex.begin(), surface.mesh_vertex.end());
  surface.mesh_vertex.erase(std::unique(surface.mesh_vertex.begin(), surface.mesh_vertex.end()), surface.mesh_vertex.end());
  for (const VertexId v : surface.mesh_vertex) surface.points.push_back(mesh.points[v]);
  const auto local = [&](VertexId v) {
    return static_cast<std::uint32_t>(std::lower_bound(surface.mesh_vertex.begin(), surface.mesh_vertex.end(), v) - surface.mesh_vertex.begin());
  };
  for (const auto& f : faces) surface.triangles.push_back({local(f[0]), local(f[1]), local(f[2])});
  return surface;
}

}  // namespace volmesh
