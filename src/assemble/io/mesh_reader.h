#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "assemble/geometry/triangle_mesh.h"

namespace assemble::io {

struct MeshReadOptions {
  /// Meshes with more triangles are refused before they are parsed (bounded time and memory).
  std::size_t max_triangles = 1'000'000;
  /// Files larger than this are refused unread.
  std::uintmax_t max_file_bytes = std::uintmax_t{1} << 30;
};

/// True for the extensions ReadMesh accepts (lower case, with the dot): .obj (tinyobjloader) and
/// .stl .ply .off .gltf .glb .3mf .dae .fbx (assimp).
bool IsMeshExtension(const std::string& extension);

/// Reads a triangle mesh (polygons are fan-triangulated; every object/node of the file is merged,
/// with node transforms applied). Checks: the file exists and is readable, is not empty, within
/// the size and triangle limits, parses, has at least one face, every coordinate is finite and
/// every face index names an existing vertex. Any failure throws InputError naming the file and
/// the problem. No welding or cleaning: see geometry::CleanMesh.
geometry::TriangleMesh ReadMesh(const std::filesystem::path& path, const MeshReadOptions& options = {});

}  // namespace assemble::io
