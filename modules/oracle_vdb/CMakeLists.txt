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

if((VOLMESH_SANITIZE OR VOLMESH_FUZZ) AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # The files that compile OpenVDB (and so oneTBB) headers leave some checks out of those headers; the
  # file says which and why.
  set(ignore -fsanitize-ignorelist=${CMAKE_SOURCE_DIR}/pipelines/fuzz/ubsan_ignore.txt)
  target_compile_options(volmesh_oracle_vdb PRIVATE ${ignore})
  if(VOLMESH_TESTS)
    target_compile_options(oracle_vdb_tests PRIVATE ${ignore})
  endif()
endif()

if(VOLMESH_BENCH)
  add_executable(vdb_memory_bench bench/vdb_memory_bench.cpp)
  target_link_libraries(vdb_memory_bench PRIVATE volmesh::oracle_vdb)
  target_compile_options(vdb_memory_bench PRIVATE -Wall -Wextra)
endif()
