#include "assemble/contact/grasp.h"

#include <gtest/gtest.h>

#include <cmath>

#include "assemble/common/rng.h"
#include "assemble/geometry/ray_cast.h"
#include "assemble/geometry/collision.h"
#include "assemble/geometry/sampling.h"
#include "tests/contact/contact_test_util.h"

namespace assemble::contact {
namespace {

using testing::Box;

Gripper TestGripper(double max_opening, double min_opening = 0.01, double mu = 0.2) {
  GripperParams p;
  p.max_opening = max_opening;
  p.min_opening = min_opening;
  p.mu = mu;
  return ResolveGripper(p, 4.0);
}

std::vector<GraspPair> Pairs(const geometry::TriangleMesh& mesh, const Gripper& gripper,
                             AntipodalStats* stats = nullptr, std::size_t samples = 512) {
  const geometry::SurfaceSamples s = geometry::SampleSurfaceEven(mesh, samples, 1);
  const PartFrameData frame = ComputePartFrameData(mesh, mesh.Bounds().center());
  return FindAntipodalPairs(mesh, s, gripper, frame, 0.01, stats);
}

TEST(RayCastTest, MatchesBruteForce) {
  const geometry::TriangleMesh mesh = geometry::MakePlateWithHole({4, 3, 1}, 0.8, 24);
  const geometry::MeshRayCaster caster(mesh);
  Rng rng(3);
  int hits = 0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector3d origin(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(-3, 3));
    Eigen::Vector3d direction(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    direction.normalize();
    // Brute force: the plane of every face, the point inside by barycentric signs.
    double best = 1e300;
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
      const Eigen::Vector3d a = mesh.vertices[mesh.faces[f][0]],
                            b = mesh.vertices[mesh.faces[f][1]],
                            c = mesh.vertices[mesh.faces[f][2]];
      const Eigen::Vector3d n = (b - a).cross(c - a);
      const double denom = n.dot(direction);
      if (std::abs(denom) < 1e-14) continue;
      const double t = n.dot(a - origin) / denom;
      if (t <= 1e-12 || t > 10) continue;
      const Eigen::Vector3d p = origin + t * direction;
      if ((b - a).cross(p - a).dot(n) >= 0 && (c - b).cross(p - b).dot(n) >= 0 &&
          (a - c).cross(p - c).dot(n) >= 0) {
        best = std::min(best, t);
      }
    }
    const auto hit = caster.Cast(origin, direction, 1e-12, 10);
    if (best < 1e300) {
      ASSERT_TRUE(hit.has_value()) << k;
      EXPECT_NEAR(hit->distance, best, 1e-9) << k;
      EXPECT_NEAR((hit->point - (origin + best * direction)).norm(), 0, 1e-9);
      ++hits;
    } else {
      EXPECT_FALSE(hit.has_value()) << k;
    }
  }
  EXPECT_GT(hits, 200);
}

TEST(AntipodalTest, BoxPairsLieAcrossOppositeFaces) {
  const geometry::TriangleMesh box = Box({-0.5, -1, -1.5}, {0.5, 1, 1.5});
  AntipodalStats stats;
  const std::vector<GraspPair> pairs = Pairs(box, TestGripper(3.5), &stats);
  ASSERT_GT(pairs.size(), 100u);
  EXPECT_EQ(stats.samples, 512u);
  EXPECT_EQ(stats.no_exit, 0u);
  const geometry::CollisionMesh surface(box);
  for (const GraspPair& pair : pairs) {
    // Opposite faces: normals antiparallel and along a box axis; width the box's size there.
    EXPECT_NEAR(pair.normals[0].dot(pair.normals[1]), -1, 1e-9);
    const Eigen::Vector3d axis = pair.axis().cwiseAbs();
    int k;
    EXPECT_NEAR(axis.maxCoeff(&k), 1, 1e-9);
    EXPECT_NEAR(pair.width, (Eigen::Vector3d(1, 2, 3))[k], 1e-9);
    // Both contacts lie on the surface.
    for (const Eigen::Vector3d& p : pair.points)
      EXPECT_LT(geometry::PointToSurfaceDistance(surface, p), 1e-7);
    EXPECT_GT(pair.epsilon, 0);
  }
  // Best first; the best pair is across the short axis near the centre.
  for (std::size_t i = 1; i < pairs.size(); ++i) EXPECT_GE(pairs[i - 1].epsilon, pairs[i].epsilon);
}

TEST(AntipodalTest, OpeningRangeSelectsTheWidths) {
  const geometry::TriangleMesh box = Box({-0.5, -1, -1.5}, {0.5, 1, 1.5});
  AntipodalStats stats;
  for (const GraspPair& pair : Pairs(box, TestGripper(1.5), &stats))
    EXPECT_NEAR(pair.width, 1, 1e-9);
  EXPECT_GT(stats.outside_opening, 0u);
  for (const GraspPair& pair : Pairs(box, TestGripper(3.5, 2.5))) EXPECT_NEAR(pair.width, 3, 1e-9);
  EXPECT_TRUE(Pairs(box, TestGripper(0.9)).empty());
}

TEST(AntipodalTest, FrictionConeDecidesInclinedFaces) {
  // A wedge: the face opposite x = 0 leans 20° (more than atan 0.2 = 11.3°, less than atan 0.5).
  const double lean = 20 * std::numbers::pi / 180;
  geometry::TriangleMesh wedge = Box({0, -1, -1}, {2, 1, 1});
  for (Eigen::Vector3d& v : wedge.vertices) {
    if (v.x() > 1) v.x() = 2 + std::tan(lean) * v.y();
  }
  AntipodalStats stats;
  const std::vector<GraspPair> pairs = Pairs(wedge, TestGripper(3.5, 0.01, 0.2), &stats);
  EXPECT_GT(stats.outside_cone, 50u);
  ASSERT_FALSE(pairs.empty());           // across y and z
  for (const GraspPair& pair : pairs) {  // but none between x = 0 and the leaning face
    EXPECT_LT(std::abs(pair.axis().x()), 0.5) << "a pair survived across the inclined face";
  }
  AntipodalStats loose;
  const std::vector<GraspPair> more = Pairs(wedge, TestGripper(3.5, 0.01, 0.5), &loose);
  EXPECT_LT(loose.outside_cone, stats.outside_cone);
  bool across_lean = false;
  for (const GraspPair& pair : more) across_lean |= std::abs(pair.axis().x()) > 0.99;
  EXPECT_TRUE(across_lean);
}

TEST(AntipodalTest, FlatAndConvexContactsHaveNoReliefMap) {
  // Boxes, spheres, the outside of a cylinder: nothing to bridge, the pads as before.
  for (const geometry::TriangleMesh& mesh :
       {Box({-0.5, -1, -1.5}, {0.5, 1, 1.5}), testing::Sphere(1.0, 600),
        geometry::MakeCylinder(1, 3, 48)}) {
    const std::vector<GraspPair> pairs = Pairs(mesh, TestGripper(3.5));
    ASSERT_FALSE(pairs.empty());
    for (const GraspPair& pair : pairs) {
      ASSERT_NE(pair.relief, nullptr);
      EXPECT_TRUE(pair.relief->heights()[0].empty());
      EXPECT_TRUE(pair.relief->heights()[1].empty());
      for (int k = 0; k < 8; ++k) {  // the frame as without a relief
        GraspPair bare = pair;
        bare.relief = nullptr;
        EXPECT_TRUE(GraspFrame(pair, k, 8).isApprox(GraspFrame(bare, k, 8), 0));
      }
    }
  }
}

TEST(AntipodalTest, SpherePairsPassThroughTheCentre) {
  const geometry::TriangleMesh sphere = testing::Sphere(1.0, 2000);
  const std::vector<GraspPair> pairs = Pairs(sphere, TestGripper(3));
  ASSERT_GT(pairs.size(), 100u);
  for (const GraspPair& pair : pairs) {
    EXPECT_NEAR(pair.width, 2, 0.02);
    // The line between the contacts passes the centre within a facet's size (the ray runs along
    // a facet normal from a point anywhere on the facet; 2000-point hull facets are ~0.08 wide).
    const Eigen::Vector3d a = pair.points[0];
    const Eigen::Vector3d d = pair.axis();
    EXPECT_LT((a - a.dot(d) * d).norm(), 0.08);
  }
}

TEST(GripperMeshTest, FingersClearThePartAndSitOutsideTheContacts) {
  const geometry::TriangleMesh box = Box({-0.5, -1, -1.5}, {0.5, 1, 1.5});
  const Gripper gripper = TestGripper(3.5);
  const std::vector<GraspPair> pairs = Pairs(box, gripper);
  const geometry::CollisionMesh part(box);
  geometry::CollisionRequest request;
  request.compute_contacts = false;
  int clear = 0;
  for (std::size_t i = 0; i < std::min<std::size_t>(pairs.size(), 40); ++i) {
    for (int k = 0; k < 8; ++k) {
      const Eigen::Isometry3d X_PG = GraspFrame(pairs[i], k, 8);
      EXPECT_TRUE(X_PG.linear().isUnitary(1e-12));
      EXPECT_NEAR(X_PG.linear().determinant(), 1, 1e-12);
      EXPECT_NEAR(X_PG.linear().col(2).dot(pairs[i].axis()), 0, 1e-12);
      const geometry::TriangleMesh g = GripperMesh(pairs[i], X_PG, gripper);
      EXPECT_EQ(g.faces.size(), 36u);
      // Pads centred on the contacts: the gripper's extent along the axis spans both contacts.
      const Eigen::Vector3d lo = g.Transformed(X_PG.inverse()).Bounds().min();
      EXPECT_LT(lo.x(), -pairs[i].width / 2 - gripper.standoff);
      const bool hits = geometry::Collide(geometry::CollisionMesh(g), Eigen::Isometry3d::Identity(),
                                          part, Eigen::Isometry3d::Identity(), request)
                            .collides;
      clear += !hits;
    }
  }
  // Across a box the pads only touch, unless the palm reaches the part (short fingers).
  EXPECT_GT(clear, 0);
}

geometry::CollisionRequest NoContacts() {
  geometry::CollisionRequest request;
  request.compute_contacts = false;
  return request;
}

bool BoxHits(const ToolBox& box, const geometry::CollisionMesh& part) {
  return geometry::Collide(geometry::CollisionMesh(geometry::MakeBox(box.size)), box.X_PB, part,
                           Eigen::Isometry3d::Identity(), NoContacts())
      .collides;
}

// The pairs of a tube (axis z, outer radius 2.2) across its wall: contact 0 outside, contact 1
// inside.
std::vector<GraspPair> AcrossTheWall(const geometry::TriangleMesh& tube, const Gripper& gripper) {
  std::vector<GraspPair> across;
  for (const GraspPair& pair : Pairs(tube, gripper)) {
    if (std::hypot(pair.points[0].x(), pair.points[0].y()) > 2.1 && std::abs(pair.axis().z()) < 0.1)
      across.push_back(pair);
  }
  return across;
}

TEST(GripperMeshTest, APadInsideATubeStandsBackToBridgeItsCurve) {
  const geometry::TriangleMesh tube = geometry::MakeTube(2, 2.2, 3, 256);
  const geometry::CollisionMesh part(tube);
  // D = 4: pads 0.2 wide, 0.0008 standoff; the pad's chord inside radius 2 rises 0.0025.
  const Gripper gripper = TestGripper(3.5, 0.01);
  const std::vector<GraspPair> pairs = AcrossTheWall(tube, gripper);
  ASSERT_GT(pairs.size(), 50u);
  int held = 0;
  for (const GraspPair& pair : pairs) {
    ASSERT_NE(pair.relief, nullptr);
    EXPECT_TRUE(pair.relief->heights()[0].empty());   // outside: convex
    EXPECT_FALSE(pair.relief->heights()[1].empty());  // inside: concave
    // Approached along the tube's axis, from above: the fingers run along the wall.
    const std::optional<Eigen::Vector3d> down = ApproachAlong(pair, -Eigen::Vector3d::UnitZ());
    ASSERT_TRUE(down.has_value());
    const Eigen::Isometry3d X_PG = GraspFrame(pair, 8, 8, Eigen::Vector2d::Zero(), down);
    // The origin moved towards the inner pad, and the gripper is rebuilt from the frame alone
    // (a pair from a result has no relief).
    const Eigen::Vector3d mid = 0.5 * (pair.points[0] + pair.points[1]);
    const double shift = (X_PG.translation() - mid).dot(pair.axis());
    EXPECT_GT(shift, 0);
    EXPECT_LT(shift, 0.01);
    GraspPair bare = pair;
    bare.relief = nullptr;
    const std::array<ToolBox, 3> boxes = GripperBoxes(pair, X_PG, gripper);
    const std::array<ToolBox, 3> rebuilt = GripperBoxes(bare, X_PG, gripper);
    for (int b = 0; b < 3; ++b) {
      EXPECT_TRUE(boxes[b].X_PB.isApprox(rebuilt[b].X_PB, 0));
      EXPECT_EQ(boxes[b].size, rebuilt[b].size);
    }
    // The outer finger where it was; the inner one twice the shift further back, clear of the
    // concave inside, where a pad on the contact's tangent plane cuts into it.
    const std::array<ToolBox, 3> flat =
        GripperBoxes(bare, GraspFrame(bare, 8, 8, Eigen::Vector2d::Zero(), down), gripper);
    EXPECT_NEAR((boxes[0].X_PB.translation() - flat[0].X_PB.translation()).norm(), 0, 1e-12);
    EXPECT_NEAR((boxes[1].X_PB.translation() - flat[1].X_PB.translation()).dot(pair.axis()),
                2 * shift, 1e-12);
    EXPECT_TRUE(BoxHits(flat[1], part));
    EXPECT_FALSE(BoxHits(boxes[0], part));
    held += !BoxHits(boxes[1], part) && !BoxHits(boxes[2], part);
  }
  // Near the rims the fingers reach past the tube; elsewhere the palm meets the rim.
  EXPECT_GT(held, 10);
}

TEST(GripperMeshTest, APadIsNotSetBackAgainstAStep) {
  // A cup's floor (0.3 thick, cavity radius 1.5): a pad on it near the wall would meet the wall,
  // a step no pad bridges; the pairs across the floor near it keep their flat pads.
  const geometry::TriangleMesh cup = testing::Cup(1.5, 1.7, 2, 0.3);
  const Gripper gripper = TestGripper(3.5, 0.01);
  int near_wall = 0;
  for (const GraspPair& pair : Pairs(cup, gripper)) {
    if (std::abs(pair.axis().z()) < 0.99 || std::abs(pair.width - 0.3) > 1e-6) continue;
    const double radius = std::hypot(pair.points[0].x(), pair.points[0].y());
    if (radius < 1.5 - 0.22) continue;  // a pad may reach the wall (Layout::radius)
    ++near_wall;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Isometry3d X_PG = GraspFrame(pair, k, 8);
      EXPECT_NEAR((X_PG.translation() - 0.5 * (pair.points[0] + pair.points[1])).dot(pair.axis()),
                  0, 1e-12);
    }
  }
  EXPECT_GT(near_wall, 0);
}

}  // namespace
}  // namespace assemble::contact
