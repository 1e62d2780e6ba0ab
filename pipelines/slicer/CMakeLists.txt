# The 3D Slicer CLI module. It is built into its own folder, build/slicer, so that folder can be added to
# Slicer's additional module paths without Slicer probing volmesh's other executables.
add_executable(VolmeshTetMesh VolmeshTetMesh.cpp)
target_link_libraries(VolmeshTetMesh PRIVATE volmesh::pipeline volmesh::core)
target_compile_options(VolmeshTetMesh PRIVATE -Wall -Wextra)
set_target_properties(VolmeshTetMesh PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/slicer)
