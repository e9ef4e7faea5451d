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
  // pusher would have to be under it).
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
    const ContactExecutabilityCheck check(assembly);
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
  }
}

}  // namespace
}  // namespace assemble::disassembly
