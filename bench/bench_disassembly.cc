// bench_disassembly: the sequence level on real assemblies, as a Markdown table. One row per
// assembly and direction set (the paper's inertia axes, and the Assemble-Them-All world-axes
// baseline): time to the first sequence, time to enumerate every feasible sequence, their number,
// removal queries answered by the oracle and by the caches, simulations, peak memory; and the
// first sequence with the contact level as isExec, with the removals it rejected.
//
//   bench_disassembly [--time-limit S] [FOLDER...]   default: every assembly under
//                                                    ASSEMBLE_ASSEMBLIES_DIR
//   bench_disassembly --row FOLDER DIRECTIONS S      one row, in this process
//
// Each row runs in a fresh child process so that its peak RSS is its own.
#include <cstdio>
#include <filesystem>
#include <algorithm>
#include <string>
#include <vector>

#include "assemble/common/error.h"
#include "assemble/common/timer.h"
#include "assemble/disassembly/contact_check.h"
#include "assemble/disassembly/planner.h"
#include "assemble/io/assembly_loader.h"
#include "bench/bench_util.h"

namespace assemble::bench {
namespace {

namespace fs = std::filesystem;
using disassembly::DirectionSet;
using disassembly::DisassemblyResult;
using disassembly::PlanStatus;

int MeasureRow(const fs::path& folder, const std::string& directions, double time_limit) {
  try {
    const Stopwatch setup_clock;
    const io::LoadedAssembly loaded = io::LoadAssembly(folder);
    disassembly::RemovalOptions options;
    options.directions = directions == "world" ? DirectionSet::kWorldAxes : DirectionSet::kInertiaAxes;
    const disassembly::PhysicsRemovalOracle oracle(loaded.assembly, options);
    const double setup_ms = setup_clock.ElapsedMs();
    disassembly::PlannerOptions planner;
    planner.time_limit_s = time_limit;
    const disassembly::AlwaysExecutable exec;
    const DisassemblyResult first = PlanDisassembly(loaded.assembly, oracle, exec, planner);
    // The first sequence again with the contact level as isExec (what `assemble plan` runs):
    // how many removals it rejects, and what the check costs.
    const disassembly::ContactExecutabilityCheck contact_check(loaded.assembly);
    const DisassemblyResult checked = PlanDisassembly(loaded.assembly, oracle, contact_check, planner);
    const std::size_t contact_calls =
        contact_check.grasps() + contact_check.pushes() + contact_check.rejections();
    planner.enumerate_all = true;
    // Enumeration on a fresh oracle-cache run (the planner's caches live per call).
    const DisassemblyResult all = PlanDisassembly(loaded.assembly, oracle, exec, planner);
    // The same enumeration without the attempt memory (only whole questions cached), to show
    // what remembering each failed sweep and push saves.
    planner.remember_attempts = false;
    const DisassemblyResult forgetful = PlanDisassembly(loaded.assembly, oracle, exec, planner);
    planner.remember_attempts = true;
    const disassembly::PlannerStats& s = all.stats;
    const std::string sequences =
        all.status == PlanStatus::kSolved ? fmt::format("{:.0f}", all.num_sequences)
                                          : disassembly::ToString(all.status);
    std::printf("| %s | %zu | %s | %.0f | %s | %.0f | %s | %.0f | %zu / %zu (%zu push) | %.0f | "
                "%.0f | %s | %zu | %zu / %zu | %zu | %zu / %zu | %zu | %.0f |\n",
                Label(folder).c_str(), loaded.assembly.num_parts(), directions.c_str(), setup_ms,
                disassembly::ToString(first.status), first.stats.time_ms,
                disassembly::ToString(checked.status), checked.stats.time_ms,
                checked.stats.exec_rejections, contact_calls, contact_check.pushes(), s.time_ms,
                forgetful.stats.time_ms, sequences.c_str(), s.states, s.oracle_calls,
                s.removal_queries, s.cache_hits_success + s.cache_hits_failure, s.simulations,
                s.simulations_skipped, forgetful.stats.simulations, PeakRssMb());
    return first.status == PlanStatus::kSolved ? 0 : 1;
  } catch (const std::exception& e) {
    std::printf("| %s | failed: %s |\n", Label(folder).c_str(), e.what());
    return 3;
  }
}


int Main(int argc, char** argv) {
  CLI::App app{"bench_disassembly: the sequence level per real assembly, as a Markdown table"};
  TableArgs args;
  AddTableArgs(app, &args, 3);
  if (const auto code = ParseCommandLine(app, argc, argv)) return *code;
  if (!args.row.empty()) {
    return MeasureRow(args.row[0], args.row[1], RowNumber(args.row[2], "--row time limit"));
  }
  if (args.folders.empty()) args.folders = io::FindAssemblyFolders(ASSEMBLE_ASSEMBLIES_DIR);
  const double time_limit = args.time_limit;
  const std::vector<fs::path>& folders = args.folders;
  std::printf("## bench_disassembly\n\n");
  std::printf("machine: %s\n\n", MachineLine().c_str());
  std::printf(
      "targets: every assembly solved; first sequence < 1 s median; full enumeration < 10 s for "
      "up to 9 parts. setup = load + SDFs, BVHs, samples and initial overlaps; first and all "
      "exclude setup. \"with contacts\": the first sequence again with the contact level as isExec "
      "(a removal counts only if a grasp or a push can carry the part along it). \"memory\": the "
      "planner's AttemptMemory, each failed sweep and push remembered with the parts that stopped "
      "it; \"without memory\" is the same enumeration with only whole questions cached (same "
      "answers). time limit %.0f s per plan.\n\n",
      time_limit);
  std::printf(
      "| assembly | parts | directions | setup ms | first | first ms | first with contacts | "
      "with contacts ms | removals rejected by contacts / checked | all ms | all ms without "
      "memory | sequences | states | oracle calls / queries | saved by cache | simulations run / "
      "skipped (memory) | simulations without memory | peak RSS MB |\n"
      "|---|--:|---|--:|---|--:|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|\n");
  int result = 0;
  for (const fs::path& folder : folders) {
    for (const char* directions : {"inertia", "world"}) {
      const int status = RunSelfInChild({"--row", folder.string(), directions, fmt::format("{}", time_limit)},
                                        Label(folder));
      if (status > 1) result = status;
    }
  }
  return result;
}

}  // namespace
}  // namespace assemble::bench

int main(int argc, char** argv) { return assemble::bench::Main(argc, argv); }
