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

TEST_P(PlannerOnFamilyTest, EveryFeasibleSequenceRespectsThePrecedence) {
  // The first blueprints of the family with at most 7 parts and some precedence (bounded time).
  testing::TempDir dir;
  int checked = 0;
  for (std::uint64_t k = 0; k < 40 && checked < 2; ++k) {
    const Blueprint bp = GenerateBlueprint(GetParam(), 21, k);
    if (bp.parts.size() > 7 || bp.precedence.empty()) continue;
    ++checked;
    SCOPED_TRACE(bp.id + " " + bp.variant);
    WriteBlueprint(bp, dir / bp.id);
    const io::LoadedAssembly loaded = io::LoadAssembly(dir / bp.id);
    const geometry::Assembly& assembly = loaded.assembly;
    const disassembly::PhysicsRemovalOracle oracle(assembly, {});
    disassembly::PlannerOptions options;
    options.enumerate_all = true;
    options.time_limit_s = 600;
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
  EXPECT_GT(checked, 0) << "no small blueprint with a precedence in the first 40";
}

INSTANTIATE_TEST_SUITE_P(Families, PlannerOnFamilyTest, ::testing::ValuesIn(AllFamilies()),
                         [](const ::testing::TestParamInfo<Family>& param_info) {
                           return std::string(ToString(param_info.param));
                         });

}  // namespace
}  // namespace assemble::generate
