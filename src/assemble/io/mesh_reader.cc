#include "assemble/io/mesh_reader.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <tiny_obj_loader.h>

#include "assemble/common/error.h"

namespace assemble::io {
namespace fs = std::filesystem;
using geometry::TriangleMesh;

namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

[[noreturn]] void Fail(const fs::path& path, const std::string& what) {
  throw InputError(fmt::format("{}: {}", path.string(), what));
}

void CheckTriangleLimit(const fs::path& path, std::size_t triangles, const MeshReadOptions& options) {
  if (triangles > options.max_triangles) {
    Fail(path, fmt::format("has {} triangles, more than the limit of {} (raise it with "
                           "--max-triangles)",
                           triangles, options.max_triangles));
  }
}

// Streams an OBJ's records before tinyobjloader sees it: counts the triangles its faces will give
// (n-gons as n-2), so that an oversized file is refused before anything is allocated for it, and
// checks every vertex record, because tinyobjloader silently reads an unparsable or non-finite
// coordinate as 0. Errors name the line.
std::size_t ScanObj(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::size_t triangles = 0, vertices = 0, line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::size_t i = line.find_first_not_of(" \t");
    if (i == std::string::npos || i + 1 >= line.size() ||
        (line[i + 1] != ' ' && line[i + 1] != '\t')) {
      continue;
    }
    if (line[i] == 'f') {
      std::istringstream fields(line.substr(i + 1));
      std::string token;
      std::size_t corners = 0;
      while (fields >> token) ++corners;
      if (corners >= 3) triangles += corners - 2;
    } else if (line[i] == 'v') {
      ++vertices;
      const char* p = line.data() + i + 1;
      const char* end = line.data() + line.size();
      for (int k = 0; k < 3; ++k) {
        while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
        double value = 0;
        const auto [next, ec] = std::from_chars(p, end, value);
        if (ec == std::errc::result_out_of_range) {
          Fail(path, fmt::format("line {}: vertex {} has a non-finite coordinate ('{}')",
                                 line_number, vertices, std::string(p, next)));
        }
        if (ec != std::errc() || next == p) {
          Fail(path, fmt::format("line {}: vertex {} has a malformed coordinate ('{}')",
                                 line_number, vertices, line.substr(i, 60)));
        }
        if (!std::isfinite(value)) {
          Fail(path, fmt::format("line {}: vertex {} has a non-finite coordinate ('{}')",
                                 line_number, vertices, std::string(p, next)));
        }
        p = next;
      }
    }
  }
  return triangles;
}

// Triangle count of an STL without parsing it: the binary header's count, or the number of
// "facet" records of an ASCII file.
std::size_t CountStlTriangles(const fs::path& path, std::uintmax_t file_size) {
  std::ifstream in(path, std::ios::binary);
  std::array<char, 84> header{};
  in.read(header.data(), header.size());
  if (in.gcount() == 84) {
    std::uint32_t count;
    std::memcpy(&count, header.data() + 80, 4);
    if (84 + 50 * static_cast<std::uintmax_t>(count) == file_size) return count;
  }
  in.clear();
  in.seekg(0);
  std::string word;
  std::size_t facets = 0;
  while (in >> word) {
    if (word == "facet") ++facets;
  }
  return facets;
}

// assimp 5.2's PLY reader never returns on a header without `end_header` (found by fuzzing), so
// the header is checked here first: the `ply` magic, an `end_header` line within the first 64 KiB,
// and the face count against the triangle limit (each face is at least one triangle).
void ScanPly(const fs::path& path, const MeshReadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::size_t read = 0;
  bool first = true;
  while (std::getline(in, line) && read < 65536) {
    read += line.size() + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (first) {
      if (line != "ply") Fail(path, "not a PLY file (the first line must be 'ply')");
      first = false;
      continue;
    }
    if (line == "end_header") return;
    std::istringstream fields(line);
    std::string keyword, element;
    std::size_t count = 0;
    if (fields >> keyword >> element >> count && keyword == "element" && element == "face") {
      CheckTriangleLimit(path, count, options);
    }
  }
  Fail(path, "malformed PLY header: no 'end_header' line");
}

void Validate(const fs::path& path, const TriangleMesh& mesh) {
  if (mesh.faces.empty()) Fail(path, "contains no triangles");
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) {
      Fail(path, fmt::format("vertex {} has a non-finite coordinate ({}, {}, {})", i + 1,
                             mesh.vertices[i].x(), mesh.vertices[i].y(), mesh.vertices[i].z()));
    }
  }
}

