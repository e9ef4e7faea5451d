#include "assemble/dataset/builder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "assemble/common/error.h"
#include "assemble/dataset/reader.h"
#include "assemble/dataset/writer.h"
#include "assemble/disassembly/removal.h"
#include "assemble/io/assembly_loader.h"
#include "tests/dataset/corpus_util.h"
#include "tests/test_util.h"

namespace assemble::dataset {
namespace {

namespace fs = std::filesystem;
using namespace testing_corpus;

// Every assembly order checked by asking the removal oracle directly, step by step: order σ is
// feasible when, taking the assembly apart from the full set, σ[k] can leave the parts
// σ[0..k-1] for every k >= 1. From the feasible orders: each prefix is a feasible partial
// assembly, and the part after it may go next.
struct BruteForce {
  std::map<PartBits, PartBits> next;  // partial assembly -> parts that may go next
  double sequences = 0;
};

BruteForce EnumerateByHand(const fs::path& folder) {
  const io::LoadedAssembly loaded = io::LoadAssembly(folder);
  const geometry::Assembly& assembly = loaded.assembly;
  const disassembly::PhysicsRemovalOracle oracle(assembly, {});
  const std::size_t n = assembly.num_parts();
  std::map<std::pair<std::size_t, PartBits>, bool> asked;
  const auto removable = [&](std::size_t part, PartBits others) {
    const auto key = std::make_pair(part, others);
    const auto it = asked.find(key);
    if (it != asked.end()) return it->second;
    return asked[key] = oracle.TryRemove(part, others).feasible;
  };
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  BruteForce result;
  do {
    bool feasible = true;
    for (std::size_t k = n - 1; k >= 1 && feasible; --k) {
      PartBits others = 0;
      for (std::size_t j = 0; j < k; ++j) others |= PartBits{1} << order[j];
      feasible = removable(order[k], others);
    }
    if (!feasible) continue;
    result.sequences += 1;
    PartBits prefix = 0;
    for (std::size_t k = 0; k < n; ++k) {
      result.next[prefix] |= PartBits{1} << order[k];
      prefix |= PartBits{1} << order[k];
    }
  } while (std::next_permutation(order.begin(), order.end()));
  return result;
}

BuildOptions SmallOptions(const fs::path& out, std::vector<fs::path> corpus) {
  BuildOptions options;
  options.corpus = std::move(corpus);
  options.out = out;
  options.time_limit_s = 60;
  options.target_points = 128;
  options.part_points = 32;
  options.threads = 2;
  return options;
}

void ExpectSameDataset(const Dataset& a, const Dataset& b) {
  ASSERT_EQ(a.num_blueprints(), b.num_blueprints());
  for (std::size_t k = 0; k < a.num_blueprints(); ++k) {
    const BlueprintRecord& x = a.blueprint(k);
    const BlueprintRecord& y = b.blueprint(k);
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.family, y.family);
    EXPECT_EQ(x.target, y.target) << x.id;
    ASSERT_EQ(x.part_clouds.size(), y.part_clouds.size());
    for (std::size_t i = 0; i < x.part_clouds.size(); ++i) {
      EXPECT_EQ(x.part_clouds[i], y.part_clouds[i]) << x.id;
      EXPECT_EQ(x.poses[i], y.poses[i]) << x.id;
    }
    EXPECT_EQ(x.feasible_states, y.feasible_states) << x.id;
    EXPECT_EQ(x.next_parts, y.next_parts) << x.id;
    EXPECT_EQ(x.num_sequences, y.num_sequences) << x.id;
    EXPECT_EQ(a.is_test(k), b.is_test(k));
  }
}

TEST(BuilderSlowTest, LabelsAgreeWithEveryPermutationCheckedByTheOracle) {
  testing::TempDir dir;
  WriteBlueprint(dir / "corpus" / "cup3", CupPeg(true));
  WriteBlueprint(dir / "corpus" / "cups4", TwoCupPegs());
  WriteBlueprint(dir / "corpus" / "stack4", Stack(3, false));
  const BuildOptions options = SmallOptions(dir / "out", {dir / "corpus"});
  for (const BlueprintSource& source : FindBlueprints(options.corpus)) {
    SCOPED_TRACE(source.id);
    const BlueprintOutcome outcome = ProcessBlueprint(source, options);
    ASSERT_EQ(outcome.status, BlueprintOutcome::Status::kDone) << outcome.message;
    const BruteForce expected = EnumerateByHand(source.folder);
    ASSERT_GT(expected.sequences, 0);
    EXPECT_EQ(outcome.record.num_sequences, expected.sequences);
    std::vector<PartBits> states, next;
    for (const auto& [state, parts] : expected.next) {
      states.push_back(state);
      next.push_back(parts);
    }
    EXPECT_EQ(outcome.record.feasible_states, states);
    EXPECT_EQ(outcome.record.next_parts, next);
    EXPECT_EQ(outcome.record.family, "real");
    EXPECT_EQ(outcome.record.id, source.id);
  }
}

TEST(BuilderSlowTest, FailingBlueprintsAreRecordedAndSkipped) {
  testing::TempDir dir;
  WriteBlueprint(dir / "corpus" / "cup2", CupPeg(false));
  WriteBlueprint(dir / "corpus" / "cup3", CupPeg(true));
  WriteBrokenBlueprint(dir / "corpus" / "broken");
  BuildOptions options = SmallOptions(dir / "out", {dir / "corpus"});
  const BuildSummary summary = BuildDataset(options);
  EXPECT_EQ(summary.corpus_blueprints, 3u);
  EXPECT_EQ(summary.processed, 3u);
  EXPECT_EQ(summary.blueprints, 2u);
  EXPECT_EQ(summary.failed.at("load"), 1u);
  const Dataset dataset = Dataset::Open(dir / "out");
  ASSERT_EQ(dataset.num_blueprints(), 2u);
  EXPECT_EQ(dataset.blueprint(0).id, "cup2");
  EXPECT_EQ(dataset.blueprint(1).id, "cup3");
  ASSERT_EQ(dataset.failures().size(), 1u);
  EXPECT_EQ(dataset.failures()[0].id, "broken");
  EXPECT_EQ(dataset.failures()[0].reason, "load");
  EXPECT_NE(dataset.failures()[0].message.find("b.obj"), std::string::npos)
      << dataset.failures()[0].message;
  // Two-part blueprints are kept, their samples pose-only.
  for (const Sample& s : dataset.samples(Split::kAll)) {
    EXPECT_EQ(s.pose_only, dataset.blueprint(s.blueprint).id == "cup2");
  }
  EXPECT_EQ(summary.pose_only_samples, 2u);
  EXPECT_EQ(summary.samples, dataset.samples(Split::kAll).size());

  // A rerun redoes nothing (the failure included) and writes the same dataset.
  const BuildSummary again = BuildDataset(options);
  EXPECT_EQ(again.processed, 0u);
  EXPECT_EQ(again.already_finished, 3u);
  ExpectSameDataset(dataset, Dataset::Open(dir / "out"));
  // A rerun with other record options is refused.
  options.seed = 7;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(BuildDataset(options), InputError,
                                 "options.json: this folder was written with seed = 1");
}

TEST(BuilderSlowTest, AWorkLimitFailsABlueprintThatNeedsMorePushesAndIsRecorded) {
  // The cup cannot leave by a straight sweep while the peg is in it: the enumeration simulates
  // pushes, so a budget of one push stops it (reason work_limit); the stack needs none.
  testing::TempDir dir;
  WriteBlueprint(dir / "corpus" / "cup", CupPeg(true));
  WriteBlueprint(dir / "corpus" / "stack", Stack(2, false));
  BuildOptions options = SmallOptions(dir / "out", {dir / "corpus"});
  options.max_simulations = 1;
  const BuildSummary summary = BuildDataset(options);
  EXPECT_EQ(summary.blueprints, 1u);
  EXPECT_EQ(summary.failed.at("work_limit"), 1u);
  const Dataset dataset = Dataset::Open(dir / "out");
  ASSERT_EQ(dataset.failures().size(), 1u);
  EXPECT_EQ(dataset.failures()[0].id, "cup");
  EXPECT_EQ(dataset.failures()[0].reason, "work_limit");
  EXPECT_NE(dataset.failures()[0].message.find("work limit of 1 simulated pushes"),
            std::string::npos)
      << dataset.failures()[0].message;
  // The budget is a record option: a rerun with another one, or with none, is refused.
  options.max_simulations = 2;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(BuildDataset(options), InputError,
                                 "options.json: this folder was written with max_simulations");
  options.max_simulations = 0;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(BuildDataset(options), InputError,
                                 "this folder was written with max_simulations = 1, not (none)");
}

TEST(BuilderSlowTest, SameResultForAnyNumberOfThreadsAndSeedsMatter) {
  testing::TempDir dir;
  WriteBlueprint(dir / "corpus" / "cup3", CupPeg(true));
  WriteBlueprint(dir / "corpus" / "cup2", CupPeg(false));
  BuildOptions one = SmallOptions(dir / "one", {dir / "corpus"});
  one.threads = 1;
  BuildOptions two = SmallOptions(dir / "two", {dir / "corpus"});
  two.threads = 2;
  BuildDataset(one);
  BuildDataset(two);
  const Dataset a = Dataset::Open(dir / "one");
  ExpectSameDataset(a, Dataset::Open(dir / "two"));
  BuildOptions other = SmallOptions(dir / "other", {dir / "corpus"});
  other.seed = 2;
  BuildDataset(other);
  const Dataset c = Dataset::Open(dir / "other");
  ASSERT_EQ(c.num_blueprints(), a.num_blueprints());
  EXPECT_NE(c.blueprint(0).target, a.blueprint(0).target);
  EXPECT_EQ(c.blueprint(0).feasible_states, a.blueprint(0).feasible_states);
}

TEST(BuilderSlowTest, CapsSamplesPerBlueprintWithItsSeed) {
  testing::TempDir dir;
  WriteBlueprint(dir / "cup3", CupPeg(true));
  BuildOptions options = SmallOptions(dir / "out", {dir / "cup3"});
  const BlueprintSource source = FindBlueprints(options.corpus).at(0);
  const BlueprintOutcome all = ProcessBlueprint(source, options);
  ASSERT_EQ(all.status, BlueprintOutcome::Status::kDone);
  ASSERT_EQ(all.record.feasible_states.size(), 5u);
  options.max_samples_per_blueprint = 3;
  const BlueprintOutcome capped = ProcessBlueprint(source, options);
  ASSERT_EQ(capped.record.feasible_states.size(), 3u);
  EXPECT_EQ(capped.num_feasible_states, all.record.feasible_states.size());
  EXPECT_TRUE(
      std::is_sorted(capped.record.feasible_states.begin(), capped.record.feasible_states.end()));
  for (std::size_t k = 0; k < 3; ++k) {
    const auto it = std::find(all.record.feasible_states.begin(), all.record.feasible_states.end(),
                              capped.record.feasible_states[k]);
    ASSERT_NE(it, all.record.feasible_states.end());
    EXPECT_EQ(capped.record.next_parts[k],
              all.record.next_parts[it - all.record.feasible_states.begin()]);
  }
  EXPECT_EQ(ProcessBlueprint(source, options).record.feasible_states,
            capped.record.feasible_states);
}

TEST(BuilderTest, FindsBlueprintsAndTheirFamilies) {
  testing::TempDir dir;
  WriteBlueprint(dir / "gen" / "000002", CupPeg(false));
  WriteBlueprint(dir / "gen" / "000001", CupPeg(true));
  testing::WriteFile(dir / "gen" / "000001" / "blueprint.json",
                     R"({"family": "peg_in_hole", "seed": 4})");
  testing::WriteFile(dir / "gen" / "notes.txt", "ignored: not a folder");
  WriteBlueprint(dir / "single", CupPeg(false));
  const std::vector<BlueprintSource> sources = FindBlueprints({dir / "gen", dir / "single"});
  ASSERT_EQ(sources.size(), 3u);
  EXPECT_EQ(sources[0].id, "000001");
  EXPECT_EQ(sources[0].family, "peg_in_hole");
  EXPECT_EQ(sources[1].id, "000002");
  EXPECT_EQ(sources[1].family, "real");
  EXPECT_EQ(sources[2].id, "single");
  // The loader ignores blueprint.json beside the meshes.
  EXPECT_EQ(io::LoadAssembly(dir / "gen" / "000001").assembly.num_parts(), 3u);

  ASSEMBLE_EXPECT_THROWS_MESSAGE(FindBlueprints({dir / "nope"}), InputError,
                                 "nope: no such corpus folder");
  fs::create_directories(dir / "empty");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(FindBlueprints({dir / "empty"}), InputError,
                                 "empty: no assemblies in it");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(FindBlueprints({dir / "gen", dir / "gen" / "000001"}), InputError,
                                 "blueprint id '000001' is also");
  testing::WriteFile(dir / "gen" / "000002" / "blueprint.json", R"({"family": 3})");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(FindBlueprints({dir / "gen"}), InputError,
                                 "000002/blueprint.json: \"family\" must be a non-empty string");
  testing::WriteFile(dir / "gen" / "000002" / "blueprint.json", "{\"family\": ");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(FindBlueprints({dir / "gen"}), InputError,
                                 "000002/blueprint.json: malformed JSON");
}

TEST(BuilderTest, RejectsBadOptions) {
  BuildOptions options = SmallOptions("out", {"corpus"});
  options.time_limit_s = -1;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ValidateOptions(options), InputError, "--time-limit");
  options = SmallOptions("out", {"corpus"});
  options.part_points = 0;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ValidateOptions(options), InputError, "--part-points");
  options = SmallOptions("out", {"corpus"});
  options.max_screw_anisotropy = std::nan("");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ValidateOptions(options), InputError, "max_screw_anisotropy");
  options = SmallOptions("out", {});
  ASSEMBLE_EXPECT_THROWS_MESSAGE(ValidateOptions(options), InputError, "no corpus");
}

}  // namespace
}  // namespace assemble::dataset
