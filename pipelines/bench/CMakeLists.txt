# The peer in the benchmarks: CGAL Mesh_3 on the same inputs and criteria (built with -DVOLMESH_BENCH=ON).
find_package(CGAL 5.5 REQUIRED COMPONENTS ImageIO)
add_executable(cgal_mesh3 cgal_mesh3.cpp)
target_link_libraries(cgal_mesh3 PRIVATE CGAL::CGAL CGAL::CGAL_ImageIO volmesh::mesh)
