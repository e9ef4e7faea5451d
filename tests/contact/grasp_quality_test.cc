#include "assemble/contact/grasp_quality.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "assemble/common/error.h"
#include "assemble/common/rng.h"

namespace assemble::contact {
namespace {

Wrench Unit(int axis, double sign) {
  Wrench w = Wrench::Zero();
  w[axis] = sign;
  return w;
}

// The support function h(u) = max_i w_i · u: every direction's value bounds ε from above (the ball
// of radius ε lies inside the hull).
double Support(const std::vector<Wrench>& wrenches, const Wrench& u) {
  double h = -1e300;
  for (const Wrench& w : wrenches) h = std::max(h, w.dot(u));
  return h;
}

FrictionModel SoftFinger(double mu = 0.2, double torsion = 0.05, int edges = 8) {
  FrictionModel friction;
  friction.mu = mu;
  friction.torsional_coefficient = torsion;
  friction.cone_edges = edges;
  return friction;
}

// A grasp of the cube [-1, 1]³ across its ±x faces at height `z` and depth `y`.
std::vector<GraspContact> CubeGrasp(double y, double z) {
  return {GraspContact{{-1, y, z}, {1, 0, 0}}, GraspContact{{1, y, z}, {-1, 0, 0}}};
}

TEST(FerrariCannyTest, CrossPolytopeHasItsInradius) {
  std::vector<Wrench> wrenches;
  for (int axis = 0; axis < 6; ++axis) {
    wrenches.push_back(Unit(axis, 1));
    wrenches.push_back(Unit(axis, -1));
  }
  // Facets x·(±1, …, ±1) = 1 lie 1/√6 from the origin.
  EXPECT_NEAR(FerrariCannyEpsilon(wrenches), 1 / std::sqrt(6.0), 1e-12);
  // Scaling the wrenches scales ε.
  for (Wrench& w : wrenches) w *= 3;
  EXPECT_NEAR(FerrariCannyEpsilon(wrenches), 3 / std::sqrt(6.0), 1e-12);
}

TEST(FerrariCannyTest, HypercubeHasEpsilonOne) {
  std::vector<Wrench> wrenches;
  for (int mask = 0; mask < 64; ++mask) {
    Wrench w;
    for (int k = 0; k < 6; ++k) w[k] = (mask >> k) & 1 ? 1.0 : -1.0;
    wrenches.push_back(w);
  }
  EXPECT_NEAR(FerrariCannyEpsilon(wrenches), 1.0, 1e-12);
}

TEST(FerrariCannyTest, OriginOutsideOrFlatGivesZero) {
  std::vector<Wrench> shifted;
  for (int axis = 0; axis < 6; ++axis) {
    for (double sign : {1.0, -1.0}) {
      Wrench w = Unit(axis, sign);
      w[0] += 1.5;  // the whole cross-polytope moved off the origin along x
      shifted.push_back(w);
    }
  }
  EXPECT_EQ(FerrariCannyEpsilon(shifted), 0);
  std::vector<Wrench> flat;  // spans only the first five axes
  for (int axis = 0; axis < 5; ++axis) {
    flat.push_back(Unit(axis, 1));
    flat.push_back(Unit(axis, -1));
  }
  EXPECT_EQ(FerrariCannyEpsilon(flat), 0);
  EXPECT_EQ(FerrariCannyEpsilon({Unit(0, 1), Unit(1, 1)}), 0);
}

TEST(FerrariCannyTest, SoftFingerWrenchesAreTheConeEdgesAndTheTorsion) {
  const GraspContact contact{{0, 0, 2}, {0, 0, -1}};
  const std::vector<Wrench> w =
      SoftFingerWrenches(contact, SoftFinger(0.5, 0.1, 4), {0, 0, 0}, 2.0);
  ASSERT_EQ(w.size(), 6u);
  for (int j = 0; j < 4; ++j) {
    const Eigen::Vector3d f = w[static_cast<std::size_t>(j)].head<3>();
    EXPECT_NEAR(f.z(), -1, 1e-12);                // unit normal force, inward
    EXPECT_NEAR(f.head<2>().norm(), 0.5, 1e-12);  // on the cone's rim
    const Eigen::Vector3d torque = Eigen::Vector3d(0, 0, 2).cross(f) / 2.0;
    EXPECT_TRUE(w[static_cast<std::size_t>(j)].tail<3>().isApprox(torque, 1e-12));
  }
  // The torsional pair: pure normal force, ± 0.1 torque about the normal, divided by L = 2.
  EXPECT_TRUE(w[4].isApprox((Wrench() << 0, 0, -1, 0, 0, -0.05).finished(), 1e-12));
  EXPECT_TRUE(w[5].isApprox((Wrench() << 0, 0, -1, 0, 0, 0.05).finished(), 1e-12));
}

TEST(FerrariCannyTest, TwoHardFingersCannotResistTwistAboutTheirAxis) {
  EXPECT_EQ(GraspEpsilon(CubeGrasp(0, 0), SoftFinger(0.2, 0.0), {0, 0, 0}, std::sqrt(3.0)), 0);
}

TEST(FerrariCannyTest, SoftFingerCubeGraspIsForceClosureAndBestCentred) {
  const double L = std::sqrt(3.0);
  const double centred = GraspEpsilon(CubeGrasp(0, 0), SoftFinger(), {0, 0, 0}, L);
  const double off = GraspEpsilon(CubeGrasp(0.5, 0.5), SoftFinger(), {0, 0, 0}, L);
  const double far_off = GraspEpsilon(CubeGrasp(0.9, 0.9), SoftFinger(), {0, 0, 0}, L);
  EXPECT_GT(centred, 0);
  EXPECT_GT(off, 0);
  EXPECT_GT(centred, off);
  EXPECT_GT(off, far_off);
  // More friction, more torsion: a larger ball fits.
  EXPECT_GT(GraspEpsilon(CubeGrasp(0, 0), SoftFinger(0.5, 0.05), {0, 0, 0}, L), centred);
  EXPECT_GT(GraspEpsilon(CubeGrasp(0, 0), SoftFinger(0.2, 0.2), {0, 0, 0}, L), centred);
  // Contacts on adjacent faces (+x and +y) are no force closure.
  EXPECT_EQ(GraspEpsilon({GraspContact{{1, 0, 0}, {-1, 0, 0}}, GraspContact{{0, 1, 0}, {0, -1, 0}}},
                         SoftFinger(), {0, 0, 0}, L),
            0);
}

TEST(FerrariCannyTest, EpsilonIsTheLargestBallInsideTheHull) {
  // ε ≤ h(u) for every direction, and no more than 10 % below the least of many samples.
  std::vector<Wrench> wrenches;
  for (const GraspContact& c : CubeGrasp(0.3, -0.2)) {
    const std::vector<Wrench> w =
        SoftFingerWrenches(c, SoftFinger(0.3, 0.3), {0, 0, 0}, std::sqrt(3.0));
    wrenches.insert(wrenches.end(), w.begin(), w.end());
  }
  const double epsilon = FerrariCannyEpsilon(wrenches);
  ASSERT_GT(epsilon, 0);
  Rng rng(7);
  double least = 1e300;
  for (int k = 0; k < 200000; ++k) {
    Wrench u;
    for (int i = 0; i < 6; ++i) u[i] = rng.Uniform(-1, 1);
    if (u.norm() < 1e-3) continue;
    u.normalize();
    const double h = Support(wrenches, u);
    EXPECT_GE(h, epsilon - 1e-12);
    least = std::min(least, h);
  }
  EXPECT_LT(least, 1.1 * epsilon);
}

TEST(FerrariCannyTest, InvariantToMovingThePartFrame) {
  const std::vector<GraspContact> grasp = CubeGrasp(0.4, 0.1);
  const double L = std::sqrt(3.0);
  const double here = GraspEpsilon(grasp, SoftFinger(), {0, 0, 0}, L);
  // Translated: contacts and centre of mass expressed in a frame moved by (10, -4, 25).
  const Eigen::Vector3d shift(10, -4, 25);
  std::vector<GraspContact> moved;
  for (const GraspContact& c : grasp) moved.push_back({c.point + shift, c.inward_normal});
  EXPECT_NEAR(GraspEpsilon(moved, SoftFinger(), shift, L), here, 1e-12);
  // Rotated as well: the same up to the pyramid's phase about each normal (its edges are spread
  // from a frame-fixed tangent), a discretisation effect well under 1 %.
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.rotate(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  X.pretranslate(shift);
  std::vector<GraspContact> turned;
  for (const GraspContact& c : grasp) turned.push_back({X * c.point, X.linear() * c.inward_normal});
  EXPECT_NEAR(GraspEpsilon(turned, SoftFinger(), X.translation(), L), here, 0.01 * here);
  // Scaling the part (and its characteristic length and patch) changes nothing either.
  std::vector<GraspContact> scaled;
  for (const GraspContact& c : grasp) scaled.push_back({5 * c.point, c.inward_normal});
  FrictionModel friction = SoftFinger();
  friction.torsional_coefficient *= 5;
  EXPECT_NEAR(GraspEpsilon(scaled, friction, {0, 0, 0}, 5 * L), here, 1e-12);
}

TEST(FerrariCannyTest, TheUpperBoundIsNeverBelowEpsilonAndFloorsWhenTheOriginIsOutside) {
  // Two soft fingers at random spots of the cube's ±x faces, random friction: the bound from
  // the 2-D projections is at least ε (up to its stated roundoff allowance, which is part of it),
  // and within a factor of a few of it on these well-conditioned grasps.
  Rng rng(7);
  const auto spot = [&](Rng& r) { return r.Uniform(-0.9, 0.9); };
  const auto mu = [&](Rng& r) { return r.Uniform(0.1, 0.8); };
  const auto torsion = [&](Rng& r) { return r.Uniform(0, 0.2); };
  const auto random_wrench = [&] {
    Wrench w;
    for (int k = 0; k < 6; ++k) w[k] = rng.Uniform(-1, 1);
    return w;
  };
  int tight = 0, closed = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const FrictionModel friction = SoftFinger(mu(rng), torsion(rng));
    const Eigen::Vector3d p0(-1, spot(rng), spot(rng)), p1(1, spot(rng), spot(rng));
    const Eigen::Vector3d n0 = Eigen::Vector3d(1, 0.3 * spot(rng), 0).normalized();
    const Eigen::Vector3d n1 = Eigen::Vector3d(-1, 0, 0.3 * spot(rng)).normalized();
    const std::vector<GraspContact> contacts = {GraspContact{p0, n0}, GraspContact{p1, n1}};
    const std::vector<Wrench> wrenches =
        GraspWrenches(contacts, friction, Eigen::Vector3d::Zero(), std::sqrt(3.0));
    const double epsilon = FerrariCannyEpsilon(wrenches);
    const double bound = FerrariCannyUpperBound(wrenches);
    EXPECT_GE(bound, epsilon) << "trial " << trial;
    if (epsilon > 0) {
      ++closed;
      tight += bound < 4 * epsilon;
    }
  }
  EXPECT_GT(closed, 40);
  EXPECT_GT(tight, closed / 2);
  // The origin outside the hull along its thinnest direction (every wrench's first coordinate in
  // [0.1, 0.2], the others spread 10x wider), a flat set, and too few wrenches: ε is 0 and the
  // bound its floor. (Outside along another direction the bound need not vanish: it only bounds.)
  std::vector<Wrench> outside;
  for (int i = 0; i < 20; ++i) {
    Wrench w = 10 * random_wrench();
    w[0] = rng.Uniform(0.1, 0.2);
    outside.push_back(w);
  }
  EXPECT_EQ(FerrariCannyEpsilon(outside), 0);
  EXPECT_LE(FerrariCannyUpperBound(outside), 1e-12);
  std::vector<Wrench> flat;
  for (int i = 0; i < 20; ++i) {
    Wrench w = random_wrench();
    w[5] = 0;
    flat.push_back(w);
  }
  EXPECT_LE(FerrariCannyUpperBound(flat), 1e-12);
  EXPECT_LE(FerrariCannyUpperBound({Unit(0, 1), Unit(0, -1)}), 1e-12);
}

TEST(FerrariCannyTest, RejectsBadInput) {
  EXPECT_THROW(SoftFingerWrenches({}, SoftFinger(), {0, 0, 0}, 0), PreconditionError);
  EXPECT_THROW(SoftFingerWrenches({}, SoftFinger(0.2, 0, 2), {0, 0, 0}, 1), PreconditionError);
}

}  // namespace
}  // namespace assemble::contact
