# VTK stays inside this module: linked PRIVATE, included only by src/vtu.cpp (and by the tests that read VTK
# files back). The other formats are written by hand, so only one translation unit pays VTK's compile time.
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel IOXML IOLegacy)
find_package(nlohmann_json 3 REQUIRED)

volmesh_module(mesh_io
  SOURCES src/mesh_io.cpp src/gmsh_writer.cpp src/gmsh_reader.cpp src/medit.cpp src/abaqus.cpp src/febio.cpp src/quadratic_nodes.cpp src/surfaces.cpp src/surface_patterns.cpp src/vtu.cpp src/report.cpp
  DEPS volmesh::core volmesh::mesh
  PRIVATE_DEPS ${VTK_LIBRARIES} nlohmann_json::nlohmann_json)

if(VOLMESH_TESTS)
  volmesh_test(mesh_io_tests SOURCES tests/gmsh_tests.cpp tests/formats_tests.cpp tests/vtu_tests.cpp tests/quadratic_tests.cpp tests/tissue_surface_tests.cpp
               DEPS volmesh::mesh_io)
  # tissue_surface_tests.cpp and vtu_tests.cpp read files back with VTK's own readers, as 3D Slicer does.
  target_link_libraries(mesh_io_tests PRIVATE ${VTK_LIBRARIES})
endif()
