find_package(nlohmann_json 3 REQUIRED)

volmesh_module(pipeline
  SOURCES src/inspect.cpp src/stats.cpp src/mesh_case.cpp src/mesh_report.cpp src/image_oracle.cpp src/console.cpp src/batch.cpp
  DEPS volmesh::core volmesh::image volmesh::mesh volmesh::mesh_io volmesh::oracle volmesh::oracle_vdb volmesh::mesher
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
# The version goes into every report (mesh_case.cpp).
target_compile_definitions(volmesh_pipeline PRIVATE VOLMESH_VERSION="${PROJECT_VERSION}")
