#include "assemble/plan/verify.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "assemble/common/error.h"
#include "tests/plan/plan_fixture.h"
#include "tests/test_util.h"

namespace assemble::plan {
namespace {

using nlohmann::json;

// Writes the fixture's plan, lets `edit` change its JSON, and verifies the result.
VerifyReport VerifyEdited(const std::function<void(json&)>& edit) {
  const auto f = testing::MakeFixture();
  const assemble::testing::TempDir dir;
  const std::filesystem::path path = WritePlan(f->plan, dir.path());
  std::ifstream in(path);
  json j = json::parse(in);
  in.close();
  edit(j);
  std::ofstream(path) << j.dump(1);
  return VerifyPlan(path);
}

bool Mentions(const VerifyReport& report, const std::string& text, int step = -2) {
  for (const Violation& v : report.violations) {
    if (v.what.find(text) != std::string::npos && (step == -2 || v.step == step)) return true;
  }
  return false;
}

std::string Describe(const VerifyReport& report) {
  std::string out;
  for (const Violation& v : report.violations) {
    out += "step " + std::to_string(v.step) + " pose " + std::to_string(v.pose) + ": " + v.what + "\n";
  }
  return out;
}

TEST(VerifyTest, AValidPlanHasNoViolations) {
  const VerifyReport report = VerifyEdited([](json&) {});
  EXPECT_TRUE(report.ok()) << Describe(report);
  EXPECT_EQ(report.steps, 2u);
  EXPECT_GT(report.poses_checked, 20u);  // interpolated, not just the 11 + 2 poses
  EXPECT_GT(report.tolerance, 0);
}

TEST(VerifyTest, EndpointsMustBeTheRestingAndTheAssembledPose) {
  const VerifyReport report = VerifyEdited([](json& j) {
    j["steps"][1]["path"][10][2][3] = 12.0;  // ends 3 mm above its place
    j["steps"][1]["path"][0][0][3] = 38.0;   // starts 2 mm from its resting pose
  });
  EXPECT_TRUE(Mentions(report, "does not end at the part's assembled pose", 1)) << Describe(report);
  EXPECT_TRUE(Mentions(report, "does not start at the part's resting pose", 1)) << Describe(report);
}

TEST(VerifyTest, APathThroughAStaticPartIsReportedWithItsPose) {
  const VerifyReport report = VerifyEdited([](json& j) {
    // Straight from the resting pose to the assembled pose: through the plate's edge.
    json& path = j["steps"][1]["path"];
    path = json::array({path.front(), path.back()});
  });
  ASSERT_TRUE(Mentions(report, "penetrates \"plate\"", 1)) << Describe(report);
  for (const Violation& v : report.violations) {
    if (v.what.find("penetrates") != std::string::npos) {
      EXPECT_EQ(v.pose, 0);
    }
  }
}

TEST(VerifyTest, APathBelowTheTableIsReported) {
  const VerifyReport report = VerifyEdited([](json& j) {
    json& path = j["steps"][1]["path"];
    path[5][2][3] = -20.0;  // dips far below the table (and through the plate's underside)
  });
  EXPECT_TRUE(Mentions(report, "below the table", 1)) << Describe(report);
}

TEST(VerifyTest, GraspsMustBeOnTheSurfaceAndInsideTheFrictionCones) {
  const VerifyReport off_surface = VerifyEdited([](json& j) {
    j["steps"][1]["contact"]["points"][0] = json::array({0.0, -4.0, 0.0});  // 1 mm inside
  });
  EXPECT_TRUE(Mentions(off_surface, "from the part's surface", 1)) << Describe(off_surface);
  const VerifyReport outside_cone = VerifyEdited([](json& j) {
    // Normals tilted 45°: the closing line leaves a cone of atan 0.2 ≈ 11°.
    j["steps"][1]["contact"]["normals"][0] = json::array({0.7071, -0.7071, 0.0});
  });
  EXPECT_TRUE(Mentions(outside_cone, "friction cone", 1)) << Describe(outside_cone);
}

TEST(VerifyTest, FingersThatHitAStaticPartAreReported) {
  const VerifyReport report = VerifyEdited([](json& j) {
    // Fingers pointing up from below: the palm ends up under the block, inside the plate.
    json& pose = j["steps"][1]["contact"]["gripper_pose"];
    pose[0] = json::array({0.0, -1.0, 0.0, 0.0});
    pose[1] = json::array({1.0, 0.0, 0.0, 0.0});
    pose[2] = json::array({0.0, 0.0, 1.0, 0.0});
  });
  EXPECT_TRUE(Mentions(report, "the gripper hits \"plate\"", 1) ||
              Mentions(report, "the gripper goes below the table", 1))
      << Describe(report);
}

TEST(VerifyTest, PushesNeedTheForceInsideTheConePushingInward) {
  const auto edit_push = [](const Eigen::Vector3d& force) {
    return [force](json& j) {
      json& c = j["steps"][1]["contact"];
      c = {{"kind", "push"}, {"mu", 0.2}, {"point", {-5.0, 0.0, 0.0}}, {"normal", {-1.0, 0.0, 0.0}},
           {"force", {force.x(), force.y(), force.z()}}};
    };
  };
  EXPECT_FALSE(Mentions(VerifyEdited(edit_push({1, 0.1, 0})), "push force"));
  EXPECT_TRUE(Mentions(VerifyEdited(edit_push({-1, 0, 0})), "push force", 1));  // pulls
  EXPECT_TRUE(Mentions(VerifyEdited(edit_push({1, 1, 0})), "push force", 1));   // 45°
}

TEST(VerifyTest, TheSequenceMustCoverEveryPartOnce) {
  const VerifyReport report = VerifyEdited([](json& j) {
    j["sequence"] = json::array({"plate", "plate"});
  });
  EXPECT_TRUE(Mentions(report, "appears twice", -1)) << Describe(report);
  EXPECT_TRUE(Mentions(report, "is not in the sequence", -1)) << Describe(report);
}

TEST(VerifyTest, ANonPlanFileIsAnInputErrorNamingIt) {
  const assemble::testing::TempDir dir;
  const std::filesystem::path path = dir.path() / "nope.json";
  std::ofstream(path) << R"({"format": "assemble-inspect/1"})";
  ASSEMBLE_EXPECT_THROWS_MESSAGE(VerifyPlan(path), InputError, "nope.json");
  std::ofstream(path) << "{ not json";
  ASSEMBLE_EXPECT_THROWS_MESSAGE(VerifyPlan(path), InputError, "not valid JSON");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(VerifyPlan(dir.path() / "missing.json"), InputError,
                                 "missing.json");
}

}  // namespace
}  // namespace assemble::plan
