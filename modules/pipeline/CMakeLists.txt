find_package(nlohmann_json 3 REQUIRED)

volmesh_module(pipeline
  SOURCES src/inspect.cpp
  DEPS volmesh::core volmesh::image
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
