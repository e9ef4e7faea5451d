#include "assemble/plan/verify.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "assemble/common/error.h"
#include "assemble/contact/suction.h"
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

// The fixture's block held by a 4 mm suction cup on its top face (its centre at the block's
// origin, 5 mm above the centre of mass): writes the plan, lets `edit` change its JSON,
// verifies it.
VerifyReport VerifySuctionEdited(const std::function<void(json&)>& edit) {
  return VerifyEdited([&](json& j) {
    contact::SuctionParams params;
    params.cup_radius = 4;
    params.stem_radius = 1.5;
    params.stem_length = 30;
    params.cup_height = 3;
    params.flange_radius = 6;
    params.flange_thickness = 4;
    const contact::SuctionCup cup = contact::ResolveSuctionCup(params, 50, 1e-3, 0.01);
    j["suction_cups"] = json::array();
    j["suction_cups"].push_back(json{{"cup_radius", cup.cup_radius},
                                     {"cup_height", cup.cup_height},
                                     {"compliance", cup.compliance},
                                     {"stem_radius", cup.stem_radius},
                                     {"stem_length", cup.stem_length},
                                     {"flange_radius", cup.flange_radius},
                                     {"flange_thickness", cup.flange_thickness},
                                     {"standoff", cup.standoff},
                                     {"rated_force", cup.vacuum_force},
                                     {"mu", cup.mu},
                                     {"safety_factor", cup.safety_factor}});
    j["loads"] = {{"density", 1000}, {"acceleration", 4.9}, {"metres_per_unit", 1e-3}};
    const Eigen::Isometry3d X_PC = contact::SuctionFrame({0, 0, 5}, {0, 0, 1});
    json pose = json::array();
    for (int r = 0; r < 4; ++r) {
      pose.push_back(json::array());
      for (int c = 0; c < 4; ++c) pose[r].push_back(X_PC.matrix()(r, c));
    }
    j["steps"][1]["contact"] = {{"kind", "suction"},        {"mu", 0.5},
                                {"point", {0.0, 0.0, 5.0}}, {"normal", {0.0, 0.0, 1.0}},
                                {"quality", 0.9},           {"utilisation", 0.1},
                                {"cup_pose", pose}};
    edit(j);
  });
}

TEST(VerifyTest, ASuctionCupMustSealHoldAndClear) {
  const VerifyReport held = VerifySuctionEdited([](json&) {});
  EXPECT_TRUE(held.ok()) << Describe(held);
  // Moved to the top face's edge: half the lip hangs in the air.
  const VerifyReport edge = VerifySuctionEdited([](json& j) {
    json& c = j["steps"][1]["contact"];
    c["point"] = {4.0, 0.0, 5.0};
    c["cup_pose"][0][3] = 4.0;
  });
  EXPECT_TRUE(Mentions(edge, "does not seal", 1)) << Describe(edge);
  // Steel blocks a thousand times heavier (1 kg of "steel" at 10^6 kg/m³): the cup, rated
  // 0.75 N, cannot lift it.
  const VerifyReport heavy = VerifySuctionEdited([](json& j) { j["loads"]["density"] = 1e6; });
  EXPECT_TRUE(Mentions(heavy, "cannot hold the part", 1)) << Describe(heavy);
  // A cup pose that does not face the surface at the point.
  const VerifyReport turned = VerifySuctionEdited([](json& j) {
    json& pose = j["steps"][1]["contact"]["cup_pose"];
    for (int r = 0; r < 3; ++r) pose[r][2] = pose[r][2].get<double>() * -1;
    for (int r = 0; r < 3; ++r) pose[r][1] = pose[r][1].get<double>() * -1;
  });
  EXPECT_TRUE(Mentions(turned, "cup pose is not at the point", 1)) << Describe(turned);
  EXPECT_TRUE(Mentions(turned, "suction cup overlaps the part", 1)) << Describe(turned);
  // On the block's side, facing −x, the cup's flange sweeps through the plate at the insertion.
  const VerifyReport low = VerifySuctionEdited([](json& j) {
    const Eigen::Isometry3d X_PC = contact::SuctionFrame({-5, 0, -3}, {-1, 0, 0});
    json& c = j["steps"][1]["contact"];
    c["point"] = {-5.0, 0.0, -3.0};
    c["normal"] = {-1.0, 0.0, 0.0};
    for (int r = 0; r < 4; ++r) {
      for (int k = 0; k < 4; ++k) c["cup_pose"][r][k] = X_PC.matrix()(r, k);
    }
  });
  EXPECT_TRUE(Mentions(low, "the suction cup hits \"plate\"", 1) ||
              Mentions(low, "the suction cup goes below the table", 1) ||
              Mentions(low, "does not seal", 1))
      << Describe(low);
  // A suction contact in a plan that has no cup.
  const VerifyReport no_cup = VerifySuctionEdited([](json& j) {
    j.erase("suction_cups");
    j.erase("loads");
  });
  EXPECT_TRUE(Mentions(no_cup, "cannot be checked", 1)) << Describe(no_cup);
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
