// The planner on generated blueprints (label slow): the full enumeration of
// disassembly::PlanDisassembly solves each blueprint, and every feasible sequence respects the
// precedence the construction implies — checked on dataset::SetLabels' feasible partial
// assemblies: a part b may only go in next when every a of a pair (a, b) is already assembled.
#include <gtest/gtest.h>

#include <algorithm>

#include "assemble/dataset/blueprint.h"
#include "assemble/disassembly/planner.h"
#include "assemble/generate/generator.h"
#include "assemble/io/assembly_loader.h"
#include "tests/test_util.h"

namespace assemble::generate {
namespace {

class PlannerOnFamilyTest : public ::testing::TestWithParam<Family> {};

// Enumerates blueprints k = 0, 1, ... of the family with at most `max_parts` parts and some
// precedence until `count` are checked; `physics` false uses the sweeps-only oracle (valid for
// blueprints whose removals are all straight lines).
void CheckPrecedence(Family family, int count, std::size_t max_parts, bool physics) {
  testing::TempDir dir;
  int checked = 0;
  for (std::uint64_t k = 0; k < 60 && checked < count; ++k) {
    const Blueprint bp = GenerateBlueprint(family, 21, k);
    if (bp.parts.size() > max_parts || bp.precedence.empty()) continue;
    if (!physics && !bp.straight_removals) continue;
    ++checked;
    SCOPED_TRACE(bp.id + " " + bp.variant);
    WriteBlueprint(bp, dir / bp.id);
    const io::LoadedAssembly loaded = io::LoadAssembly(dir / bp.id);
    const geometry::Assembly& assembly = loaded.assembly;
    disassembly::RemovalOptions removal;
    removal.use_physics = physics;
    const disassembly::PhysicsRemovalOracle oracle(assembly, removal);
    disassembly::PlannerOptions options;
    options.enumerate_all = true;
    options.time_limit_s = 300;
    const disassembly::DisassemblyResult result =
        disassembly::PlanDisassembly(assembly, oracle, disassembly::AlwaysExecutable{}, options);
    ASSERT_EQ(result.status, disassembly::PlanStatus::kSolved) << result.message;
    dataset::BlueprintRecord record = dataset::MakeBlueprintGeometry(assembly);
    dataset::SetLabels(result, &record);
    ASSERT_GT(record.num_sequences, 0);
    for (const Precedence& q : bp.precedence) {
      const std::size_t a = *assembly.FindPart(q.before), b = *assembly.FindPart(q.after);
      for (std::size_t s = 0; s < record.feasible_states.size(); ++s) {
        const dataset::PartBits assembled = record.feasible_states[s];
        if (record.next_parts[s] >> b & 1) {
          EXPECT_TRUE(assembled >> a & 1)
              << q.after << " may go in before " << q.before << " (" << q.reason << ")";
        }
      }
    }
  }
  EXPECT_GT(checked, 0) << "no blueprint of at most " << max_parts << " parts with a precedence";
}

// The planner as the dataset runs it: sweeps, then pushes. One small blueprint per family (a
// blocked part is pushed in every state that holds its blockers: minutes on two cores).
TEST_P(PlannerOnFamilyTest, EveryFeasibleSequenceRespectsThePrecedence) {
  // A mix has 8 parts and more and a shaft unit too (minutes each with pushes on two cores, too
  // long for every CI run): both are checked below with sweeps only.
  if (GetParam() == Family::kMix || GetParam() == Family::kShaft) {
    GTEST_SKIP() << "checked with sweeps only (8 parts and more)";
  }
  CheckPrecedence(GetParam(), 1, 5, true);
}

// Larger blueprints with straight sweeps only (the intended removals of these constructions are
// straight; sweeps may find fewer sequences than pushes, but every one must respect the pairs).
TEST_P(PlannerOnFamilyTest, SweepsOnlyRespectThePrecedenceOnLargerBlueprints) {
  CheckPrecedence(GetParam(), 1, 9, false);
}

// An L-slot slide whose bar no single push takes out (slide-s1-000214 of the README's corpus:
// the -x push sticks at the leg's wall, the diagonal one wedges): a second push from where the
// -x push stopped, up the open leg, does. Without chaining the blueprint has no sequence.
TEST(ChainedPushTest, LSlotBarNeedsASecondPushFromWhereTheFirstStopped) {
  const Blueprint bp = GenerateBlueprint(Family::kSlide, 1, 214, GenerateOptions{.max_parts = 10});
  ASSERT_EQ(bp.variant, "l-slot");
  testing::TempDir dir;
  WriteBlueprint(bp, dir / bp.id);
  const io::LoadedAssembly loaded = io::LoadAssembly(dir / bp.id);
  const geometry::Assembly& assembly = loaded.assembly;
  const std::size_t frame = *assembly.FindPart("frame");
  const std::size_t bar = *assembly.FindPart("bar1");
  const disassembly::PartSet others = disassembly::Bit(frame);
  for (const bool chain : {false, true}) {
    SCOPED_TRACE(chain ? "chained" : "single pushes");
    disassembly::RemovalOptions removal;
    removal.chain_pushes = chain;
    const disassembly::PhysicsRemovalOracle oracle(assembly, removal);
    const disassembly::Removal r = oracle.TryRemove(bar, others);
    ASSERT_EQ(r.feasible, chain);
    if (!chain) {
      EXPECT_EQ(r.blockers, others);
      continue;
    }
    EXPECT_EQ(r.method, disassembly::RemovalMethod::kPhysics);
    // Along the slot's run (-x), then up the open leg (+z), and out above the frame.
    EXPECT_GT(-r.direction_W.x(), 0.99);
    EXPECT_GT(r.then_direction_W.z(), 0.99);
    double slot_run = 0;
    for (const auto& [name, value] : bp.parameters) {
      if (name == "slot_run") slot_run = value;
    }
    ASSERT_GT(slot_run, 0);
    const Eigen::Vector3d start = assembly.part(bar).X_WP.translation();
    const Eigen::Vector3d end = r.path_W.back().translation();
    EXPECT_LT(end.x(), start.x() - 0.5 * slot_run);
    double frame_top = -1e300, bar_bottom = 1e300;
    for (const Eigen::Vector3d& v : assembly.part(frame).mesh.vertices) {
      frame_top = std::max(frame_top, (assembly.part(frame).X_WP * v).z());
    }
    for (const Eigen::Vector3d& v : assembly.part(bar).mesh.vertices) {
      bar_bottom = std::min(bar_bottom, (r.path_W.back() * v).z());
    }
    EXPECT_GT(bar_bottom, frame_top);
    // The same answer when the attempts are remembered, and again from the memory alone.
    disassembly::AttemptMemory memory(assembly.num_parts());
    disassembly::RemovalRequest request{bar, others, disassembly::RemovalEffort::kFull, {},
                                        &memory};
    const disassembly::Removal first = oracle.TryRemove(request);
    ASSERT_TRUE(first.feasible);
    EXPECT_EQ(first.path_W.size(), r.path_W.size());
    // Asked again, every single push is a remembered failure: the chain's first leg is simulated
    // again from the assembled pose, and the chain found is the same.
    const disassembly::Removal again = oracle.TryRemove(request);
    ASSERT_TRUE(again.feasible);
    EXPECT_GT(again.simulations_skipped, 0);
    ASSERT_EQ(again.path_W.size(), r.path_W.size());
    EXPECT_TRUE(again.path_W.back().isApprox(r.path_W.back(), 1e-9));
    EXPECT_TRUE(again.then_direction_W.isApprox(r.then_direction_W));
  }
  // And the whole plan: the key comes out, then the bar by the chained push.
  disassembly::PlannerOptions options;
  options.enumerate_all = true;
  const disassembly::PhysicsRemovalOracle oracle(assembly, {});
  const disassembly::DisassemblyResult result =
      disassembly::PlanDisassembly(assembly, oracle, disassembly::AlwaysExecutable{}, options);
  ASSERT_EQ(result.status, disassembly::PlanStatus::kSolved) << result.message;
  EXPECT_GT(result.num_sequences, 0);
}

INSTANTIATE_TEST_SUITE_P(Families, PlannerOnFamilyTest, ::testing::ValuesIn(AllFamilies()),
                         [](const ::testing::TestParamInfo<Family>& param_info) {
                           return std::string(ToString(param_info.param));
                         });

}  // namespace
}  // namespace assemble::generate
