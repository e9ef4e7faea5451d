// The planner on generated blueprints (label slow): the full enumeration of
// disassembly::PlanDisassembly solves each blueprint, and every feasible sequence respects the
// precedence the construction implies — checked on dataset::SetLabels' feasible partial
// assemblies: a part b may only go in next when every a of a pair (a, b) is already assembled.
#include <gtest/gtest.h>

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

INSTANTIATE_TEST_SUITE_P(Families, PlannerOnFamilyTest, ::testing::ValuesIn(AllFamilies()),
                         [](const ::testing::TestParamInfo<Family>& param_info) {
                           return std::string(ToString(param_info.param));
                         });

}  // namespace
}  // namespace assemble::generate
