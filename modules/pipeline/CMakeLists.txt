find_package(nlohmann_json 3 REQUIRED)

volmesh_module(pipeline
  SOURCES src/inspect.cpp src/stats.cpp src/mesh_case.cpp src/image_oracle.cpp
  DEPS volmesh::core volmesh::image volmesh::mesh volmesh::mesh_io volmesh::oracle volmesh::mesher
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
