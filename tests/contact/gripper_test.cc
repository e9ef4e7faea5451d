#include "assemble/contact/gripper.h"

#include <gtest/gtest.h>

#include "assemble/common/error.h"
#include "tests/test_util.h"

namespace assemble::contact {
namespace {

TEST(GripperTest, DefaultsAreFractionsOfTheReferenceLength) {
  const Gripper g = ResolveGripper({}, 2.0);
  EXPECT_DOUBLE_EQ(g.max_opening, 2.0 * kDefaultMaxOpening);
  EXPECT_DOUBLE_EQ(g.min_opening, 2.0 * kDefaultMinOpening);
  EXPECT_DOUBLE_EQ(g.pad_width, 2.0 * kDefaultPadWidth);
  EXPECT_DOUBLE_EQ(g.finger_length, 2.0 * kDefaultFingerLength);
  EXPECT_DOUBLE_EQ(g.contact_patch_radius, g.pad_width / 4);
  EXPECT_DOUBLE_EQ(g.mu, 0.2);
  EXPECT_EQ(g.cone_edges, 8);
  EXPECT_NEAR(g.torsional_coefficient(), 2.0 / 3.0 * 0.2 * g.pad_width / 4, 1e-15);
}

TEST(GripperTest, JsonOverridesOnlyTheGivenFields) {
  GripperParams base;
  base.mu = 0.5;
  const GripperParams p = ParseGripperJson(
      R"({"max_opening": 0.08, "pad_width": 0.02, "approach_directions": 4, "prefer_from_above": false})",
      "g.json", base);
  const Gripper g = ResolveGripper(p, 1.0);
  EXPECT_DOUBLE_EQ(g.max_opening, 0.08);
  EXPECT_DOUBLE_EQ(g.pad_width, 0.02);
  EXPECT_DOUBLE_EQ(g.contact_patch_radius, 0.005);  // follows the pad
  EXPECT_DOUBLE_EQ(g.finger_length, kDefaultFingerLength);
  EXPECT_EQ(g.approach_directions, 4);
  EXPECT_FALSE(g.prefer_from_above);
  EXPECT_DOUBLE_EQ(g.mu, 0.5);  // kept from the base
}

TEST(GripperTest, BadJsonNamesTheFileAndTheField) {
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ParseGripperJson("{", "g.json"), InputError,
                                 "g.json: not valid JSON");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ParseGripperJson("[1]", "g.json"), InputError,
                                 "expected a JSON object");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ParseGripperJson(R"({"mu": "high"})", "g.json"), InputError,
                                 "g.json: field 'mu': expected a number");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ParseGripperJson(R"({"mu": -1})", "g.json"), InputError, "'mu'");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ParseGripperJson(R"({"pad_width": 0})", "g.json"), InputError,
                                 "positive length");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ParseGripperJson(R"({"cone_edges": 2.5})", "g.json"), InputError,
                                 "expected an integer");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ParseGripperJson(R"({"finger": 1})", "g.json"), InputError,
                                 "unknown gripper field 'finger'");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(LoadGripperFile("/nonexistent/g.json"), InputError, "cannot read");
}

TEST(GripperTest, InconsistentGrippersAreRefused) {
  GripperParams p;
  p.min_opening = 2;
  p.max_opening = 1;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ResolveGripper(p, 1), InputError, "min_opening");
  p = {};
  p.cone_edges = 2;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ResolveGripper(p, 1), InputError, "cone_edges");
  p = {};
  p.finger_length = 0.01;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ResolveGripper(p, 1), InputError, "finger_length");
}

TEST(GripperTest, LoadsAFile) {
  testing::TempDir dir;
  testing::WriteFile(dir / "g.json", R"({"mu": 0.3, "finger_length": 0.1})");
  const GripperParams p = LoadGripperFile(dir / "g.json");
  EXPECT_DOUBLE_EQ(p.mu, 0.3);
  EXPECT_DOUBLE_EQ(*p.finger_length, 0.1);
}

}  // namespace
}  // namespace assemble::contact
