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

}  // namespace
}  // namespace assemble::contact
