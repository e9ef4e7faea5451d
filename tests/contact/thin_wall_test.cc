// Holds across the wall of hollow, thin-walled parts (rings, cups, lamp shades): one finger
// inside, one outside, the inner pad bridging the concave surface (GraspFrame, PadRelief).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "assemble/contact/contact_planner.h"
#include "assemble/contact/grasp.h"
#include "assemble/geometry/collision.h"
#include "assemble/geometry/mesh_clean.h"
#include "tests/contact/contact_test_util.h"

namespace assemble::contact {
namespace {

using testing::StraightMotion;

geometry::CollisionRequest NoContacts() {
  geometry::CollisionRequest request;
  request.compute_contacts = false;
  return request;
}

// The query for lifting part `moving` of `assembly` by `lift` along `up` from its assembled
// pose, every other part an obstacle, the table at the assembly's lowest point.
ContactQuery Lift(const geometry::Assembly& assembly, std::size_t moving, const Eigen::Vector3d& up,
                  double lift) {
  ContactQuery q;
  q.part = &assembly.geometry(moving);
  q.motion_W = StraightMotion(lift * up.normalized());
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < assembly.num_parts(); ++i) {
    for (const Eigen::Vector3d& v : assembly.part(i).mesh.vertices)
      lowest = std::min(lowest, up.normalized().dot(v));
    if (i != moving)
      q.obstacles.push_back(
          {&assembly.geometry(i).collision_mesh(), Eigen::Isometry3d::Identity()});
  }
  q.table_height = lowest;
  q.up = up;
  return q;
}

// Independent check of a grasp: its gripper, rebuilt from the result alone (as the plan's
// checker does), overlaps neither the part at the start, nor any obstacle at 4x finer steps than
// the planner's, nor the table.
void ExpectClear(const ContactResult& r, const ContactPlanner& planner, const ContactQuery& q) {
  const geometry::TriangleMesh gripper_P = GripperMesh(GraspPairOf(r), r.X_PG, planner.gripper());
  const geometry::CollisionMesh gripper(gripper_P);
  EXPECT_FALSE(geometry::Collide(gripper, Eigen::Isometry3d::Identity(), q.part->collision_mesh(),
                                 Eigen::Isometry3d::Identity(), NoContacts())
                   .collides)
      << "the gripper overlaps the part it holds";
  for (const Eigen::Isometry3d& X_WP : DensifyMotion(q.motion_W, r.motion_step / 4, 300)) {
    for (const Obstacle& o : q.obstacles) {
      ASSERT_FALSE(geometry::Collide(gripper, X_WP, *o.mesh, o.X_WO, NoContacts()).collides)
          << "the gripper meets an obstacle on the way";
    }
    for (const Eigen::Vector3d& v : gripper_P.vertices)
      ASSERT_GE(q.up.normalized().dot(X_WP * v), *q.table_height - 1e-9);
  }
}

// The distance from a finger's pad (its pad_height-long tip portion) to the part: a pad that
// holds the part touches it, up to the standoff.
double PadGap(const ContactResult& r, const Gripper& g, int finger,
              const geometry::CollisionMesh& part) {
  ToolBox pad = GripperBoxes(GraspPairOf(r), r.X_PG, g)[static_cast<std::size_t>(finger)];
  pad.X_PB.translation() += (g.finger_length - g.pad_height) / 2 * r.X_PG.linear().col(2);
  pad.size.z() = g.pad_height;
  return geometry::Distance(geometry::CollisionMesh(geometry::MakeBox(pad.size)), pad.X_PB, part,
                            Eigen::Isometry3d::Identity())
      .distance;
}

TEST(ThinWallGraspTest, ARingIsHeldAcrossItsWall) {
  // A ring (radii 80 and 84, 40 tall) on the table, wider across than the hand opens (the
  // assembly's diagonal is 241, the opening 0.5 of it): only holds across the wall remain. Finely
  // tessellated (facets 2 mm wide, the pads 12): on a coarse polygon a flat pad can sit against
  // one facet and just past a corner onto the next one, parallel to it, and no curve is bridged.
  const geometry::Assembly assembly = testing::MakeAssembly(
      {{"ring", geometry::MakeTube(80, 84, 40, 256).Transformed(testing::Translation(0, 0, 20))}});
  const ContactPlanner planner(ContactOptions{}, assembly.Diagonal());
  ASSERT_LT(planner.gripper().max_opening, 160);
  const ContactQuery q = Lift(assembly, 0, Eigen::Vector3d::UnitZ(), 100);
  const ContactReport report = planner.Report(q, 4);
  ASSERT_FALSE(report.grasps.empty()) << report.best.reason;
  const geometry::CollisionMesh& ring = assembly.geometry(0).collision_mesh();
  for (const ContactResult& r : report.grasps) {
    ASSERT_EQ(r.points_P.size(), 2u);
    EXPECT_NEAR(r.width, 4, 0.05);
    // One contact on the inner surface (its outward normal towards the axis), one on the outer.
    int inner = -1;
    for (int c = 0; c < 2; ++c) {
      const Eigen::Vector3d& p = r.points_P[static_cast<std::size_t>(c)];
      const Eigen::Vector3d radial = Eigen::Vector3d(p.x(), p.y(), 0).normalized();
      const double radius = std::hypot(p.x(), p.y());
      if (radius < 82) {
        EXPECT_GT(radius, 79);
        EXPECT_LT(r.normals_P[static_cast<std::size_t>(c)].dot(radial), -0.95);
        inner = c;
      } else {
        EXPECT_LT(radius, 84 + 1e-9);
        EXPECT_GT(r.normals_P[static_cast<std::size_t>(c)].dot(radial), 0.95);
      }
    }
    ASSERT_NE(inner, -1) << "both contacts outside";
    EXPECT_LT(std::hypot(r.points_P[static_cast<std::size_t>(1 - inner)].x(),
                         r.points_P[static_cast<std::size_t>(1 - inner)].y()),
              84 + 1e-9);
    ExpectClear(r, planner, q);
    // Both pads hold the wall: each within a few standoffs of the part, the inner one bridging
    // the concave inside: it stands off its contact by the curve's rise across the pad, and the
    // gripper's origin moved towards it by half of that.
    const double standoff = planner.gripper().standoff;
    for (int f = 0; f < 2; ++f) EXPECT_LT(PadGap(r, planner.gripper(), f, ring), 3 * standoff);
    const Eigen::Vector3d mid = 0.5 * (r.points_P[0] + r.points_P[1]);
    const Eigen::Vector3d outward = r.points_P[static_cast<std::size_t>(1 - inner)] -
                                    r.points_P[static_cast<std::size_t>(inner)];
    EXPECT_LT((r.X_PG.translation() - mid).dot(outward.normalized()), -standoff);
  }
}

TEST(ThinWallGraspTest, ACupIsHeldAcrossItsWallNearTheRim) {
  // A cup (radii 60 and 64, 90 tall, a 6 mm floor) on the table, lifted: too wide for the hand
  // across, so held across its wall; the palm stays above the rim.
  const geometry::Assembly assembly =
      testing::MakeAssembly({{"cup", testing::Cup(60, 64, 90, 6, 256)}});
  const ContactPlanner planner(ContactOptions{}, assembly.Diagonal());
  const ContactQuery q = Lift(assembly, 0, Eigen::Vector3d::UnitZ(), 100);
  const ContactReport report = planner.Report(q, 2);
  ASSERT_FALSE(report.grasps.empty()) << report.best.reason;
  for (const ContactResult& r : report.grasps) {
    EXPECT_NEAR(r.width, 4, 0.05);
    EXPECT_GT(std::min(r.points_P[0].z(), r.points_P[1].z()), 6);  // on the wall, not the floor
    ExpectClear(r, planner, q);
  }
}

// The lamp (contact_test_util.h), every mesh turned by R: up is R·z.
geometry::Assembly TurnedLamp(const Eigen::Matrix3d& R) {
  std::vector<geometry::Part> parts;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  for (auto& [id, mesh] : testing::Lamp()) {
    geometry::Part part;
    part.id = id;
    part.mesh = geometry::CleanMesh(mesh.Transformed(X), {}, &part.mesh_report);
    parts.push_back(std::move(part));
  }
  return geometry::Assembly("lamp", std::move(parts), geometry::Units::kMillimeter,
                            R * Eigen::Vector3d::UnitZ());
}

TEST(ThinWallGraspTest, TheLampShadeIsHeldAcrossItsWallForItsRemoval) {
  // The shade of a table lamp lifted straight off, the base and the bulb in place, the table
  // below; the same with the meshes y-down (up −y), which must not matter.
  const Eigen::Matrix3d y_down =
      Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  for (const Eigen::Matrix3d& R : {Eigen::Matrix3d(Eigen::Matrix3d::Identity()), y_down}) {
    SCOPED_TRACE(R == y_down ? "up -y" : "up +z");
    const geometry::Assembly lamp = TurnedLamp(R);
    ASSERT_EQ(lamp.part(2).id, "shade");
    const ContactPlanner planner(ContactOptions{}, lamp.Diagonal());
    const ContactQuery q = Lift(lamp, 2, lamp.up(), 300);
    const ContactReport report = planner.Report(q, 3);
    ASSERT_FALSE(report.grasps.empty()) << report.best.reason;
    for (const ContactResult& r : report.grasps) {
      EXPECT_NEAR(r.width, 4, 0.05);
      // One contact inside, one outside the shade, in the lamp's own frame: the outer surface
      // has radius 130 − 70 (z − 90) / 150 at height z, the inner one 4.4 less.
      int inside = 0;
      for (const Eigen::Vector3d& p_W : r.points_W) {
        const Eigen::Vector3d p = R.transpose() * p_W;
        const double outer = 130 - 70 * (p.z() - 90) / 150;
        inside += std::hypot(p.x(), p.y()) < outer - 2.2;
      }
      EXPECT_EQ(inside, 1);
      // Approached along the wall from above (the wall leans 25° off the vertical).
      EXPECT_LT(lamp.up().dot(r.approach_W), -0.8);
      ExpectClear(r, planner, q);
    }
  }
}

}  // namespace
}  // namespace assemble::contact