TriangleMesh ReadObj(const fs::path& path) {
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  config.mtl_search_path = path.parent_path().string();
  tinyobj::ObjReader reader;
  // tinyobjloader warns about missing .mtl files; geometry does not need them.
  if (!reader.ParseFromFile(path.string(), config)) {
    std::string error = reader.Error();
    while (!error.empty() && (error.back() == '\n' || error.back() == '\r')) error.pop_back();
    Fail(path, error.empty() ? "cannot parse as OBJ" : "cannot parse as OBJ: " + error);
  }
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  TriangleMesh mesh;
  const std::size_t num_vertices = attrib.vertices.size() / 3;
  mesh.vertices.reserve(num_vertices);
  for (std::size_t i = 0; i < num_vertices; ++i) {
    mesh.vertices.emplace_back(attrib.vertices[3 * i], attrib.vertices[3 * i + 1],
                               attrib.vertices[3 * i + 2]);
  }
  std::size_t face_number = 0;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    const auto& indices = shape.mesh.indices;
    std::size_t offset = 0;
    for (const unsigned char corners : shape.mesh.num_face_vertices) {
      ++face_number;
      if (offset + corners > indices.size()) Fail(path, "face list is truncated");
      if (corners == 3) {
        Eigen::Vector3i f;
        for (int k = 0; k < 3; ++k) {
          const int v = indices[offset + static_cast<std::size_t>(k)].vertex_index;
          if (v < 0 || static_cast<std::size_t>(v) >= num_vertices) {
            Fail(path, fmt::format("face {} references vertex {} but the file has {} vertices",
                                   face_number, v + 1, num_vertices));
          }
          f[k] = v;
        }
        mesh.faces.push_back(f);
      }
      offset += corners;
    }
  }
  return mesh;
}

// Appends the meshes of `node` and its children, mapped by the accumulated node transforms, fan-
// triangulating polygons and skipping points and lines. Done here rather than with assimp's
// Triangulate / PreTransformVertices steps: Debian's assimp is built with assertions on, and its
// Triangulate step aborts the process on some malformed files (found by fuzzing a truncated PLY).
void AppendNode(const fs::path& path, const aiScene& scene, const aiNode& node,
                const aiMatrix4x4& parent, int depth, TriangleMesh* mesh) {
  if (depth > 64) Fail(path, "scene graph nested deeper than 64 levels");
  const aiMatrix4x4 transform = parent * node.mTransformation;
  for (unsigned i = 0; i < node.mNumMeshes; ++i) {
    if (node.mMeshes[i] >= scene.mNumMeshes) Fail(path, "a node references a missing mesh");
    const aiMesh& part = *scene.mMeshes[node.mMeshes[i]];
    const int offset = static_cast<int>(mesh->vertices.size());
    for (unsigned v = 0; v < part.mNumVertices; ++v) {
      const aiVector3D p = transform * part.mVertices[v];
      mesh->vertices.emplace_back(p.x, p.y, p.z);
    }
    for (unsigned f = 0; f < part.mNumFaces; ++f) {
      const aiFace& face = part.mFaces[f];
      if (face.mNumIndices < 3 || face.mIndices == nullptr) continue;
      for (unsigned k = 0; k < face.mNumIndices; ++k) {
        if (face.mIndices[k] >= part.mNumVertices) {
          Fail(path, fmt::format("face {} references vertex {} but the mesh has {} vertices",
                                 f + 1, face.mIndices[k] + 1, part.mNumVertices));
        }
      }
      for (unsigned k = 1; k + 1 < face.mNumIndices; ++k) {
        mesh->faces.emplace_back(offset + static_cast<int>(face.mIndices[0]),
                                 offset + static_cast<int>(face.mIndices[k]),
                                 offset + static_cast<int>(face.mIndices[k + 1]));
      }
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    if (node.mChildren[c] != nullptr) {
      AppendNode(path, scene, *node.mChildren[c], transform, depth + 1, mesh);
    }
  }
}

TriangleMesh ReadWithAssimp(const fs::path& path) {
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(path.string(), aiProcess_ValidateDataStructure);
  if (scene == nullptr || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0 ||
      scene->mRootNode == nullptr) {
    std::string error = importer.GetErrorString();
    Fail(path, error.empty() ? "cannot parse as a mesh" : "cannot parse as a mesh: " + error);
  }
  TriangleMesh mesh;
  AppendNode(path, *scene, *scene->mRootNode, aiMatrix4x4(), 0, &mesh);
  return mesh;
}

}  // namespace

bool IsMeshExtension(const std::string& extension) {
  static const char* const kExtensions[] = {".obj", ".stl", ".ply", ".off", ".gltf",
                                            ".glb", ".3mf", ".dae", ".fbx"};
  const std::string e = Lower(extension);
  return std::any_of(std::begin(kExtensions), std::end(kExtensions),
                     [&](const char* k) { return e == k; });
}

TriangleMesh ReadMesh(const fs::path& path, const MeshReadOptions& options) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) Fail(path, "no such file");
  if (!fs::is_regular_file(status)) Fail(path, "not a regular file");
  const std::string extension = Lower(path.extension().string());
  if (!IsMeshExtension(extension)) {
    Fail(path, fmt::format("unknown mesh extension '{}' (supported: .obj .stl .ply .off .gltf "
                           ".glb .3mf .dae .fbx)",
                           path.extension().string()));
  }
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) Fail(path, "cannot read the file size: " + ec.message());
  if (size == 0) Fail(path, "file is empty");
  if (size > options.max_file_bytes) {
    Fail(path, fmt::format("file is {} bytes, more than the limit of {}", size,
                           options.max_file_bytes));
  }
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) Fail(path, "cannot open for reading");
  }
  if (extension == ".obj") {
    CheckTriangleLimit(path, ScanObj(path), options);
  } else if (extension == ".stl") {
    CheckTriangleLimit(path, CountStlTriangles(path, size), options);
  } else if (extension == ".ply") {
    ScanPly(path, options);
  }
  TriangleMesh mesh = extension == ".obj" ? ReadObj(path) : ReadWithAssimp(path);
  CheckTriangleLimit(path, mesh.faces.size(), options);
  Validate(path, mesh);
  return mesh;
}

}  // namespace assemble::io
