// Fuzzes io::ReadMesh and geometry::CleanMesh. The first input byte picks the file extension
// (byte % 4: 0 .obj, 1 .stl, 2 .ply, 3 .off; the digits '0'..'3' map to these in order), the rest
// is the file. InputError is the expected answer to bad input; any other exception escapes and
// aborts, and a crash, sanitizer report or broken invariant of the result is a bug.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include <fmt/format.h>

#include "assemble/common/error.h"
#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/triangle_mesh.h"
#include "assemble/io/mesh_reader.h"
#include "fuzz/fuzz_util.h"

namespace assemble::fuzz {
namespace {

void CheckMesh(const geometry::TriangleMesh& mesh, const char* what) {
  for (const Eigen::Vector3i& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      if (f[k] < 0 || static_cast<std::size_t>(f[k]) >= mesh.num_vertices()) {
        Fail(fmt::format("{}: face index {} out of range ({} vertices)", what, f[k],
                         mesh.num_vertices()));
      }
    }
  }
  for (const Eigen::Vector3d& v : mesh.vertices) {
    if (!v.allFinite()) Fail(fmt::format("{}: non-finite vertex", what));
  }
}

void FuzzOne(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return;
  static const char* const kExtensions[] = {".obj", ".stl", ".ply", ".off"};
  const std::filesystem::path path =
      ScratchDir() / (std::string("input") + kExtensions[data[0] % 4]);
  WriteFile(path, data + 1, size - 1);

  io::MeshReadOptions options;
  options.max_triangles = 100'000;
  options.max_file_bytes = 1 << 20;
  geometry::TriangleMesh mesh;
  try {
    mesh = io::ReadMesh(path, options);
  } catch (const InputError&) {
    return;
  }
  CheckMesh(mesh, "ReadMesh");
  if (mesh.empty()) Fail("ReadMesh returned a mesh without faces");
  if (mesh.num_faces() > options.max_triangles) Fail("ReadMesh ignored max_triangles");

  geometry::MeshReport report;
  const geometry::TriangleMesh clean = geometry::CleanMesh(mesh, geometry::CleanOptions{}, &report);
  CheckMesh(clean, "CleanMesh");
  if (clean.num_faces() > mesh.num_faces()) Fail("CleanMesh added faces");
}

}  // namespace
}  // namespace assemble::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  assemble::fuzz::FuzzOne(data, size);
  return 0;
}
