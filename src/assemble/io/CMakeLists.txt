assemble_add_module(io
  SOURCES
    assembly_loader.cc
    atomic_file.cc
    inspect.cc
    json_util.cc
    mesh_reader.cc
  PUBLIC_DEPS assemble::geometry nlohmann_json::nlohmann_json
  PRIVATE_DEPS assimp::assimp tinyobjloader::tinyobjloader_double TBB::tbb)
