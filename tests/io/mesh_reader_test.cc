#include "assemble/io/mesh_reader.h"

#include <cmath>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "assemble/common/error.h"
#include "assemble/geometry/mesh_clean.h"
#include "assemble/geometry/primitives.h"
#include "tests/test_util.h"

namespace assemble::io {
namespace {

using geometry::MakeBox;
using geometry::TriangleMesh;
using testing::TempDir;
using testing::WriteFile;

TEST(MeshReaderTest, ObjWithQuadsAndNegativeIndices) {
  TempDir dir;
  WriteFile(dir / "quad.obj",
            "# a unit square pyramid\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\n"
            "f 4 3 2 1\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf -2 -5 -1\n");
  const TriangleMesh mesh = ReadMesh(dir / "quad.obj");
  EXPECT_EQ(mesh.num_vertices(), 5u);
  EXPECT_EQ(mesh.num_faces(), 6u);  // the quad fan-triangulated
  EXPECT_TRUE(geometry::AnalyzeTopology(mesh).watertight());
  EXPECT_NEAR(geometry::SignedVolume(mesh), 1.0 / 3.0, 1e-12);
}

TEST(MeshReaderTest, ObjKeepsDoublePrecision) {
  TempDir dir;
  WriteFile(dir / "p.obj", "v 1000000.000001 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n");
  EXPECT_DOUBLE_EQ(ReadMesh(dir / "p.obj").vertices[0].x(), 1000000.000001);
}

TEST(MeshReaderTest, BinaryAndAsciiStlReadAsTheSameSolid) {
  TempDir dir;
  const TriangleMesh box = MakeBox({1, 2, 3});
  testing::WriteBinaryStl(box, dir / "b.stl");
  testing::WriteAsciiStl(box, dir / "a.stl");
  for (const char* name : {"b.stl", "a.stl"}) {
    const TriangleMesh mesh = ReadMesh(dir / name);
    EXPECT_EQ(mesh.num_faces(), 12u) << name;
    const TriangleMesh clean = geometry::CleanMesh(mesh, {}, nullptr);
    EXPECT_TRUE(geometry::AnalyzeTopology(clean).watertight()) << name;
    EXPECT_NEAR(geometry::SignedVolume(clean), 6, 1e-5) << name;
  }
}

TEST(MeshReaderTest, PlyAndOffThroughAssimp) {
  TempDir dir;
  WriteFile(dir / "t.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  WriteFile(dir / "t.ply",
            "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
            "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
            "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  for (const char* name : {"t.off", "t.ply"}) {
    const TriangleMesh mesh = geometry::CleanMesh(ReadMesh(dir / name), {}, nullptr);
    EXPECT_EQ(mesh.num_faces(), 4u) << name;
    EXPECT_NEAR(std::abs(geometry::SignedVolume(mesh)), 1.0 / 6.0, 1e-6) << name;
  }
}

// Each bad input gives an InputError that names the file and says what is wrong.
class BadMeshTest : public ::testing::Test {
 protected:
  void ExpectError(const std::string& name, const std::string& content, const std::string& what,
                   const MeshReadOptions& options = {}) {
    WriteFile(dir_ / name, content);
    ASSEMBLE_EXPECT_THROWS_MESSAGE(ReadMesh(dir_ / name, options), InputError, what);
    ASSEMBLE_EXPECT_THROWS_MESSAGE(ReadMesh(dir_ / name, options), InputError, name);
  }
  TempDir dir_;
};

TEST_F(BadMeshTest, MissingFile) {
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ReadMesh(dir_ / "nope.obj"), InputError, "nope.obj: no such file");
}

TEST_F(BadMeshTest, UnknownExtension) { ExpectError("part.xyz", "1 2 3\n", "unknown mesh extension '.xyz'"); }

TEST_F(BadMeshTest, EmptyFile) { ExpectError("empty.obj", "", "file is empty"); }
TEST_F(BadMeshTest, EmptyStl) { ExpectError("empty.stl", "", "file is empty"); }

TEST_F(BadMeshTest, ObjWithoutFaces) { ExpectError("nofaces.obj", "v 0 0 0\nv 1 0 0\n", "contains no triangles"); }

TEST_F(BadMeshTest, FaceIndexingMissingVertex) {
  ExpectError("bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 918\n",
              "face 1 references vertex 918 but the file has 3 vertices");
}

TEST_F(BadMeshTest, NanAndInfiniteCoordinates) {
  ExpectError("nan.obj", "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "vertex 1 has a non-finite coordinate");
  ExpectError("inf.obj", "v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n", "vertex 2 has a non-finite coordinate");
}

TEST_F(BadMeshTest, BinaryGarbage) {
  std::string garbage;
  for (int i = 0; i < 4096; ++i) garbage += static_cast<char>((i * 7919 + 13) % 256);
  for (const char* name : {"garbage.obj", "garbage.stl", "garbage.ply", "garbage.off", "garbage.glb"}) {
    WriteFile(dir_ / name, garbage);
    try {
      const TriangleMesh mesh = ReadMesh(dir_ / name);
      // Garbage that happens to parse must still be a valid mesh.
      for (const Eigen::Vector3i& f : mesh.faces) {
        EXPECT_LT(static_cast<std::size_t>(f.maxCoeff()), mesh.num_vertices());
        EXPECT_GE(f.minCoeff(), 0);
      }
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

TEST_F(BadMeshTest, PlyHeaderWithoutEnd) {
  // assimp loops forever on this one; the reader must refuse it first.
  ExpectError("noend.ply", "ply\nformat ascii 1.0\n", "no 'end_header' line");
  ExpectError("notply.ply", "solid x\n", "not a PLY file");
  MeshReadOptions options;
  options.max_triangles = 10;
  ExpectError("many.ply",
              "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nelement face 1000\n"
              "property list uchar int vertex_indices\nend_header\n",
              "has 1000 triangles", options);
}

TEST_F(BadMeshTest, PlyWithShortFaceListDoesNotAbort) {
  // Found by fuzzing: assimp's Triangulate step asserted (abort) on this truncated face record.
  const std::string ply =
      "ply\nformat ascii 1.0\ncomment tetrahedron\nelement vertex 4\nproperty float x\n"
      "property float y\nproperty float z\nelement face 4\n"
      "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
      "3 0 2ertex 0 0 1\n   vertex 0 1  ";
  WriteFile(dir_ / "short.ply", ply);
  try {
    const TriangleMesh mesh = ReadMesh(dir_ / "short.ply");
    for (const Eigen::Vector3i& f : mesh.faces) EXPECT_LT(static_cast<std::size_t>(f.maxCoeff()), mesh.num_vertices());
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("short.ply"), std::string::npos);
  }
}

TEST_F(BadMeshTest, TruncatedFiles) {
  TempDir dir;
  const TriangleMesh box = MakeBox({1, 1, 1});
  testing::WriteBinaryStl(box, dir / "full.stl");
  const std::string stl = testing::ReadFile(dir / "full.stl");
  // Header promises 12 triangles but the data stops after 3: not a valid binary STL.
  WriteFile(dir_ / "truncated.stl", stl.substr(0, 84 + 3 * 50 + 20));
  EXPECT_THROW(ReadMesh(dir_ / "truncated.stl"), InputError);
  // An OBJ cut in the middle of a face record.
  ExpectError("truncated.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 9", "references vertex 9");
}

TEST_F(BadMeshTest, TooManyTrianglesRefusedBeforeParsing) {
  MeshReadOptions options;
  options.max_triangles = 10;
  testing::WriteBinaryStl(geometry::MakeCylinder(1, 1, 32), dir_ / "big.stl");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ReadMesh(dir_ / "big.stl", options), InputError,
                                 "has 128 triangles, more than the limit of 10");
  testing::WriteObj(geometry::MakeCylinder(1, 1, 32), dir_ / "big.obj");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ReadMesh(dir_ / "big.obj", options), InputError,
                                 "has 128 triangles");
  options.max_file_bytes = 100;
  options.max_triangles = 1000;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ReadMesh(dir_ / "big.obj", options), InputError,
                                 "more than the limit of 100");
}

TEST_F(BadMeshTest, TwoMillionTriangleStlIsRefusedQuickly) {
  // 2 M triangles = 100 MB of binary STL. Only the header is read before refusing.
  const std::uint32_t count = 2'000'000;
  {
    std::ofstream out(dir_ / "huge.stl", std::ios::binary);
    char header[80] = {};
    out.write(header, 80);
    out.write(reinterpret_cast<const char*>(&count), 4);
    std::string record(50 * 10000, '\0');
    for (std::uint32_t i = 0; i < count / 10000; ++i) out.write(record.data(), static_cast<std::streamsize>(record.size()));
  }
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ReadMesh(dir_ / "huge.stl"), InputError,
                                 "has 2000000 triangles, more than the limit of 1000000 (raise it "
                                 "with --max-triangles)");
}

TEST(MeshExtensionTest, KnownExtensions) {
  EXPECT_TRUE(IsMeshExtension(".OBJ"));
  EXPECT_TRUE(IsMeshExtension(".stl"));
  EXPECT_TRUE(IsMeshExtension(".glb"));
  EXPECT_FALSE(IsMeshExtension(".json"));
  EXPECT_FALSE(IsMeshExtension(""));
}

}  // namespace
}  // namespace assemble::io
