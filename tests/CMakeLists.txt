# End-to-end tests of the volmesh command: what a user types, what it prints, which exit status.
add_test(NAME cli.info COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_info.sh $<TARGET_FILE:volmesh> ${VOLMESH_TESTDATA_DIR})
add_test(NAME cli.reader_damage COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_reader_damage.sh $<TARGET_FILE:volmesh>)

# The exported meshes opened by real readers and solvers. write_test_meshes writes them once (a fixture);
# each check is a python script given that folder (tet10.py: the 10-node tets' geometry they share). They need Debian's python3, which has python3-meshio,
# -gmsh, -dolfinx and -vtk9: a python3 earlier on the PATH (pyenv, a venv) does not see those packages.
find_program(VOLMESH_DEBIAN_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_executable(write_test_meshes readers/write_test_meshes.cpp)
target_link_libraries(write_test_meshes PRIVATE volmesh::mesh volmesh::mesh_io)
set(VOLMESH_READER_MESHES ${CMAKE_BINARY_DIR}/reader_meshes)
add_test(NAME readers.write COMMAND write_test_meshes ${VOLMESH_READER_MESHES})
set_tests_properties(readers.write PROPERTIES FIXTURES_SETUP reader_meshes)
foreach(check meshio gmsh dolfinx calculix vtk febio)
  add_test(NAME readers.${check} COMMAND ${VOLMESH_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/readers/check_${check}.py ${VOLMESH_READER_MESHES})
  set_tests_properties(readers.${check} PROPERTIES FIXTURES_REQUIRED reader_meshes)
endforeach()
# meshio reads every file the command writes from an image (check_meshio_cli.py; its helpers are check_meshio's).
add_test(NAME cli.meshio COMMAND ${VOLMESH_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/readers/check_meshio_cli.py $<TARGET_FILE:volmesh> ${CMAKE_CURRENT_BINARY_DIR}/cli_meshio)
# Solvers on meshes the command makes from images: CalculiX against Lame's thick sphere (C3D4, straight
# and curved C3D10), dolfinx Poisson on a ball (straight and curved quadratic geometry).
add_test(NAME solvers.lame_sphere COMMAND ${VOLMESH_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/solvers/lame_sphere.py $<TARGET_FILE:volmesh> ${CMAKE_CURRENT_BINARY_DIR}/lame_sphere)
add_test(NAME solvers.poisson_ball COMMAND ${VOLMESH_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/solvers/poisson_ball.py $<TARGET_FILE:volmesh> ${CMAKE_CURRENT_BINARY_DIR}/poisson_ball)
add_test(NAME cli.stats COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_stats.sh $<TARGET_FILE:volmesh> ${VOLMESH_READER_MESHES})
set_tests_properties(cli.stats PROPERTIES FIXTURES_REQUIRED reader_meshes)
add_test(NAME cli.mesh COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_mesh.sh $<TARGET_FILE:volmesh> ${VOLMESH_TESTDATA_DIR})
# 3D Slicer segmentations (.seg.nrrd): layered files meshed with their segments' names, convert round trip.
add_test(NAME cli.segmentation COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_segmentation.sh $<TARGET_FILE:volmesh>)
add_test(NAME cli.outputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_outputs.sh $<TARGET_FILE:volmesh>)
# One closed surface per tissue (-o 'DIR/{label}.stl'), opened with VTK's readers as 3D Slicer does.
add_test(NAME cli.surfaces COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_surfaces.sh $<TARGET_FILE:volmesh> ${VOLMESH_DEBIAN_PYTHON})
# --threads: byte-identical files and the same report for 1, 2 and 4 threads.
add_test(NAME cli.threads COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_threads.sh $<TARGET_FILE:volmesh> ${VOLMESH_TESTDATA_DIR} ${VOLMESH_DEBIAN_PYTHON})
add_test(NAME cli.signals COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_signals.sh $<TARGET_FILE:volmesh> ${VOLMESH_TESTDATA_DIR})
add_test(NAME cli.front COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_front.sh $<TARGET_FILE:volmesh> ${VOLMESH_TESTDATA_DIR})
# DICOM series of a ball phantom, regular, tilted or with a slice missing (written by the test itself).
find_package(GDCM REQUIRED)
add_executable(write_test_dicom readers/write_test_dicom.cpp)
target_link_libraries(write_test_dicom PRIVATE volmesh::image gdcmMSFF)
target_include_directories(write_test_dicom PRIVATE ${CMAKE_SOURCE_DIR}/modules/image/tests)
target_include_directories(write_test_dicom SYSTEM PRIVATE ${GDCM_INCLUDE_DIRS})
add_test(NAME cli.dicom COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_dicom.sh $<TARGET_FILE:volmesh> $<TARGET_FILE:write_test_dicom>)
add_test(NAME cli.inputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_inputs.sh $<TARGET_FILE:volmesh> $<TARGET_FILE:VolmeshTetMesh>)
add_test(NAME cli.convert_damage COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_convert_damage.sh $<TARGET_FILE:volmesh> ${VOLMESH_TESTDATA_DIR})
add_test(NAME cli.slabs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_slabs.sh $<TARGET_FILE:volmesh>)
add_test(NAME cli.batch COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_batch.sh $<TARGET_FILE:volmesh> ${VOLMESH_TESTDATA_DIR})
add_test(NAME slicer.module COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slicer.sh $<TARGET_FILE:VolmeshTetMesh> $<TARGET_FILE:volmesh>)
add_test(NAME workflow.snakemake COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/snakemake.sh $<TARGET_FILE:volmesh> ${CMAKE_SOURCE_DIR})
# The SLURM array script and the Snakemake SLURM profile on a real single-node cluster the script starts (and
# stops) itself: about 45 s, its 2 array tasks at once take both cores; 77 (skipped) where SLURM cannot run.
add_test(NAME workflow.slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm.sh $<TARGET_FILE:volmesh> ${CMAKE_SOURCE_DIR})
set_tests_properties(workflow.slurm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 PROCESSORS 2)
# VOLMESH_TEST_SANITIZED: the scripts leave out their memory bounds (tests/cli_lib.sh says why).
volmesh_test_environment(VOLMESH_TEST_SANITIZED=1)
