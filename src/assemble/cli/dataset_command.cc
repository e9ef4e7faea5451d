#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "assemble/cli/commands.h"
#include "assemble/common/error.h"
#include "assemble/common/interrupt.h"
#include "assemble/dataset/builder.h"
#include "assemble/dataset/mpi_driver.h"

namespace assemble::cli {
namespace {

// The unsigned options' check: CLI11 reads "-1" into one as its largest value (a state limit of
// 2^64 - 1), so anything but digits is refused before the conversion.
const CLI::Validator kCount(
    [](std::string& text) {
      return !text.empty() && text.find_first_not_of("0123456789") == std::string::npos
                 ? std::string()
                 : "expected a whole number >= 0, got " + text;
    },
    "COUNT");

}  // namespace

Runner AddDatasetCommand(CLI::App& app) {
  struct Args {
    std::vector<std::string> corpus;
    std::string out;
    dataset::BuildOptions options;
    long long test_count = -1;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "dataset",
      "Enumerate every feasible sequence of many blueprints and write PAST training samples "
      "(HDF5 shards + index.json); resumable; runs under mpirun too.");
  cmd->add_option("corpus", args->corpus,
                  "Assembly folders, or folders of assembly folders (one level)")
      ->required();
  cmd->add_option("-o,--out", args->out, "Output folder (rerun the same command to resume)")
      ->required();
  dataset::BuildOptions& o = args->options;
  cmd->add_option("--seed", o.seed,
                  "Seed; each blueprint's own seed comes from it and its id (default 1)");
  cmd->add_option("--time-limit", o.time_limit_s,
                  "Seconds per blueprint for the enumeration (default 120)");
  cmd->add_option("--max-states", o.max_states,
                  "States per blueprint before giving up (default 200000)")
      ->check(kCount);
  cmd->add_option("--max-simulations", o.max_simulations,
                  "Pushes simulated per blueprint before giving up (reason work_limit); unlike "
                  "--time-limit it stops a blueprint at the same point on any machine and any "
                  "number of threads or ranks (default 0: no limit)")
      ->check(kCount);
  cmd->add_option(
      "--test-count", args->test_count,
      "Blueprints held out for testing (default 500, or a tenth of the corpus when smaller)");
  cmd->add_option("--target-points", o.target_points, "Points in the target cloud (default 1024)")
      ->check(kCount);
  cmd->add_option("--part-points", o.part_points, "Points per part cloud (default 512)")
      ->check(kCount);
  cmd->add_option("--max-samples-per-blueprint", o.max_samples_per_blueprint,
                  "Keep at most K feasible partial assemblies per blueprint, chosen with its seed "
                  "(default 0: all)")
      ->check(kCount);
  cmd->add_option("--threads", o.threads, "Worker threads per process (default 0: every core)")
      ->check(kCount);
  cmd->add_option("--shard-blueprints", o.shard_blueprints,
                  "Blueprints per shard file (default 1024)")
      ->check(kCount);
  cmd->add_flag("--no-chain", [&o](std::int64_t) { o.chain_pushes = false; },
                "Single pushes only, no second push from where one stopped (the labels of "
                "datasets made before chained pushes)");
  cmd->add_flag("--round-screws-only", [&o](std::int64_t) {
                  o.max_screw_anisotropy = disassembly::RemovalOptions::kRoundScrewsOnly;
                },
                "Screw pushes only about axes a part is nearly round about: about 1.13x faster, "
                "but misses parts that a turn twists out (2 of the 1,000 corpus blueprints)");
  return [args] {
    dataset::BuildOptions options = args->options;
    for (const std::string& c : args->corpus) options.corpus.emplace_back(c);
    options.out = args->out;
    if (args->test_count < -1) throw InputError("--test-count: expected a count of 0 or more");
    if (args->test_count >= 0) options.test_count = static_cast<std::size_t>(args->test_count);
    options.show_progress = true;
    dataset::ValidateOptions(options);
    InstallInterruptHandler();
    std::optional<dataset::BuildSummary> summary;
    if (dataset::LaunchedByMpi() && !dataset::HaveMpi()) {
      // Every rank would build the whole corpus into the same folder.
      throw InputError(
          "started by mpirun, but this build of assemble has no MPI support (rebuild "
          "with libopenmpi-dev installed, or run without mpirun)");
    }
    if (dataset::LaunchedByMpi()) {
      summary = dataset::BuildDatasetMpi(options);
      if (!summary) return kExitOk;  // a worker rank: rank 0 reports
    } else {
      summary = dataset::BuildDataset(options);
    }
    std::fputs(dataset::FormatSummary(options, *summary).c_str(), stdout);
    if (summary->interrupted > 0) {
      std::fprintf(stderr, "interrupted: %zu blueprints left; rerun the same command to resume\n",
                   summary->interrupted);
      return kExitNoSolution;
    }
    return kExitOk;
  };
}

}  // namespace assemble::cli
