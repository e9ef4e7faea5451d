#include "assemble/geometry/sdf.h"

#include <cmath>

#include <gtest/gtest.h>

#include "assemble/common/rng.h"
#include "assemble/geometry/primitives.h"

namespace assemble::geometry {
namespace {

// Exact signed distance to an origin-centred box with half extents h.
double BoxSdf(const Eigen::Vector3d& p, const Eigen::Vector3d& h) {
  const Eigen::Vector3d q = p.cwiseAbs() - h;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

TEST(SdfTest, BoxSignAndMagnitudeWithinTheBands) {
  const Eigen::Vector3d size(2, 1, 0.5);
  const TriangleMesh box = MakeBox(size);
  SdfOptions options;
  options.voxel_size = 0.01;
  options.interior_band_relative = 0.1;  // 0.23: the whole interior of the 0.5 slab
  const auto field = SignedDistanceField::Build(box, options, nullptr);
  EXPECT_TRUE(field->sign_reliable());
  EXPECT_FALSE(field->repaired());
  EXPECT_NEAR(field->exterior_band(), 0.03, 1e-12);
  const SignedDistanceField::Query query(*field);
  Rng rng(3);
  int checked = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d p(rng.Uniform(-1.1, 1.1), rng.Uniform(-0.6, 0.6), rng.Uniform(-0.3, 0.3));
    const double exact = BoxSdf(p, size / 2);
    const SdfSample s = query.Evaluate(p);
    if (exact > field->exterior_band() - 0.025 || exact < -field->interior_band() + 0.025) {
      // Outside the bands the value is clamped but keeps its sign.
      EXPECT_EQ(s.distance > 0, exact > 0) << p.transpose();
      continue;
    }
    ++checked;
    EXPECT_NEAR(s.distance, exact, 0.5 * options.voxel_size) << p.transpose();
    EXPECT_TRUE(s.in_band);
  }
  EXPECT_GT(checked, 500);
}

TEST(SdfTest, GradientPointsOutwardWithUnitLength) {
  const TriangleMesh cylinder = MakeCylinder(1.0, 2.0, 128);
  SdfOptions options;
  options.voxel_size = 0.02;
  const auto field = SignedDistanceField::Build(cylinder, options, nullptr);
  const SignedDistanceField::Query query(*field);
  for (double angle = 0; angle < 6.28; angle += 0.5) {
    const Eigen::Vector3d radial(std::cos(angle), std::sin(angle), 0);
    for (double r : {0.97, 1.02}) {
      const SdfSample s = query.Evaluate(r * radial + Eigen::Vector3d(0, 0, 0.1));
      EXPECT_NEAR(s.distance, r - 1.0, 0.01);
      EXPECT_NEAR(s.gradient.norm(), 1, 0.05);
      EXPECT_GT(s.gradient.normalized().dot(radial), 0.98);
    }
  }
}

TEST(SdfTest, DefaultVoxelIsRelativeToSize) {
  const TriangleMesh box = MakeBox({300, 400, 0.1});  // diagonal 500.00001
  const auto field = SignedDistanceField::Build(box, SdfOptions{}, nullptr);
  EXPECT_NEAR(field->voxel_size(), box.Diagonal() / SdfOptions{}.resolution, 1e-9);
}

TEST(SdfTest, RealHoleIsRepairedAndWarned) {
  TriangleMesh box = MakeBox({2, 2, 2});
  box.faces.erase(box.faces.begin(), box.faces.begin() + 2);  // one side missing
  SdfOptions options;
  options.voxel_size = 0.05;
  options.interior_band_relative = 0.3;
  std::vector<std::string> warnings;
  const auto field = SignedDistanceField::Build(box, options, &warnings);
  EXPECT_TRUE(field->repaired());
  EXPECT_TRUE(field->sign_reliable());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("filled 1 boundary loops"), std::string::npos);
  EXPECT_LT(SignedDistanceField::Query(*field).Distance({0, 0, 0.5}), -0.4);
}

TEST(SdfTest, QueriesAreIndependentPerThread) {
  const auto field = SignedDistanceField::Build(MakeBox({1, 1, 1}), SdfOptions{}, nullptr);
  SignedDistanceField::Query a(*field);
  SignedDistanceField::Query b = SignedDistanceField::Query(*field);
  EXPECT_DOUBLE_EQ(a.Distance({0.49, 0, 0}), b.Distance({0.49, 0, 0}));
}

}  // namespace
}  // namespace assemble::geometry
