volmesh_module(core SOURCES src/error.cpp src/reporter.cpp src/geometry.cpp src/atomic_file.cpp src/input_file.cpp src/sha256.cpp)
if(VOLMESH_TESTS)
  volmesh_test(core_tests SOURCES tests/core_tests.cpp DEPS volmesh::core)
endif()
