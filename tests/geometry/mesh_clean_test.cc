#include "assemble/geometry/mesh_clean.h"

#include <gtest/gtest.h>

#include "assemble/geometry/primitives.h"

namespace assemble::geometry {
namespace {

// Every face with its own three vertices, as STL files store them.
TriangleMesh Soup(const TriangleMesh& mesh) {
  TriangleMesh soup;
  for (const Eigen::Vector3i& f : mesh.faces) {
    const int base = static_cast<int>(soup.vertices.size());
    for (int k = 0; k < 3; ++k) soup.vertices.push_back(mesh.vertices[f[k]]);
    soup.faces.emplace_back(base, base + 1, base + 2);
  }
  return soup;
}

TEST(MeshCleanTest, PrimitivesAreWatertightSingleShells) {
  for (const TriangleMesh& mesh :
       {MakeBox({1, 2, 3}), MakeCylinder(1, 2, 32), MakeTube(0.5, 1, 2, 32),
        MakePlateWithHole({50, 40, 20}, 10, 64)}) {
    const MeshTopology t = AnalyzeTopology(mesh);
    EXPECT_TRUE(t.watertight());
    EXPECT_EQ(t.shells, 1u);
    EXPECT_GT(SignedVolume(mesh), 0);
  }
}

TEST(MeshCleanTest, WeldsTriangleSoupIntoClosedMesh) {
  const TriangleMesh box = MakeBox({1, 1, 1});
  const TriangleMesh soup = Soup(box);
  EXPECT_EQ(AnalyzeTopology(soup).open_edges, 36u);
  MeshReport report;
  const TriangleMesh clean = CleanMesh(soup, CleanOptions{}, &report);
  EXPECT_EQ(clean.num_vertices(), 8u);
  EXPECT_EQ(clean.num_faces(), 12u);
  EXPECT_EQ(report.welded_vertices, 36u - 8u);
  EXPECT_TRUE(report.topology.watertight());
  EXPECT_TRUE(report.Warnings().empty());
}

TEST(MeshCleanTest, WeldToleranceIsRelativeToSize) {
  TriangleMesh soup = Soup(MakeBox({1000, 1000, 1000}));
  soup.vertices[0] += Eigen::Vector3d(1e-5, 0, 0);  // 1e-8 of the diagonal: welded
  EXPECT_TRUE(CleanMesh(soup, CleanOptions{}, nullptr).num_vertices() == 8);
  soup.vertices[0] += Eigen::Vector3d(1, 0, 0);  // 1e-3 of the diagonal: kept apart
  MeshReport report;
  CleanMesh(soup, CleanOptions{}, &report);
  EXPECT_GT(report.topology.open_edges, 0u);
}

TEST(MeshCleanTest, DropsDegenerateAndDuplicateFaces) {
  TriangleMesh mesh = MakeBox({1, 1, 1});
  mesh.faces.emplace_back(0, 0, 1);          // repeated vertex
  mesh.vertices.emplace_back(0.25, -0.5, -0.5);  // collinear with vertices 0 and 1
  mesh.faces.emplace_back(0, 1, static_cast<int>(mesh.vertices.size()) - 1);
  mesh.faces.push_back(mesh.faces[3]);  // duplicate
  MeshReport report;
  const TriangleMesh clean = CleanMesh(mesh, CleanOptions{}, &report);
  EXPECT_EQ(report.degenerate_faces, 2u);
  EXPECT_EQ(report.duplicate_faces, 1u);
  EXPECT_EQ(report.unreferenced_vertices, 1u);
  EXPECT_EQ(clean.num_faces(), 12u);
  EXPECT_TRUE(report.topology.watertight());
}

TEST(MeshCleanTest, FlipsInsideOutMesh) {
  TriangleMesh mesh = MakeCylinder(1, 1, 16);
  for (Eigen::Vector3i& f : mesh.faces) std::swap(f[0], f[1]);
  ASSERT_LT(SignedVolume(mesh), 0);
  MeshReport report;
  const TriangleMesh clean = CleanMesh(mesh, CleanOptions{}, &report);
  EXPECT_TRUE(report.flipped_inside_out);
  EXPECT_GT(SignedVolume(clean), 0);
}

TEST(MeshCleanTest, ReportsOpenInconsistentAndMultiShellMeshes) {
  TriangleMesh open = MakeBox({1, 1, 1});
  open.faces.pop_back();
  EXPECT_EQ(AnalyzeTopology(open).open_edges, 3u);

  TriangleMesh flipped_face = MakeBox({1, 1, 1});
  std::swap(flipped_face.faces[0][0], flipped_face.faces[0][1]);
  EXPECT_EQ(AnalyzeTopology(flipped_face).inconsistent_edges, 3u);
  EXPECT_FALSE(AnalyzeTopology(flipped_face).watertight());

  TriangleMesh two = MakeBox({1, 1, 1});
  two.Append(MakeBox({1, 1, 1}).Transformed(Eigen::Isometry3d(Eigen::Translation3d(3, 0, 0))));
  MeshReport report;
  CleanMesh(two, CleanOptions{}, &report);
  EXPECT_EQ(report.topology.shells, 2u);
  EXPECT_TRUE(report.topology.watertight());
  ASSERT_EQ(report.Warnings().size(), 1u);
  EXPECT_EQ(report.Warnings()[0], "2 shells");
}

TEST(MeshCleanTest, FillHolesClosesMissingFaces) {
  TriangleMesh box = MakeBox({2, 2, 2});
  box.faces.erase(box.faces.begin(), box.faces.begin() + 2);  // remove one whole side
  ASSERT_EQ(AnalyzeTopology(box).open_edges, 4u);
  std::size_t loops = 0;
  const TriangleMesh filled = FillHoles(box, &loops);
  EXPECT_EQ(loops, 1u);
  EXPECT_TRUE(AnalyzeTopology(filled).watertight());
  EXPECT_NEAR(SignedVolume(filled), 8.0, 1e-12);
}

TEST(MeshCleanTest, AllDegenerateGivesEmptyMesh) {
  TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.faces = {{0, 1, 2}};
  EXPECT_TRUE(CleanMesh(flat, CleanOptions{}, nullptr).empty());
}

}  // namespace
}  // namespace assemble::geometry
