volmesh_module(oracle
  SOURCES src/roots.cpp src/seeds.cpp src/grey_oracle.cpp src/label_oracle.cpp src/analytic.cpp
  DEPS volmesh::core volmesh::image)
if(VOLMESH_TESTS)
  volmesh_test(oracle_tests SOURCES tests/oracle_tests.cpp DEPS volmesh::oracle)
endif()
if(VOLMESH_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(oracle_bench bench/oracle_bench.cpp)
  target_link_libraries(oracle_bench PRIVATE volmesh::oracle benchmark::benchmark)
  target_compile_definitions(oracle_bench PRIVATE VOLMESH_TESTDATA_DIR="${VOLMESH_TESTDATA_DIR}")
  target_compile_options(oracle_bench PRIVATE -Wall -Wextra)
endif()
