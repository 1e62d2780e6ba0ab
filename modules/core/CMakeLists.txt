volmesh_module(core SOURCES src/error.cpp src/reporter.cpp src/geometry.cpp src/atomic_file.cpp src/input_file.cpp src/sha256.cpp src/parallel.cpp)
# parallel_chunks runs on oneTBB's workers: every user of the static library links TBB and the thread library.
find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
target_link_libraries(volmesh_core PUBLIC Threads::Threads TBB::tbb)
if(VOLMESH_TESTS)
  volmesh_test(core_tests SOURCES tests/core_tests.cpp DEPS volmesh::core)
endif()
