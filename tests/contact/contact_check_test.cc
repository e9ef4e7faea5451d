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

}  // namespace
}  // namespace assemble::disassembly
