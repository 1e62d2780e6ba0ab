# The peer in the benchmarks: CGAL Mesh_3 on the same inputs and criteria (built with -DVOLMESH_BENCH=ON),
# sequential and, through TBB, with Parallel_tag.
find_package(CGAL 5.5 REQUIRED COMPONENTS ImageIO)
find_package(TBB REQUIRED)
include(CGAL_TBB_support)
add_executable(cgal_mesh3 cgal_mesh3.cpp)
target_link_libraries(cgal_mesh3 PRIVATE CGAL::CGAL CGAL::CGAL_ImageIO CGAL::TBB_support volmesh::mesh volmesh::mesh_io)
# Mesh_3's parallel code paths are compiled only with this (CGAL's own parallel examples set it too).
target_compile_definitions(cgal_mesh3 PRIVATE CGAL_CONCURRENT_MESH_3)

# The synthetic benchmark inputs (tanglecube, sphere).
add_executable(bench_images bench_images.cpp)
target_link_libraries(bench_images PRIVATE volmesh::image volmesh::oracle)
