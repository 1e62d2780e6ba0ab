# CGAL stays inside this module: linked PRIVATE, included only by src/refine.cpp.
find_package(CGAL 5.5 REQUIRED)

volmesh_module(mesher
  SOURCES src/refine.cpp
  DEPS volmesh::core volmesh::oracle volmesh::mesh
  PRIVATE_DEPS CGAL::CGAL)

if(VOLMESH_TESTS)
  volmesh_test(mesher_tests SOURCES tests/mesher_tests.cpp DEPS volmesh::mesher)
endif()
