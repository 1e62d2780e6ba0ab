// Manifoldness of a closed triangle surface, given as vertex-key triples: shared by check_mesh and by the
// refiner's manifold repair (which works on its own vertex keys).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace volmesh {

using SurfaceTriangle = std::array<std::uint64_t, 3>;

// Edges (as sorted key pairs) not used by exactly two triangles: open (1) or pinched (3 or more).
std::vector<std::array<std::uint64_t, 2>> nonmanifold_edges(const std::vector<SurfaceTriangle>& triangles);

// Vertices where the surface is pinched: the triangles around the vertex do not form one fan (its link,
// the edges opposite the vertex, falls into several connected pieces), as where two spheres touch at a point.
std::vector<std::uint64_t> pinched_vertices(const std::vector<SurfaceTriangle>& triangles);

}  // namespace volmesh
