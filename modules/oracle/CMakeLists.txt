volmesh_module(oracle
  SOURCES src/roots.cpp src/seeds.cpp src/grey_oracle.cpp src/label_oracle.cpp src/analytic.cpp
  DEPS volmesh::core volmesh::image)
if(VOLMESH_TESTS)
  volmesh_test(oracle_tests SOURCES tests/oracle_tests.cpp DEPS volmesh::oracle)
endif()
