cmake_minimum_required(VERSION 3.22)
# C is enabled because ITK's HDF5 module probes a C compiler when ITK is found.
project(volmesh VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(VOLMESH_TESTS "Build the GoogleTest suites" ON)
option(VOLMESH_BENCH "Build the benchmarks (pipelines/bench)" OFF)
option(VOLMESH_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VOLMESH_FUZZ "Build the libFuzzer targets of pipelines/fuzz (clang; with the sanitizers)" OFF)

# Sanitizers apply to every target, the modules included: a reader's overflow is found where it happens.
if(VOLMESH_SANITIZE OR VOLMESH_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # Every test process reads the fuzzers' leak suppressions (leaks inside libraries, each explained there),
  # without the statistics of matches LSan would add to stderr, which the one-line tests count.
  set(VOLMESH_TEST_ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/pipelines/fuzz/lsan.supp:print_suppressions=0")
endif()
if(VOLMESH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VOLMESH_FUZZ needs clang: -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage feedback for the fuzzer from all of volmesh's code, not only the target's.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# Tests find the bundled images and the shared data through these paths.
set(VOLMESH_TESTDATA_DIR ${CMAKE_SOURCE_DIR}/testdata)

if(VOLMESH_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# volmesh_module(NAME SOURCES ... [DEPS ...] [PRIVATE_DEPS ...])
# One library per module: public headers under include/volmesh/<name>/, heavy libraries PRIVATE only.
function(volmesh_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(volmesh_${name} STATIC ${M_SOURCES})
  add_library(volmesh::${name} ALIAS volmesh_${name})
  target_include_directories(volmesh_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(volmesh_${name} PUBLIC ${M_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  target_compile_options(volmesh_${name} PRIVATE -Wall -Wextra)
endfunction()

# volmesh_test(NAME SOURCES ... DEPS ...): one GoogleTest executable, its cases registered with ctest.
function(volmesh_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)  # helpers shared by the suites
  target_compile_definitions(${name} PRIVATE VOLMESH_TESTDATA_DIR="${VOLMESH_TESTDATA_DIR}")
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  if(VOLMESH_TEST_ENVIRONMENT)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "${VOLMESH_TEST_ENVIRONMENT}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

# volmesh_test_environment([NAME=VALUE ...]): in the sanitizer build, gives the tests added so far in the
# calling directory VOLMESH_TEST_ENVIRONMENT and the extra variables; elsewhere nothing.
function(volmesh_test_environment)
  if(NOT VOLMESH_TEST_ENVIRONMENT)
    return()
  endif()
  get_property(names DIRECTORY PROPERTY TESTS)
  set(environment ${VOLMESH_TEST_ENVIRONMENT} ${ARGN})
  if(names)
    set_tests_properties(${names} PROPERTIES ENVIRONMENT "${environment}")
  endif()
endfunction()

add_subdirectory(modules/core)
add_subdirectory(modules/image)
add_subdirectory(modules/oracle)
add_subdirectory(modules/oracle_vdb)
add_subdirectory(modules/mesh)
add_subdirectory(modules/mesh_io)
add_subdirectory(modules/mesher)
add_subdirectory(modules/pipeline)
add_subdirectory(pipelines/cli)
add_subdirectory(pipelines/slicer)
# The Python module is left out of the sanitizer builds: a sanitized extension only loads into a python
# started with the sanitizer's runtime preloaded.
if(NOT VOLMESH_SANITIZE AND NOT VOLMESH_FUZZ)
  add_subdirectory(pipelines/python)
endif()
add_subdirectory(pipelines/fuzz)
if(VOLMESH_BENCH)
  add_subdirectory(pipelines/bench)
endif()
if(VOLMESH_TESTS)
  add_subdirectory(tests)
endif()
