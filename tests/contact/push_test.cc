#include "assemble/contact/push.h"

#include <gtest/gtest.h>

#include <cmath>

namespace assemble::contact {
namespace {

Wrench Force(const Eigen::Vector3d& f) {
  Wrench w = Wrench::Zero();
  w.head<3>() = f;
  return w;
}

bool InCone(const Eigen::Vector3d& f, const Eigen::Vector3d& u, double mu, double tol = 1e-9) {
  const double fn = f.dot(u);
  return fn >= -tol && (f - fn * u).norm() <= mu * fn + tol;
}

TEST(FrictionConeTest, ProjectionMatchesTheClosedFormOfTheProbe) {
  // ../shared/DEPENDENCIES.md: (1, 0.5, 1) onto ‖(f_x, f_y)‖ ≤ 0.5 f_z gives (0.55777,
  // 0.27889, 1.24721).
  const Eigen::Vector3d f = ProjectOntoFrictionCone({1, 0.5, 1}, {0, 0, 1}, 0.5);
  EXPECT_NEAR(f.x(), 0.55777, 1e-5);
  EXPECT_NEAR(f.y(), 0.27889, 1e-5);
  EXPECT_NEAR(f.z(), 1.24721, 1e-5);
  EXPECT_TRUE(
      ProjectOntoFrictionCone({0.1, 0, 1}, {0, 0, 1}, 0.5).isApprox(Eigen::Vector3d(0.1, 0, 1)));
  EXPECT_TRUE(ProjectOntoFrictionCone({0, 0, -1}, {0, 0, 1}, 0.5).isZero());
}

TEST(PushForceTest, PushThroughTheCentreOfMassIsExact) {
  // Contact on the -x face of a cube centred at the origin, pushing +x: W is a pure +x force.
  const PushSolution s =
      SolvePushForce({-1, 0, 0}, {1, 0, 0}, Force({2, 0, 0}), 0.2, std::sqrt(3.0), 1e-6);
  EXPECT_TRUE(s.closed_form);
  EXPECT_LT(s.residual, 1e-5);
  EXPECT_NEAR(s.force.x(), 2, 1e-4);
  EXPECT_NEAR(s.force.tail<2>().norm(), 0, 1e-9);
}

TEST(PushForceTest, CannotPullAndStaysInTheCone) {
  // The motion wants -x but the contact can only push +x: nothing helps, F = 0, residual 1.
  const PushSolution pull = SolvePushForce({-1, 0, 0}, {1, 0, 0}, Force({-1, 0, 0}), 0.2, 1, 1e-6);
  EXPECT_LT(pull.force.norm(), 1e-6);
  EXPECT_NEAR(pull.residual, 1, 1e-6);
  // A sideways request at 45° to the normal: the best push is on the cone's rim (SLSQP).
  const PushSolution side = SolvePushForce({0, 0, 0}, {1, 0, 0}, Force({1, 1, 0}), 0.2, 1, 1e-9);
  EXPECT_FALSE(side.closed_form);
  EXPECT_TRUE(InCone(side.force, {1, 0, 0}, 0.2, 1e-9));
  EXPECT_NEAR(std::abs(side.force.y()), 0.2 * side.force.x(), 1e-6);  // on the rim
  // It is the projection of the request onto the cone (the objective is ‖F − W‖² here).
  const Eigen::Vector3d expected = ProjectOntoFrictionCone({1, 1, 0}, {1, 0, 0}, 0.2);
  EXPECT_NEAR((side.force - expected).norm(), 0, 1e-5);
  EXPECT_GT(side.residual, 0.5);
}

TEST(PushForceTest, OffCentreContactLeavesATorqueResidual) {
  // Pushing +x at y = 0.3 off the centre of mass: the torque error grows with the offset.
  const double L = 1;
  const PushSolution centred =
      SolvePushForce({-1, 0, 0}, {1, 0, 0}, Force({1, 0, 0}), 0.2, L, 1e-6);
  const PushSolution off = SolvePushForce({-1, 0.3, 0}, {1, 0, 0}, Force({1, 0, 0}), 0.2, L, 1e-6);
  const PushSolution far = SolvePushForce({-1, 0.6, 0}, {1, 0, 0}, Force({1, 0, 0}), 0.2, L, 1e-6);
  EXPECT_LT(centred.residual, off.residual);
  EXPECT_LT(off.residual, far.residual);
  EXPECT_GT(off.residual, 0.1);
  for (const PushSolution* s : {&centred, &off, &far})
    EXPECT_TRUE(InCone(s->force, {1, 0, 0}, 0.2));
}

TEST(RequiredWrenchTest, TranslationNeedsAForceAlongIt) {
  std::vector<Eigen::Isometry3d> motion = {Eigen::Isometry3d::Identity(),
                                           Eigen::Isometry3d(Eigen::Translation3d(0.5, 0, 0))};
  const std::optional<Wrench> w =
      RequiredWrench(motion, 3.0, {0, 0, 0}, Eigen::Matrix3d::Identity(), 1.0);
  ASSERT_TRUE(w.has_value());
  EXPECT_TRUE(w->isApprox(Force({3, 0, 0}), 1e-12));
  // Expressed in the part frame at the start pose.
  Eigen::Isometry3d X0 = Eigen::Isometry3d::Identity();
  X0.rotate(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()));
  motion = {X0, Eigen::Isometry3d(Eigen::Translation3d(0.5, 0, 0)) * X0};
  const std::optional<Wrench> rotated =
      RequiredWrench(motion, 3.0, {0, 0, 0}, Eigen::Matrix3d::Identity(), 1.0);
  ASSERT_TRUE(rotated.has_value());
  EXPECT_TRUE(rotated->isApprox(Force({0, -3, 0}), 1e-12));
  // A screw: torque along the axis too, and no motion at all gives nothing.
  Eigen::Isometry3d screw(Eigen::Translation3d(0, 0, 0.1));
  screw.rotate(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()));
  const std::optional<Wrench> twist = RequiredWrench({Eigen::Isometry3d::Identity(), screw}, 1.0,
                                                     {0, 0, 0}, Eigen::Matrix3d::Identity(), 1.0);
  ASSERT_TRUE(twist.has_value());
  EXPECT_GT((*twist)[5], 0);
  EXPECT_NEAR((*twist)[5] / (*twist)[2], 2.0, 1e-9);
  EXPECT_FALSE(RequiredWrench({Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()}, 1,
                              {0, 0, 0}, Eigen::Matrix3d::Identity(), 1)
                   .has_value());
}

}  // namespace
}  // namespace assemble::contact
