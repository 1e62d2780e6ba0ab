// Shared by the Gmsh MSH writer and reader (https://gmsh.info/doc/texinfo/gmsh.html#MSH-file-format).
#pragma once

namespace volmesh::detail {

// The MSH element types volmesh writes.
constexpr int kGmshTriangle = 2;
constexpr int kGmshTetrahedron = 4;

}  // namespace volmesh::detail
