// `assemble plan` and `assemble verify` end to end: every plan the planner writes must pass the
// independent check.
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "assemble/geometry/primitives.h"
#include "tests/test_util.h"

namespace assemble {
namespace {

using testing::CommandResult;
using testing::Assemble;
using testing::ExpectBadInput;
using testing::RunCommand;

// Plans `assembly` into `out`, then verifies it; returns the plan's JSON.
nlohmann::json PlanAndVerify(const std::filesystem::path& assembly,
                             const std::filesystem::path& out, const std::string& flags = "") {
  const CommandResult plan = RunCommand(Assemble(
      "plan " + assembly.string() + " -o " + out.string() + (flags.empty() ? "" : " ") + flags));
  EXPECT_EQ(plan.exit_code, 0) << plan.out << plan.err;
  EXPECT_NE(plan.out.find("step  part"), std::string::npos) << plan.out;  // the step table
  EXPECT_NE(plan.out.find("time       sequence"), std::string::npos) << plan.out;
  for (const char* name : {"plan.json", "index.html", "plan-data.js", "three.min.js"}) {
    EXPECT_TRUE(std::filesystem::exists(out / name)) << name;
  }
  const CommandResult verify = RunCommand(Assemble("verify " + (out / "plan.json").string()));
  EXPECT_EQ(verify.exit_code, 0) << verify.out << verify.err;
  EXPECT_NE(verify.out.find("0 violations"), std::string::npos) << verify.out;
  std::ifstream in(out / "plan.json");
  return nlohmann::json::parse(in);
}

TEST(PlanCliTest, PlansTheBundledExampleAndItVerifies) {
  // ASSEMBLE_PLAN_FIXTURE: where to leave the plan for the browser test (viewer_browser_beam).
  const char* fixture = std::getenv("ASSEMBLE_PLAN_FIXTURE");
  const testing::TempDir dir;
  const std::filesystem::path out = fixture != nullptr ? std::filesystem::path(fixture) : dir.path();
  const nlohmann::json plan = PlanAndVerify(testing::SourceDir() / "examples" / "beam", out);
  EXPECT_EQ(plan["format"], "assemble-plan/1");
  EXPECT_EQ(plan["sequence"].size(), 5u);
  EXPECT_EQ(plan["steps"].size(), 5u);
  EXPECT_TRUE(plan.contains("gripper"));
  for (const auto& step : plan["steps"]) EXPECT_NE(step["contact"]["kind"], "none") << step["part"];
}

TEST(PlanCliTest, AThinWallRestsUprightWhenOnlyThatLeavesAGraspUpToItsPlace) {
  // A 180 × 6 × 100 wall set upright in a rim on a 200 × 60 × 20 plate. Lying flat (its most
  // stable placement) it can be picked only by its 6 mm edges across its 100 mm height (180 is
  // beyond the gripper's opening of half the assembly's diagonal), and with those fingers it
  // cannot be set upright: the lower one would be in the plate. So a gripper-only cell rests it
  // on its long edge (tipping angle atan(3 / 50) = 3.4°), the plan says so, and takes it by its
  // faces from above. With a suction cup (the default cell) it lies flat, and the cup on its top
  // face carries it: the placement is chosen for the tool that can insert it.
  const testing::TempDir dir;
  const std::filesystem::path folder = dir / "wall";
  std::filesystem::create_directories(folder);
  auto box = [](const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
    geometry::TriangleMesh m = geometry::MakeBox(max - min);
    for (Eigen::Vector3d& v : m.vertices) v += 0.5 * (min + max);
    return m;
  };
  // The plate's rim holds the wall's foot (0.5 clearance), so the plate comes first.
  geometry::TriangleMesh plate = box({-100, -30, -20}, {100, 30, 0});
  plate.Append(box({-96, -8.5, 0}, {96, -3.5, 10}));
  plate.Append(box({-96, 3.5, 0}, {96, 8.5, 10}));
  plate.Append(box({-96, -3.5, 0}, {-90.5, 3.5, 10}));
  plate.Append(box({90.5, -3.5, 0}, {96, 3.5, 10}));
  testing::WriteObj(plate, folder / "plate.obj");
  testing::WriteObj(box({-90, -3, 0}, {90, 3, 100}), folder / "wall.obj");
  const CommandResult plan = RunCommand(
      Assemble("plan " + folder.string() + " -o " + (dir / "out").string() + " --no-suction"));
  EXPECT_EQ(plan.exit_code, 0) << plan.out << plan.err;
  EXPECT_NE(plan.out.find("resting    part wall: "), std::string::npos) << plan.out;
  EXPECT_NE(plan.out.find("tips over at 3.4°"), std::string::npos) << plan.out;
  const CommandResult verify =
      RunCommand(Assemble("verify " + (dir / "out" / "plan.json").string()));
  EXPECT_EQ(verify.exit_code, 0) << verify.out << verify.err;
  std::ifstream in(dir / "out" / "plan.json");
  const nlohmann::json json = nlohmann::json::parse(in);
  ASSERT_EQ(json["steps"].size(), 2u);
  const nlohmann::json& wall = json["steps"][1];
  EXPECT_EQ(wall["part"], "wall");
  EXPECT_EQ(wall["contact"]["kind"], "grasp");
  // Resting upright: the part's z axis (the third column of the first pose) points up.
  EXPECT_NEAR(std::abs(wall["path"][0][2][2].get<double>()), 1, 1e-9);

  const nlohmann::json flat = PlanAndVerify(folder, dir / "suction");
  const nlohmann::json& held = flat["steps"][1];
  EXPECT_EQ(held["contact"]["kind"], "suction");
  // Lying flat: the part's z axis lies in the table's plane.
  EXPECT_NEAR(held["path"][0][2][2].get<double>(), 0, 1e-9);
  // The cup on a broad face (normal ±y in the part frame), within its rated force.
  EXPECT_NEAR(std::abs(held["contact"]["normal"][1].get<double>()), 1, 1e-6);
  EXPECT_LE(held["contact"]["utilisation"].get<double>(), 1);
}

TEST(PlanCliTest, VerifyReportsAViolationWithItsStepAndExitsOne) {
  const testing::TempDir dir;
  PlanAndVerify(testing::SourceDir() / "examples" / "beam", dir.path());
  std::ifstream in(dir / "plan.json");
  nlohmann::json plan = nlohmann::json::parse(in);
  in.close();
  // Move the last step's final pose: it no longer ends at the assembled pose.
  plan["steps"][4]["path"].back()[2][3] = plan["steps"][4]["path"].back()[2][3].get<double>() + 5;
  std::ofstream(dir / "plan.json") << plan.dump();
  const CommandResult verify = RunCommand(Assemble("verify " + (dir / "plan.json").string()));
  EXPECT_EQ(verify.exit_code, 1) << verify.out;
  EXPECT_NE(verify.out.find("violation  step 5, pose"), std::string::npos) << verify.out;
  EXPECT_NE(verify.out.find("assembled pose"), std::string::npos) << verify.out;
}

TEST(PlanCliTest, TheGripperFilesFrictionStandsUnlessMuIsGiven) {
  const testing::TempDir dir;
  std::ofstream(dir / "g.json") << R"({"mu": 0.55})";
  const std::string beam = (testing::SourceDir() / "examples" / "beam").string();
  auto planned_mu = [&](const std::string& extra, const std::string& name) {
    const CommandResult r = RunCommand(Assemble("plan " + beam + " -o " + (dir / name).string() +
                                                " --gripper " + (dir / "g.json").string() + extra));
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    std::ifstream in(dir / name / "plan.json");
    return nlohmann::json::parse(in)["gripper"]["mu"].get<double>();
  };
  EXPECT_DOUBLE_EQ(planned_mu("", "file"), 0.55);
  EXPECT_DOUBLE_EQ(planned_mu(" --mu 0.4", "flag"), 0.4);
}

TEST(PlanCliTest, BadInputIsOneLineAndExitTwo) {
  const testing::TempDir dir;
  const CommandResult missing = RunCommand(Assemble("plan " + (dir / "nothing").string()));
  EXPECT_EQ(missing.exit_code, 2) << missing.err;
  EXPECT_EQ(missing.err.rfind("error: ", 0), 0u) << missing.err;
  const CommandResult verify = RunCommand(Assemble("verify " + (dir / "nothing.json").string()));
  EXPECT_EQ(verify.exit_code, 2) << verify.err;
  EXPECT_NE(verify.err.find("nothing.json"), std::string::npos) << verify.err;
  std::ofstream(dir / "g.json") << R"({"max_opening": -1})";
  const CommandResult gripper = RunCommand(
      Assemble("plan " + (testing::SourceDir() / "examples" / "beam").string() + " -o " +
               (dir / "out").string() + " --gripper " + (dir / "g.json").string()));
  EXPECT_EQ(gripper.exit_code, 2) << gripper.err;
  EXPECT_NE(gripper.err.find("g.json"), std::string::npos) << gripper.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "plan.json"));
  // Out-of-range options are usage errors, refused before any work.
  for (const std::string& bad : {std::string("plan --motion-time 0"), std::string("plan --mu -1"),
                                 std::string("plan --time-limit -5"),
                                 "verify " + (dir / "p.json").string() + " --step 0"}) {
    const CommandResult r = RunCommand(Assemble(bad));
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.out << r.err;
  }
}

