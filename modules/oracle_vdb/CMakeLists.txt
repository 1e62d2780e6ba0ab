# OpenVDB stays inside this module: linked PRIVATE, included only by its src/ files. Debian installs its
# find module under the multiarch cmake folder, and it needs Boost iostreams and TBB. Blosc (found by
# OpenVDB's module) checks the compressed chunks of a .vdb file before OpenVDB decompresses them.
list(APPEND CMAKE_MODULE_PATH /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)

volmesh_module(oracle_vdb
  SOURCES src/vdb_oracle.cpp src/vdb_check.cpp
  DEPS volmesh::core volmesh::image volmesh::oracle
  PRIVATE_DEPS OpenVDB::openvdb Blosc::blosc)

if(VOLMESH_TESTS)
  # The tests also write .vdb files the way other programs do (compression settings, half floats, instances).
  volmesh_test(oracle_vdb_tests SOURCES tests/oracle_vdb_tests.cpp DEPS volmesh::oracle_vdb OpenVDB::openvdb)
endif()

if(VOLMESH_BENCH)
  add_executable(vdb_memory_bench bench/vdb_memory_bench.cpp)
  target_link_libraries(vdb_memory_bench PRIVATE volmesh::oracle_vdb)
  target_compile_options(vdb_memory_bench PRIVATE -Wall -Wextra)
endif()
