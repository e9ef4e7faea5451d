#include "assemble/geometry/collision.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "assemble/common/rng.h"
#include "assemble/geometry/mesh_penetration.h"
#include "assemble/geometry/primitives.h"
#include "assemble/geometry/winding_number.h"

namespace assemble::geometry {
namespace {

Eigen::Isometry3d Translation(double x, double y, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, z));
}

// The probe geometry of ../shared/DEPENDENCIES.md, in mm: a 50x50x20 plate with a Ø20 hole and a
// Ø19.8 x 40 peg, 0.1 mm radial clearance. Both 128-gons with the same phase, so the exact gap
// between the facets is 0.1 cos(π/128).
class PegInHoleTest : public ::testing::Test {
 protected:
  static constexpr int kSegments = 128;
  PegInHoleTest()
      : plate_(MakePlateWithHole({50, 50, 20}, 10.0, kSegments)),
        peg_(MakeCylinder(9.9, 40, kSegments)) {}
  const double gap_ = 0.1 * std::cos(std::numbers::pi / kSegments);
  CollisionMesh plate_;
  CollisionMesh peg_;
};

TEST_F(PegInHoleTest, CentredPegIsFreeAtTheExactClearance) {
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  EXPECT_FALSE(Collide(peg_, I, plate_, I).collides);
  const DistanceResult d = Distance(peg_, I, plate_, I);
  EXPECT_FALSE(d.colliding);
  EXPECT_NEAR(d.distance, gap_, 1e-6);
  EXPECT_NEAR((d.point_on_a_W - d.point_on_b_W).norm(), d.distance, 1e-6);
}

TEST_F(PegInHoleTest, ShiftedPegTouchesOnlyPastTheClearance) {
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  EXPECT_FALSE(Collide(peg_, Translation(0.05, 0, 0), plate_, I).collides);
  const CollisionResult hit = Collide(peg_, Translation(0.2, 0, 0), plate_, I);
  EXPECT_TRUE(hit.collides);
  ASSERT_FALSE(hit.contacts.empty());
  // Contacts are where the 0.2 shift exceeds the 0.1 gap: within ±60° of +x on the hole wall.
  for (const Contact& c : hit.contacts) {
    EXPECT_GT(c.point_W.x(), 10 * std::cos(std::numbers::pi / 3) - 0.2);
    EXPECT_NEAR(std::hypot(c.point_W.x(), c.point_W.y()), 10, 0.3);
  }
  EXPECT_TRUE(Distance(peg_, Translation(0.2, 0, 0), plate_, I).colliding);
}

TEST_F(PegInHoleTest, PosesOfBothObjectsAreApplied) {
  // Moving both by the same rigid motion changes nothing.
  Eigen::Isometry3d X = Translation(100, -3, 7);
  X.rotate(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()));
  EXPECT_FALSE(Collide(peg_, X, plate_, X).collides);
  EXPECT_NEAR(Distance(peg_, X, plate_, X).distance, gap_, 1e-6);
  EXPECT_TRUE(Collide(peg_, X * Translation(0.2, 0, 0), plate_, X).collides);
}

TEST(CollisionTest, SeparatedBoxesHaveExactDistance) {
  const CollisionMesh box(MakeBox({1, 1, 1}));
  const DistanceResult d =
      Distance(box, Eigen::Isometry3d::Identity(), box, Translation(3.5, 0.2, 0));
  EXPECT_NEAR(d.distance, 2.5, 1e-9);
  EXPECT_NEAR(d.point_on_a_W.x(), 0.5, 1e-9);
  EXPECT_NEAR(d.point_on_b_W.x(), 3.0, 1e-9);
}

TEST(CollisionTest, PointToSurfaceDistance) {
  const CollisionMesh box(MakeBox({2, 2, 2}));
  EXPECT_NEAR(PointToSurfaceDistance(box, {0, 0, 0}), 1, 1e-6);
  EXPECT_NEAR(PointToSurfaceDistance(box, {0.7, 0, 0}), 0.3, 1e-6);
  EXPECT_NEAR(PointToSurfaceDistance(box, {3, 0, 0}), 2, 1e-6);
}

TEST(CollisionTest, ContainmentWithoutSurfaceCrossing) {
  const CollisionMesh big(MakeBox({10, 10, 10}));
  const CollisionMesh small(MakeBox({1, 1, 1}));
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  EXPECT_FALSE(Collide(big, I, small, I).collides);  // no triangles cross
  EXPECT_TRUE(OneContainsTheOther(big, I, small, I));
  EXPECT_TRUE(OneContainsTheOther(small, I, big, I));
  EXPECT_FALSE(OneContainsTheOther(small, Translation(20, 0, 0), big, I));
}

TEST(CollisionTest, RayInsideTestAgreesWithTheWindingNumber) {
  // A plate with a hole (concave, axis-aligned faces: rays meet edges) and a 128-gon peg.
  for (const TriangleMesh& mesh : {MakePlateWithHole({50, 50, 20}, 10.0, 32), MakeCylinder(9.9, 40, 128)}) {
    const MeshRayCaster rays(mesh);
    const CollisionMesh collision(mesh);
    Rng rng(11);
    int inside = 0;
    for (int k = 0; k < 3000; ++k) {
      const Eigen::Vector3d p(rng.Uniform(-30, 30), rng.Uniform(-30, 30), rng.Uniform(-25, 25));
      if (PointToSurfaceDistance(collision, p) < 1e-6) continue;
      const bool expected = WindingNumber(mesh, p) >= 0.5;
      EXPECT_EQ(IsInside(mesh, rays, p), expected) << p.transpose();
      inside += expected;
    }
    EXPECT_GT(inside, 100);
  }
}