// "fabrica/beam" -> "fabrica_beam": a test name for an assembly folder.
std::string FolderTestName(const ::testing::TestParamInfo<std::string>& info) {
  std::string name = info.param;
  for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return name;
}

// A test on one folder of ../shared/assemblies (the parameter); skipped when it is absent.
class SharedAssemblyTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(folder())) {
      GTEST_SKIP() << folder() << " not found (set -DASSEMBLE_ASSEMBLIES_DIR)";
    }
  }
  std::filesystem::path folder() const {
    return std::filesystem::path(ASSEMBLE_ASSEMBLIES_DIR) / GetParam();
  }
};

// Shared assemblies: a complete plan that verifies (slow: a minute in all).
class RealPlanTest : public SharedAssemblyTest {};

TEST_P(RealPlanTest, PlansAndVerifies) {
  const testing::TempDir dir;
  PlanAndVerify(folder(), dir.path());
}

INSTANTIATE_TEST_SUITE_P(Shared, RealPlanTest,
                         // A subset, for time (every real assembly's plan is complete: see
                         // the benchmark bench_plan); the nut and bolt's thread meshes make its
                         // verify the slowest, about 40 s.
                         ::testing::Values("factory/round_peg_16mm_loose", "industreal/gears_4part",
                                           "fabrica/plumbers_block", "ikea_furniture/box_ivar_0666",
                                           "ikea_furniture/chair_agne_0010",
                                           "ikea_furniture/table_liden_0921",
                                           "ikea_furniture/bookcase_billy_0190",
                                           "factory/nut_bolt_m16_loose"),
                         FolderTestName);

