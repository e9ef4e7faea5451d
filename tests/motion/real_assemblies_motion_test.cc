// Every real assembly under ASSEMBLE_ASSEMBLIES_DIR gets a motion for every part: resting poses,
// removal paths from the disassembly level (physics oracle, removals kept above the table by the oracle),
// RRT-Connect, and the independent check. Skipped, with a message, when the folder is absent.
#include <gtest/gtest.h>

#include <filesystem>

#include "assemble/disassembly/planner.h"
#include "assemble/io/assembly_loader.h"
#include "assemble/motion/path_check.h"
#include "assemble/motion/planner.h"
#include "assemble/motion/resting.h"
#include "tests/test_util.h"

namespace assemble::motion {
namespace {
namespace fs = std::filesystem;

class RealMotionTest : public ::testing::TestWithParam<std::string> {};

TEST_P(RealMotionTest, EveryPartGetsAMotion) {
  const fs::path folder = assemble::testing::AssembliesDir() / GetParam();
  if (!fs::is_directory(folder)) GTEST_SKIP() << "no assembly at " << folder;
  const io::LoadedAssembly loaded = io::LoadAssembly(folder);
  const geometry::Assembly& assembly = loaded.assembly;
  // The oracle keeps removals above the table (RemovalOptions::table).
    const disassembly::PhysicsRemovalOracle oracle(assembly, disassembly::RemovalOptions{});
  MotionOptions options;
  options.time_budget_s = 30;
  disassembly::PlannerOptions planner_options;
  planner_options.time_limit_s = 300;
  const disassembly::DisassemblyResult sequence = disassembly::PlanDisassembly(
      assembly, oracle, disassembly::AlwaysExecutable(), planner_options);
  ASSERT_EQ(sequence.status, disassembly::PlanStatus::kSolved) << sequence.message;
  const std::vector<std::vector<Eigen::Isometry3d>> removal_paths =
      disassembly::RemovalPathsInAssemblyOrder(sequence);
  const RestingLayout layout = ComputeRestingPoses(assembly);
  const std::vector<Eigen::Isometry3d> rest = layout.X_WP_rest();
  const MotionPlan plan = PlanMotions(assembly, sequence.sequence, removal_paths, rest, options);
  ASSERT_EQ(plan.motions.size(), assembly.num_parts());
  for (const Motion& motion : plan.motions) {
    EXPECT_EQ(motion.status, MotionStatus::kSolved) << motion.message;
    if (motion.status != MotionStatus::kSolved) continue;
    EXPECT_TRUE(motion.path_W.front().matrix() == rest[motion.part].matrix());
    EXPECT_TRUE(motion.path_W.back().matrix() == assembly.part(motion.part).X_WP.matrix());
    // The module's check ran inside PlanMotions; run it again at a finer step.
    MotionOptions finer = options;
    finer.check_fraction = 0.5 * options.check_fraction;
    const PathCheck check = CheckMotion(assembly, motion, rest, finer);
    EXPECT_TRUE(check.valid) << assembly.part(motion.part).id << ": " << check.message;
  }
}

INSTANTIATE_TEST_SUITE_P(
    SharedAssemblies, RealMotionTest,
    ::testing::Values("fabrica/beam", "fabrica/car", "fabrica/gamepad", "fabrica/plumbers_block",
                      "fabrica/stool_circular", "factory/nut_bolt_m16_loose",
                      "factory/rectangular_peg_8mm_loose", "factory/round_peg_16mm_loose",
                      "ikea_furniture/bookcase_billy_0190", "ikea_furniture/box_ivar_0666",
                      "ikea_furniture/chair_agne_0010", "ikea_furniture/table_liden_0921",
                      "industreal/gears_4part", "industreal/rectangular_peg_12mm",
                      "industreal/round_peg_8mm"),
    [](const ::testing::TestParamInfo<std::string>& param_info) {
      std::string name = param_info.param;
      for (char& c : name) {
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      }
      return name;
    });

}  // namespace
}  // namespace assemble::motion