TEST(CollisionTest, MeshPenetrationDepthOfAPegSunkIntoABlock) {
  const TriangleMesh block = MakeBox({20, 20, 20});
  const TriangleMesh peg = MakeCylinder(2, 10, 64);
  const CollisionMesh block_mesh(block), peg_mesh(peg);
  const PenetrationBody a = MakePenetrationBody(block_mesh, 256);
  const PenetrationBody b = MakePenetrationBody(peg_mesh, 256);
  // The peg's bottom 3 units inside the block's top face (z = 10): depth 3 at the bottom cap.
  const double depth = MeshPenetrationDepth(a, Eigen::Isometry3d::Identity(), b,
                                            Translation(0, 0, 10 + 5 - 3), 1e-3);
  EXPECT_NEAR(depth, 3.0, 1e-6);
  EXPECT_EQ(MeshPenetrationDepth(a, Eigen::Isometry3d::Identity(), b, Translation(0, 0, 15.5), 1e-3),
            0.0);
}

TEST(CollisionTest, APenetrationTrackerGivesMeshPenetrationDepthAlongAPath) {
  // A pin through a plate's hole: along the hole's axis (sliding along its wall, within the
  // tolerance), then pushed sideways into the wall, pulled out, and swept over the plate.
  const TriangleMesh plate = MakePlateWithHole({30, 30, 6}, 3.0, 48);
  const TriangleMesh pin = MakeCylinder(2.95, 20, 48);
  const CollisionMesh plate_mesh(plate), pin_mesh(pin);
  const PenetrationBody a = MakePenetrationBody(plate_mesh, 256);
  const PenetrationBody b = MakePenetrationBody(pin_mesh, 256);
  std::vector<Eigen::Isometry3d> path;
  for (int k = 0; k <= 60; ++k) path.push_back(Translation(0, 0, -20 + 0.5 * k));  // down the hole
  for (int k = 1; k <= 20; ++k) path.push_back(Translation(0.05 * k, 0, 10));      // into the wall
  for (int k = 1; k <= 40; ++k) {  // tilting out of it, then up and over the plate
    Eigen::Isometry3d X = Translation(1 - 0.025 * k, 0.3 * k, 10 + 0.4 * k);
    X.rotate(Eigen::AngleAxisd(0.02 * k, Eigen::Vector3d::UnitX()));
    path.push_back(X);
  }
  for (const double tolerance : {0.0, 0.2}) {
    PenetrationTracker tracker(a, b, tolerance), stopping(a, b, tolerance);
    int deep = 0;
    for (std::size_t k = 0; k < path.size(); ++k) {
      const double expected =
          MeshPenetrationDepth(a, Eigen::Isometry3d::Identity(), b, path[k], tolerance);
      EXPECT_EQ(tracker.Depth(Eigen::Isometry3d::Identity(), path[k]), expected)
          << "pose " << k << ", tolerance " << tolerance;
      deep += expected > tolerance;
      // With stop_above, the same lower bound as MeshPenetrationDepth's.
      EXPECT_EQ(stopping.Depth(Eigen::Isometry3d::Identity(), path[k], tolerance),
                MeshPenetrationDepth(a, Eigen::Isometry3d::Identity(), b, path[k], tolerance,
                                     tolerance))
          << "pose " << k << ", tolerance " << tolerance;
    }
    EXPECT_GT(deep, 5) << tolerance;  // the push into the wall penetrates
    EXPECT_GT(tracker.skipped(), tracker.measured()) << tolerance;
  }
}

TEST(CollisionTest, APenetrationTrackerAgreesAlongARandomWalkOfJumps) {
  // Jumps of every size, from a hundredth of the tolerance to several times the clearance, so
  // that probes leave their budgets by a little and by a lot: a pin in and about a plate's hole
  // (probes outside the other's box, inside it but outside the surface, nearer the surface than
  // the tolerance, and deeper).
  const TriangleMesh plate = MakePlateWithHole({30, 30, 6}, 3.0, 48);
  const CollisionMesh plate_mesh(plate);
  const PenetrationBody a = MakePenetrationBody(plate_mesh, 256);
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  Rng rng(7);
  for (const double pin_radius : {2.0, 2.9}) {
    const CollisionMesh pin_mesh(MakeCylinder(pin_radius, 20, 48));
    const PenetrationBody b = MakePenetrationBody(pin_mesh, 256);
    for (const double tolerance : {0.0, 0.1, 0.3}) {
      PenetrationTracker tracker(a, b, tolerance);
      Eigen::Vector3d t(0, 0, 0);
      double angle = 0;
      int deep = 0;
      for (int k = 0; k < 200; ++k) {
        const double scale = std::pow(10.0, rng.Uniform(-2.5, 0.5));
        t += scale * Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
        const double side = 3.0 - pin_radius + tolerance + 0.15;  // at times into the wall
        t = t.cwiseMax(Eigen::Vector3d(-side, -side, -14)).cwiseMin(Eigen::Vector3d(side, side, 14));
        angle = std::clamp(angle + 0.01 * scale * rng.Uniform(-1, 1), -0.02, 0.02);
        Eigen::Isometry3d X = Translation(t.x(), t.y(), t.z());
        X.rotate(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()));
        const double expected = MeshPenetrationDepth(a, I, b, X, tolerance);
        ASSERT_EQ(tracker.Depth(I, X), expected)
            << "pin " << pin_radius << ", tolerance " << tolerance << ", pose " << k;
        deep += expected > tolerance;
      }
      EXPECT_GT(deep, 10) << pin_radius << " " << tolerance;
      EXPECT_GT(tracker.skipped(), tracker.measured()) << pin_radius << " " << tolerance;
    }
  }
}

}  // namespace
}  // namespace assemble::geometry