// The IKEA bookcase's back panel (397 x 452 x 3.6 mm) is wider both ways than the hand opens
// and tips over on its edge. By default (no holders, a suction cup) it lies flat and the cup
// carries it; with only the gripper it lies flat where no grasp can take it, and that step has no
// contact; with only the gripper and --holders it waits in a holder, and the plan says so.
class HolderRealPlanTest : public SharedAssemblyTest {};

TEST_P(HolderRealPlanTest, ThePanelIsCarriedBySuctionOrWaitsInAHolder) {
  const testing::TempDir dir;
  const auto status_of = [](const nlohmann::json& p, const std::string& id) {
    for (const nlohmann::json& part : p["assembly"]["parts"]) {
      if (part["id"] == id) return part.value("resting_status", std::string("?"));
    }
    return std::string("missing");
  };
  const auto contact_of = [](const nlohmann::json& p, const std::string& id) {
    for (const nlohmann::json& step : p["steps"]) {
      if (step["part"] == id) return step["contact"].value("kind", std::string("?"));
    }
    return std::string("missing");
  };
  const nlohmann::json plan = PlanAndVerify(folder(), dir.path() / "default");
  EXPECT_EQ(status_of(plan, "5"), "computed");
  EXPECT_EQ(contact_of(plan, "5"), "suction");
  for (const nlohmann::json& part : plan["assembly"]["parts"]) {
    EXPECT_NE(part["resting_status"], "in a holder") << part["id"];
  }

  const nlohmann::json held =
      PlanAndVerify(folder(), dir.path() / "held", "--no-suction --holders");
  EXPECT_EQ(status_of(held, "5"), "in a holder");
  EXPECT_EQ(contact_of(held, "5"), "grasp");

  const CommandResult refused = RunCommand(Assemble(
      "plan " + folder().string() + " -o " + (dir.path() / "refused").string() + " --no-suction"));
  EXPECT_EQ(refused.exit_code, 1) << refused.out << refused.err;
  EXPECT_NE(refused.out.find("part 5: no stable hull face leaves a grasp"), std::string::npos)
      << refused.out;
  std::ifstream in(dir.path() / "refused" / "plan.json");
  EXPECT_EQ(status_of(nlohmann::json::parse(in), "5"), "computed");
}

INSTANTIATE_TEST_SUITE_P(Shared, HolderRealPlanTest,
                         ::testing::Values("ikea_furniture/bookcase_billy_0190"), FolderTestName);

}  // namespace
}  // namespace assemble
