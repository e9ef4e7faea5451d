#include "assemble/geometry/sampling.h"

#include <algorithm>
#include <limits>

#include <gtest/gtest.h>

#include "assemble/geometry/primitives.h"

namespace assemble::geometry {
namespace {

// Distance from p to the surface of an origin-centred box with half extents h.
double BoxSurfaceDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& h) {
  const Eigen::Vector3d q = p.cwiseAbs() - h;
  const double outside = q.cwiseMax(0.0).norm();
  const double inside = std::min(q.maxCoeff(), 0.0);
  return std::abs(outside + inside);
}

TEST(SamplingTest, UniformPointsLieOnSurfaceWithOutwardNormals) {
  const Eigen::Vector3d size(1, 2, 3);
  const TriangleMesh box = MakeBox(size);
  const SurfaceSamples s = SampleSurfaceUniform(box, 2000, 5);
  ASSERT_EQ(s.size(), 2000u);
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_LT(BoxSurfaceDistance(s.points[i], size / 2), 1e-12);
    EXPECT_NEAR(s.normals[i].norm(), 1, 1e-12);
    EXPECT_GT(s.normals[i].dot(s.points[i]), 0);  // outward for a convex body around the origin
  }
}

TEST(SamplingTest, UniformIsAreaWeighted) {
  const TriangleMesh box = MakeBox({1, 1, 4});  // sides 4 each, caps 1 each: total 18
  const SurfaceSamples s = SampleSurfaceUniform(box, 36000, 9);
  const auto on_caps = std::count_if(s.normals.begin(), s.normals.end(),
                                     [](const Eigen::Vector3d& n) { return std::abs(n.z()) > 0.5; });
  EXPECT_NEAR(static_cast<double>(on_caps) / 36000, 2.0 / 18.0, 0.01);
}

TEST(SamplingTest, SameSeedSameSamplesOtherSeedOther) {
  const TriangleMesh mesh = MakeTube(0.5, 1, 1, 32);
  const SurfaceSamples a = SampleSurfaceEven(mesh, 256, 1);
  const SurfaceSamples b = SampleSurfaceEven(mesh, 256, 1);
  const SurfaceSamples c = SampleSurfaceEven(mesh, 256, 2);
  ASSERT_EQ(a.size(), 256u);
  EXPECT_EQ(a.points, b.points);
  EXPECT_NE(a.points, c.points);
}

double MinPairwiseDistance(const std::vector<Eigen::Vector3d>& points) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (std::size_t j = i + 1; j < points.size(); ++j) best = std::min(best, (points[i] - points[j]).norm());
  }
  return best;
}

TEST(SamplingTest, EvenSamplesAreSpreadOut) {
  const TriangleMesh mesh = MakeBox({1, 1, 1});
  const SurfaceSamples even = SampleSurfaceEven(mesh, 300, 4);
  const SurfaceSamples uniform = SampleSurfaceUniform(mesh, 300, 4);
  // Area 6 over 300 points: spacing about sqrt(6/300) = 0.14. Farthest-point keeps far from 0.
  EXPECT_GT(MinPairwiseDistance(even.points), 0.05);
  EXPECT_GT(MinPairwiseDistance(even.points), 3 * MinPairwiseDistance(uniform.points));
  for (std::size_t i = 0; i < even.size(); ++i) {
    EXPECT_LT(BoxSurfaceDistance(even.points[i], Eigen::Vector3d(0.5, 0.5, 0.5)), 1e-12);
  }
}

TEST(SamplingTest, EmptyMeshGivesNoSamples) {
  EXPECT_EQ(SampleSurfaceUniform(TriangleMesh{}, 10, 0).size(), 0u);
  EXPECT_EQ(SampleSurfaceEven(TriangleMesh{}, 10, 0).size(), 0u);
}

}  // namespace
}  // namespace assemble::geometry
