# Fuzz targets for the readers (issue 15), two ways from one support library:
# - with VOLMESH_FUZZ=ON (clang; every module instrumented, see the top CMakeLists.txt): one libFuzzer
#   program per target, fuzz_<target>, run by pipelines/fuzz/run.sh;
# - otherwise fuzz_replay, which runs the committed corpora once as tests (fuzz.replay.<target>).
add_library(volmesh_fuzz_support STATIC support.cpp)
target_link_libraries(volmesh_fuzz_support PUBLIC volmesh::image volmesh::oracle_vdb volmesh::mesh_io volmesh::pipeline)
target_compile_options(volmesh_fuzz_support PRIVATE -Wall -Wextra)
set(VOLMESH_FUZZ_TARGETS nrrd nifti metaimage inr dicom vdb msh vtu medit manifest tissues)
if(VOLMESH_FUZZ)
  foreach(t ${VOLMESH_FUZZ_TARGETS})
    add_executable(fuzz_${t} libfuzzer_main.cpp)
    target_link_libraries(fuzz_${t} PRIVATE volmesh_fuzz_support)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endforeach()
else()
  add_executable(fuzz_replay replay_main.cpp)
  target_link_libraries(fuzz_replay PRIVATE volmesh_fuzz_support)
  target_compile_options(fuzz_replay PRIVATE -Wall -Wextra)
  if(VOLMESH_TESTS)
    foreach(t ${VOLMESH_FUZZ_TARGETS})
      add_test(NAME fuzz.replay.${t} COMMAND fuzz_replay ${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    endforeach()
  endif()
endif()
