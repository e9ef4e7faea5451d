#include "assemble/geometry/mass_properties.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "assemble/common/error.h"
#include "assemble/geometry/primitives.h"
#include "assemble/geometry/sdf.h"

namespace assemble::geometry {
namespace {

MassProperties Compute(const TriangleMesh& mesh, std::vector<std::string>* warnings = nullptr) {
  return ComputeMassProperties(mesh, AnalyzeTopology(mesh), warnings);
}

// Regular N-gon prism with circumradius R and height h, centred: exact volume and inertia.
struct Prism {
  double volume, ixx, izz;
};
Prism PolygonPrism(double R, double h, int n) {
  const double c = std::cos(2 * std::numbers::pi / n);
  const double area = 0.5 * n * R * R * std::sin(2 * std::numbers::pi / n);
  const double v = area * h;
  return {v, v * (R * R * (2 + c) / 12 + h * h / 12), v * R * R * (2 + c) / 6};
}

TEST(MassPropertiesTest, Box) {
  const double a = 1, b = 2, c = 3;
  const MassProperties p = Compute(MakeBox({a, b, c}));
  EXPECT_EQ(p.method, MassMethod::kClosedMesh);
  EXPECT_NEAR(p.volume, a * b * c, 1e-12);
  EXPECT_LT(p.center_of_mass.norm(), 1e-12);
  const double v = a * b * c;
  EXPECT_NEAR(p.inertia(0, 0), v * (b * b + c * c) / 12, 1e-12);
  EXPECT_NEAR(p.inertia(1, 1), v * (a * a + c * c) / 12, 1e-12);
  EXPECT_NEAR(p.inertia(2, 2), v * (a * a + b * b) / 12, 1e-12);
  EXPECT_NEAR(p.inertia(0, 1), 0, 1e-12);
  // Ascending principal moments: smallest about the longest (z) axis.
  EXPECT_NEAR(p.principal_moments[0], v * (a * a + b * b) / 12, 1e-12);
  EXPECT_NEAR(std::abs(p.principal_axes.col(0).z()), 1, 1e-9);
  EXPECT_NEAR(p.principal_axes.determinant(), 1, 1e-12);
}

TEST(MassPropertiesTest, CylinderMatchesExactPrismAndAnalyticLimit) {
  const double r = 0.5, h = 2;
  const int n = 256;
  const MassProperties p = Compute(MakeCylinder(r, h, n));
  const Prism exact = PolygonPrism(r, h, n);
  EXPECT_NEAR(p.volume, exact.volume, 1e-12);
  EXPECT_NEAR(p.inertia(0, 0), exact.ixx, 1e-12);
  EXPECT_NEAR(p.inertia(2, 2), exact.izz, 1e-12);
  // And the smooth cylinder to the faceting error, O(1/n²).
  const double v = std::numbers::pi * r * r * h;
  EXPECT_NEAR(p.volume / v, 1, 1e-3);
  EXPECT_NEAR(p.inertia(2, 2) / (v * r * r / 2), 1, 1e-3);
  EXPECT_NEAR(p.inertia(0, 0) / (v * (3 * r * r + h * h) / 12), 1, 1e-3);
}

TEST(MassPropertiesTest, HollowTube) {
  const double ri = 0.6, ro = 1.0, h = 0.5;
  const int n = 128;
  const MassProperties p = Compute(MakeTube(ri, ro, h, n));
  const Prism outer = PolygonPrism(ro, h, n), inner = PolygonPrism(ri, h, n);
  EXPECT_NEAR(p.volume, outer.volume - inner.volume, 1e-12);
  EXPECT_NEAR(p.inertia(2, 2), outer.izz - inner.izz, 1e-12);
  EXPECT_NEAR(p.inertia(0, 0), outer.ixx - inner.ixx, 1e-12);
  EXPECT_LT(p.center_of_mass.norm(), 1e-12);
}

TEST(MassPropertiesTest, PosedBoxHasPosedCentreAndAxes) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(100, -20, 5);
  const MassProperties p = Compute(MakeBox({1, 2, 4}).Transformed(X));
  EXPECT_NEAR((p.center_of_mass - X.translation()).norm(), 0, 1e-9);
  EXPECT_NEAR(p.volume, 8, 1e-9);
  // Smallest moment about the box's long (local z) axis.
  EXPECT_NEAR(std::abs(p.principal_axes.col(0).dot(X.linear().col(2))), 1, 1e-9);
  EXPECT_NEAR(std::abs(p.principal_axes.col(2).dot(X.linear().col(0))), 1, 1e-9);
}

TEST(MassPropertiesTest, CrackedMeshStaysExact) {
  // A T-junction: split a top-face edge at its midpoint on the top only. The side face still uses
  // the whole edge, so the mesh has open edges but no gap.
  TriangleMesh box = MakeBox({2, 2, 2});
  const int mid = static_cast<int>(box.vertices.size());
  // Top face is z = +1: vertices 4..7; faces {4,5,7} and {4,7,6}. Split edge 4-5 (y = -1).
  box.vertices.push_back(0.5 * (box.vertices[4] + box.vertices[5]));
  ASSERT_EQ(box.faces[2], Eigen::Vector3i(4, 5, 7));
  box.faces[2] = Eigen::Vector3i(4, mid, 7);
  box.faces.emplace_back(mid, 5, 7);
  const MeshTopology t = AnalyzeTopology(box);
  ASSERT_GT(t.open_edges, 0u);
  std::vector<std::string> warnings;
  const MassProperties p = ComputeMassProperties(box, t, &warnings);
  EXPECT_EQ(p.method, MassMethod::kCrackedMesh);
  EXPECT_NEAR(p.volume, 8, 1e-12);
  EXPECT_TRUE(warnings.empty());
}

TEST(MassPropertiesTest, OpenMeshFallsBackWithWarning) {
  TriangleMesh box = MakeBox({2, 2, 2});
  box.faces.erase(box.faces.begin(), box.faces.begin() + 2);
  std::vector<std::string> warnings;
  const MassProperties p = Compute(box, &warnings);
  EXPECT_EQ(p.method, MassMethod::kHoleFilled);
  EXPECT_NEAR(p.volume, 8, 1e-12);
  EXPECT_LT(p.center_of_mass.norm(), 1e-12);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "mass properties after filling 1 holes in the open mesh");
}

TEST(MassPropertiesTest, VoxelMomentsMatchClosedMesh) {
  const TriangleMesh tube = MakeTube(0.6, 1.0, 0.5, 64);
  const VolumeMoments exact = MeshVolumeMoments(tube);
  SdfOptions options;
  options.voxel_size = 0.01;
  const VolumeMoments voxel = VoxelVolumeMoments(*SignedDistanceField::Build(tube, options, nullptr));
  EXPECT_NEAR(voxel.volume / exact.volume, 1, 0.03);
  const MassProperties a = MassPropertiesFromMoments(exact, MassMethod::kClosedMesh);
  const MassProperties b = MassPropertiesFromMoments(voxel, MassMethod::kVoxelised);
  EXPECT_NEAR(b.inertia(2, 2) / a.inertia(2, 2), 1, 0.05);
}

TEST(MassPropertiesTest, FlatMeshIsRefused) {
  TriangleMesh square;
  square.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  square.faces = {{0, 1, 2}, {0, 2, 3}};
  EXPECT_THROW(Compute(square), PreconditionError);
}

}  // namespace
}  // namespace assemble::geometry
