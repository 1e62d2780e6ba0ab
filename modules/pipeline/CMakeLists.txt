find_package(nlohmann_json 3 REQUIRED)

volmesh_module(pipeline
  SOURCES src/inspect.cpp src/stats.cpp
  DEPS volmesh::core volmesh::image volmesh::mesh volmesh::mesh_io
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
