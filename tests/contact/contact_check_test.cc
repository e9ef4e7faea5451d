#include "assemble/disassembly/contact_check.h"

#include <gtest/gtest.h>

#include "assemble/disassembly/removal.h"
#include "tests/contact/contact_test_util.h"

namespace assemble::disassembly {
namespace {

using contact::testing::Box;

TEST(ContactExecutabilityCheckTest, AcceptsAGraspableRemovalAndRejectsABuriedOne) {
  // A peg in a cup with its top out of the cup: graspable while leaving upwards. The same peg
  // sunk flush into the cup cannot be grasped (fingers in the cup) nor pushed upwards (the
  // pusher would have to be under it), by a gripper-only cell; a suction cup lifts it by its
  // top face.
  const geometry::TriangleMesh cup = [] {
    geometry::TriangleMesh m = geometry::MakePlateWithHole({4, 4, 2}, 0.5, 32);
    m.Append(Box({-2, -2, -1.5}, {2, 2, -1}));
    return m;
  }();
  for (const double top : {3.0, 1.0}) {
    const geometry::Assembly assembly = contact::testing::MakeAssembly(
        {{"cup", cup},
         {"peg", geometry::MakeCylinder(0.45, top + 1, 32)
                     .Transformed(contact::testing::Translation(0, 0, (top - 1) / 2))}});
    contact::ContactOptions gripper_only;
    gripper_only.suction.clear();
    gripper_only.allow_press = false;  // pressed home, the sunk peg goes in (the test below)
    const ContactExecutabilityCheck check(assembly, gripper_only);
    EXPECT_NEAR(check.table_height(), -1.5, 1e-12);
    Removal removal;
    removal.feasible = true;
    removal.path_W = contact::testing::StraightMotion({0, 0, top + 2});
    const bool executable = check.IsExecutable(1, Bit(0), removal);
    EXPECT_EQ(executable, top > 2)
        << "peg top at " << top << ": " << check.FindContact(1, Bit(0), removal).reason;
    EXPECT_EQ(check.rejections(), top > 2 ? 0u : 1u);
    // With the cup gone there is always a way.
    EXPECT_TRUE(check.IsExecutable(1, 0, removal));
    const ContactExecutabilityCheck with_suction(assembly);
    const contact::ContactResult held = with_suction.FindContact(1, Bit(0), removal);
    EXPECT_TRUE(with_suction.IsExecutable(1, Bit(0), removal)) << held.reason;
    if (top < 2) {
      ASSERT_EQ(held.status, contact::ContactStatus::kSuction);
      EXPECT_NEAR(held.points_W[0].z(), top, 1e-9);  // on the top face
      EXPECT_EQ(with_suction.suctions(), 1u);
    }
  }
}

TEST(ContactExecutabilityCheckTest, APegSunkInAHoleIsPressedHomeOnlyWhereTheHoleCapturesIt) {
  // A peg sunk flush into a plate's hole, removed straight up, by a gripper whose fingers (0.3
  // thick) do not fit beside it in the hole. In a close hole (0.05 radial clearance) the gripper
  // holds it until the last part of the way, where the hole has captured it, lets go, and the
  // pusher presses its top face down. In a loose hole (0.3) nothing captures it before the
  // fingers reach the plate, and the cell has no other way.
  for (const double hole : {0.5, 0.75}) {
    geometry::TriangleMesh plate = geometry::MakePlateWithHole({4, 4, 2}, hole, 48);
    plate.Append(Box({-2, -2, -1.5}, {2, 2, -1}));
    const geometry::Assembly assembly = contact::testing::MakeAssembly(
        {{"plate", plate}, {"peg", geometry::MakeCylinder(0.45, 2, 48)}});
    contact::ContactOptions options;
    options.suction.clear();
    options.gripper.finger_thickness = 0.3;
    const ContactExecutabilityCheck check(assembly, options);
    Removal removal;
    removal.feasible = true;
    removal.path_W = contact::testing::StraightMotion({0, 0, 3});
    const contact::ContactResult result = check.FindContact(1, Bit(0), removal);
    if (hole < 0.6) {
      ASSERT_EQ(result.status, contact::ContactStatus::kGrasp) << result.reason;
      ASSERT_TRUE(result.press.has_value());
      const contact::Press& press = *result.press;
      // Released on the way down, straight above the assembled pose, with part of the peg in the
      // hole; the pusher on the top face pressing straight down.
      EXPECT_GT(press.length, 0.1);
      EXPECT_LT(press.length, 2);
      EXPECT_LT((press.X_WP_release.translation() - Eigen::Vector3d(0, 0, press.length)).norm(),
                1e-9);
      EXPECT_NEAR(press.point_P.z(), 1, 1e-6);
      EXPECT_NEAR(press.normal_P.z(), 1, 1e-6);
      EXPECT_LT(press.force_P.normalized().z(), -0.999);
      // Where it lets go, the grasp's contacts are above the plate.
      for (const Eigen::Vector3d& p : result.points_P) EXPECT_GT(p.z() + press.length, 1);
      EXPECT_GT(result.press_releases, 0u);
      // Without the press, no way.
      contact::ContactOptions no_press = options;
      no_press.allow_press = false;
      EXPECT_FALSE(ContactExecutabilityCheck(assembly, no_press).IsExecutable(1, Bit(0), removal));
    } else {
      EXPECT_EQ(result.status, contact::ContactStatus::kNone);
      EXPECT_NE(result.reason.find("not captured"), std::string::npos) << result.reason;
      EXPECT_EQ(result.press_releases, 0u);
    }
  }
}

}  // namespace
}  // namespace assemble::disassembly
