// Every real assembly under ASSEMBLE_ASSEMBLIES_DIR gets a motion for every part: resting poses,
// removal paths from the disassembly level (physics oracle, removals through the table refused),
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

// The disassembly level does not know the table: a removal that takes the part below the table
// plane (beyond the motion level's insertion tolerance) would be an insertion from under the
// table. This wrapper refuses such removals, as failures blocked by every present part (a
// superset of what blocked it, so the planner's failure cache stays sound); the planner then asks
// for pushes or another order.
class AboveTableOracle : public disassembly::RemovalOracle {
 public:
  AboveTableOracle(const geometry::Assembly& assembly, const disassembly::RemovalOracle& inner,
                   double tolerance)
      : assembly_(assembly), inner_(inner), tolerance_(tolerance) {}
  using disassembly::RemovalOracle::TryRemove;
  disassembly::Removal TryRemove(const disassembly::RemovalRequest& request) const override {
    disassembly::Removal removal = inner_.TryRemove(request);
    if (removal.feasible &&
        LowestHeightAlong(assembly_, request.part, removal.path_W) < -tolerance_) {
      removal.feasible = false;
      removal.path_W.clear();
      removal.blockers = request.others & ~(disassembly::PartSet{1} << request.part);
    }
    return removal;
  }

 private:
  const geometry::Assembly& assembly_;
  const disassembly::RemovalOracle& inner_;
  double tolerance_;
};

class RealMotionTest : public ::testing::TestWithParam<std::string> {};

TEST_P(RealMotionTest, EveryPartGetsAMotion) {
  const fs::path folder = assemble::testing::AssembliesDir() / GetParam();
  if (!fs::is_directory(folder)) GTEST_SKIP() << "no assembly at " << folder;
  const io::LoadedAssembly loaded = io::LoadAssembly(folder);
  const geometry::Assembly& assembly = loaded.assembly;
  const disassembly::PhysicsRemovalOracle physics_oracle(assembly, disassembly::RemovalOptions{});
  MotionOptions options;
  options.time_budget_s = 30;
  const AboveTableOracle oracle(assembly, physics_oracle,
                                options.insertion_tolerance_relative * assembly.Diagonal());
  disassembly::PlannerOptions planner_options;
  planner_options.time_limit_s = 300;
  const disassembly::DisassemblyResult sequence = disassembly::PlanDisassembly(
      assembly, oracle, disassembly::AlwaysExecutable(), planner_options);
  ASSERT_EQ(sequence.status, disassembly::PlanStatus::kSolved) << sequence.message;
  // removals[k] moves removal_order[k]; the assembly order is the reverse, the base has none.
  std::vector<std::vector<Eigen::Isometry3d>> removal_paths(sequence.sequence.size());
  for (std::size_t k = 0; k < sequence.removals.size(); ++k) {
    removal_paths[sequence.sequence.size() - 1 - k] = sequence.removals[k].path_W;
  }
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
