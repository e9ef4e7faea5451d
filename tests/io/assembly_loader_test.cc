#include "assemble/io/assembly_loader.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "assemble/common/error.h"
#include "assemble/geometry/primitives.h"
#include "tests/test_util.h"

namespace assemble::io {
namespace {

using geometry::MakeBox;
using geometry::TriangleMesh;
using testing::TempDir;
using testing::WriteFile;
using testing::WriteObj;

TriangleMesh BoxAt(const Eigen::Vector3d& size, const Eigen::Vector3d& centre) {
  return MakeBox(size).Transformed(Eigen::Isometry3d(Eigen::Translation3d(centre)));
}

TEST(PlainFolderTest, OnePartPerMeshInAssembledPose) {
  TempDir dir;
  WriteObj(BoxAt({1, 1, 1}, {0, 0, 0.5}), dir / "base.obj");
  testing::WriteBinaryStl(BoxAt({0.5, 0.5, 0.5}, {0, 0, 1.25}), dir / "top.stl");
  WriteFile(dir / "notes.txt", "ignored");
  WriteFile(dir / "config.json", R"({"contact_eps": 0.2})");  // Fabrica's: no poses, ignored
  const LoadedAssembly loaded = LoadAssembly(dir.path());
  EXPECT_EQ(loaded.format, AssemblyFormat::kPlainFolder);
  const geometry::Assembly& a = loaded.assembly;
  ASSERT_EQ(a.num_parts(), 2u);
  EXPECT_EQ(a.part(0).id, "base");
  EXPECT_EQ(a.part(1).id, "top");
  EXPECT_TRUE(a.part(1).X_WP.isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_FALSE(a.part(1).X_WP_rest.has_value());
  EXPECT_EQ(a.units(), geometry::Units::kUnknown);
  EXPECT_EQ(a.up(), Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(a.Bounds().max().z(), 1.5, 1e-6);
  EXPECT_TRUE(a.part(1).mesh_report.topology.watertight());  // the STL soup was welded
  EXPECT_EQ(a.name(), dir.path().filename().string());
}

TEST(PlainFolderTest, OverridesForUnitsAndUp) {
  TempDir dir;
  WriteObj(BoxAt({1, 1, 1}, {0, 0, 0}), dir / "a.obj");
  WriteObj(BoxAt({1, 1, 1}, {0, 2, 0}), dir / "b.obj");
  LoadOptions options;
  options.units = geometry::Units::kCentimeter;
  options.up = Eigen::Vector3d(0, 2, 0);
  const LoadedAssembly loaded = LoadAssembly(dir.path(), options);
  EXPECT_EQ(loaded.assembly.units(), geometry::Units::kCentimeter);
  EXPECT_TRUE(loaded.assembly.up().isApprox(Eigen::Vector3d::UnitY()));
}

TEST(AsapConfigTest, CentredPartsPlacedByFinalStateRestingByInitialState) {
  TempDir dir;
  WriteObj(MakeBox({2, 1, 1}), dir / "0.obj");
  WriteObj(MakeBox({1, 1, 1}), dir / "1.obj");
  WriteFile(dir / "config.json", R"({
    "0": {"initial_state": [5, 0, 0.5, 0, 0, 0], "final_state": [0, 0, 0.5, 0, 0, 1.5707963267948966]},
    "1": {"initial_state": [8, 0, 0.5, 0, 0, 0], "final_state": [0, 0, 1.5, 0, 0, 0]}
  })");
  const LoadedAssembly loaded = LoadAssembly(dir.path());
  EXPECT_EQ(loaded.format, AssemblyFormat::kAsapConfig);
  const geometry::Assembly& a = loaded.assembly;
  ASSERT_EQ(a.num_parts(), 2u);
  const std::size_t i0 = *a.FindPart("0");
  // Rotated 90° about z: the 2-long x edge now lies along y.
  const Eigen::Vector3d corner = a.part(i0).X_WP * Eigen::Vector3d(1, 0.5, 0.5);
  EXPECT_TRUE(corner.isApprox(Eigen::Vector3d(-0.5, 1, 1), 1e-12));
  ASSERT_TRUE(a.part(i0).X_WP_rest.has_value());
  EXPECT_TRUE(a.part(i0).X_WP_rest->translation().isApprox(Eigen::Vector3d(5, 0, 0.5)));
}

TEST(AsapConfigTest, ExtrinsicXyzEulerOrder) {
  TempDir dir;
  WriteObj(MakeBox({1, 1, 1}), dir / "a.obj");
  WriteObj(MakeBox({1, 1, 1}), dir / "b.obj");
  WriteFile(dir / "config.json", R"({"a": {"final_state": [0, 0, 0, 0.3, -0.2, 1.1]},
                                     "b": {"final_state": [3, 0, 0, 0, 0, 0]}})");
  const LoadedAssembly loaded = LoadAssembly(dir / "config.json");
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  EXPECT_TRUE(loaded.assembly.part(*loaded.assembly.FindPart("a")).X_WP.linear().isApprox(expected));
}

TEST(ManifestTest, PosesUnitsUpAndRelativeMeshPaths) {
  TempDir dir;
  std::filesystem::create_directories(dir / "meshes");
  WriteObj(MakeBox({1, 1, 1}), dir / "meshes" / "base.obj");
  WriteObj(MakeBox({1, 1, 1}), dir / "meshes" / "lid.obj");
  WriteFile(dir / "assembly.json", R"({
    "format": "assemble-assembly/1", "name": "demo", "units": "mm", "up": [0, 1, 0],
    "parts": [
      {"id": "base", "mesh": "meshes/base.obj"},
      {"id": "lid", "mesh": "meshes/lid.obj",
       "assembled_pose": [[0,-1,0,0],[1,0,0,1],[0,0,1,0],[0,0,0,1]],
       "resting_pose": [[1,0,0,4],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}
    ]})");
  for (const std::filesystem::path& path : {dir.path(), dir / "assembly.json"}) {
    const LoadedAssembly loaded = LoadAssembly(path);
    EXPECT_EQ(loaded.format, AssemblyFormat::kManifest);
    const geometry::Assembly& a = loaded.assembly;
    EXPECT_EQ(a.name(), "demo");
    EXPECT_EQ(a.units(), geometry::Units::kMillimeter);
    EXPECT_TRUE(a.up().isApprox(Eigen::Vector3d::UnitY()));
    const geometry::Part& lid = a.part(*a.FindPart("lid"));
    EXPECT_TRUE(lid.X_WP.translation().isApprox(Eigen::Vector3d(0, 1, 0)));
    EXPECT_NEAR(lid.X_WP.linear()(1, 0), 1, 1e-12);
    ASSERT_TRUE(lid.X_WP_rest.has_value());
    EXPECT_NEAR(lid.X_WP_rest->translation().x(), 4, 1e-12);
  }
}

// Every malformed input is one InputError naming the file and the problem.
class BadAssemblyTest : public ::testing::Test {
 protected:
  void ExpectError(const std::filesystem::path& path, const std::string& what) {
    ASSEMBLE_EXPECT_THROWS_MESSAGE(LoadAssembly(path), InputError, what);
  }
  void WriteTwoBoxes() {
    WriteObj(MakeBox({1, 1, 1}), dir_ / "a.obj");
    WriteObj(BoxAt({1, 1, 1}, {2, 0, 0}), dir_ / "b.obj");
  }
  void ExpectManifestError(const std::string& manifest, const std::string& what,
                           const std::string& file = "assembly.json") {
    WriteTwoBoxes();
    WriteFile(dir_ / "assembly.json", manifest);
    ExpectError(dir_.path(), file);
    ExpectError(dir_.path(), what);
  }
  TempDir dir_;
};

TEST_F(BadAssemblyTest, MissingFolder) { ExpectError(dir_ / "nowhere", "nowhere: no such file or folder"); }
TEST_F(BadAssemblyTest, EmptyFolder) { ExpectError(dir_.path(), "no mesh files in the folder"); }

TEST_F(BadAssemblyTest, OnePart) {
  WriteObj(MakeBox({1, 1, 1}), dir_ / "only.obj");
  ExpectError(dir_.path(), "an assembly needs at least two parts, found 1");
}

TEST_F(BadAssemblyTest, DuplicateIds) {
  WriteTwoBoxes();
  testing::WriteBinaryStl(MakeBox({1, 1, 1}), dir_ / "a.stl");
  ExpectError(dir_.path(), "duplicate part id 'a'");
}

TEST_F(BadAssemblyTest, BadPartMeshNamesTheFile) {
  WriteTwoBoxes();
  WriteFile(dir_ / "c.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  ExpectError(dir_.path(), "c.obj: line 2: vertex 2 has a non-finite coordinate");
}

TEST_F(BadAssemblyTest, ZeroVolumePart) {
  WriteTwoBoxes();
  WriteFile(dir_ / "flat.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n");
  ExpectError(dir_.path(), "flat.obj: the part has zero volume");
}

TEST_F(BadAssemblyTest, AllDegeneratePart) {
  WriteTwoBoxes();
  WriteFile(dir_ / "line.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
  ExpectError(dir_.path(), "line.obj: every face is degenerate");
}

TEST_F(BadAssemblyTest, NotAnAssemblyFile) {
  WriteFile(dir_ / "part.obj", "v 0 0 0\n");
  ExpectError(dir_ / "part.obj", "not an assembly");
}

TEST_F(BadAssemblyTest, MalformedConfigJson) {
  WriteTwoBoxes();
  WriteFile(dir_ / "config.json", R"({"a": {"final_state": [0, 0, 0, 0, 0)");
  ExpectError(dir_.path(), "config.json: malformed JSON: parse error at line 1");
}

TEST_F(BadAssemblyTest, AsapStateWithWrongLength) {
  WriteTwoBoxes();
  WriteFile(dir_ / "config.json", R"({"a": {"final_state": [0, 0, 0]}, "b": {"final_state": [0,0,0,0,0,0]}})");
  ExpectError(dir_.path(), "part 'a' final_state: expected [x, y, z, ex, ey, ez] numbers");
}

TEST_F(BadAssemblyTest, AsapPartWithoutMesh) {
  WriteTwoBoxes();
  WriteFile(dir_ / "config.json", R"({"a": {"final_state": [0,0,0,0,0,0]}, "z": {"final_state": [0,0,0,0,0,0]}})");
  ExpectError(dir_.path(), "part 'z': no mesh file named 'z.*'");
}

TEST_F(BadAssemblyTest, MalformedManifest) {
  ExpectManifestError("{ \"parts\": [ ", "malformed JSON");
  ExpectManifestError(R"({"name": "x"})", "missing 'parts' array");
  ExpectManifestError(R"({"parts": [{"id": "a"}]})", "parts[0]: missing 'mesh'");
  ExpectManifestError(R"({"format": "other/2", "parts": []})", "unsupported format");
  ExpectManifestError(R"({"units": "furlong", "parts": []})", "'units' must be one of");
  ExpectManifestError(R"({"parts": [{"mesh": "a.obj"}, {"mesh": "missing.obj"}]})",
                      "missing.obj: no such file", "missing.obj");
  ExpectManifestError(
      R"({"parts": [{"mesh": "a.obj"}, {"mesh": "b.obj", "assembled_pose": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})",
      "parts[1] assembled_pose: the pose's rotation is not a rotation matrix");
  ExpectManifestError(
      R"({"parts": [{"mesh": "a.obj"}, {"mesh": "b.obj", "assembled_pose": [[1,0,0],[0,1,0],[0,0,1]]}]})",
      "a pose must be a 4x4 array of numbers");
  ExpectManifestError(
      R"({"parts": [{"mesh": "a.obj"}, {"mesh": "b.obj", "assembled_pose": [[1,0,0,1e999],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})",
      "malformed JSON: number overflow parsing '1e999'");
  ExpectManifestError(R"({"parts": [{"id": "a", "mesh": "a.obj"}, {"id": "a", "mesh": "b.obj"}]})",
                      "duplicate part id 'a'");
}

TEST(UpAxisTest, Parses) {
  EXPECT_EQ(*ParseUpAxis("+z"), Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(*ParseUpAxis("-Y"), Eigen::Vector3d(0, -1, 0));
  EXPECT_EQ(*ParseUpAxis("x"), Eigen::Vector3d(1, 0, 0));
  EXPECT_TRUE(ParseUpAxis("0, 0, 2")->isApprox(Eigen::Vector3d(0, 0, 1)));
  EXPECT_FALSE(ParseUpAxis("w").has_value());
  EXPECT_FALSE(ParseUpAxis("0,0,0").has_value());
  EXPECT_FALSE(ParseUpAxis("1,2").has_value());
  EXPECT_FALSE(ParseUpAxis("1,2,3,4").has_value());
}

}  // namespace
}  // namespace assemble::io
