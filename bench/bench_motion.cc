// bench_motion: the motion level on real assemblies, as a Markdown table. Per assembly: parts,
// how many got a motion, RRT-Connect time per part (median, max), the free-space path length
// before and after simplification (summed over parts), the insertion length, the independent
// check's time, and the failures by name. The removal paths come from the sequence level
// (PhysicsRemovalOracle, first sequence, removals kept above the table by the oracle); its time is shown
// but not part of the motion level.
//
//   bench_motion [--time-limit S] [--seed N] [FOLDER...]   default: every assembly under
//                                                          ASSEMBLE_ASSEMBLIES_DIR
//   bench_motion --row FOLDER S SEED                       one row, in this process
//
// Each row runs in a fresh child process; parts are planned one after the other (no threads) so
// that each part's time is its own.
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "assemble/common/timer.h"
#include "assemble/disassembly/planner.h"
#include "assemble/io/assembly_loader.h"
#include "assemble/motion/path_check.h"
#include "assemble/motion/planner.h"
#include "assemble/motion/resting.h"
#include "bench/bench_util.h"

namespace assemble::bench {
namespace {

namespace fs = std::filesystem;

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

int MeasureRow(const fs::path& folder, double time_limit, std::uint64_t seed) {
  try {
    const io::LoadedAssembly loaded = io::LoadAssembly(folder);
    const geometry::Assembly& assembly = loaded.assembly;
    // The oracle keeps removals above the table (RemovalOptions::table).
    const disassembly::PhysicsRemovalOracle oracle(assembly, disassembly::RemovalOptions{});
    disassembly::PlannerOptions planner;
    planner.time_limit_s = time_limit;
    const Stopwatch sequence_clock;
    const disassembly::DisassemblyResult sequence =
        PlanDisassembly(assembly, oracle, disassembly::AlwaysExecutable(), planner);
    const double sequence_ms = sequence_clock.ElapsedMs();
    if (sequence.status != disassembly::PlanStatus::kSolved) {
      std::printf("| %s | %zu | no sequence: %s |\n", Label(folder).c_str(), assembly.num_parts(),
                  disassembly::ToString(sequence.status));
      return 1;
    }
    const std::vector<std::vector<Eigen::Isometry3d>> removal_paths =
        disassembly::RemovalPathsInAssemblyOrder(sequence);
    const Stopwatch resting_clock;
    const motion::RestingLayout layout = motion::ComputeRestingPoses(assembly, {.seed = seed});
    const double resting_ms = resting_clock.ElapsedMs();
    motion::MotionOptions options;
    options.seed = seed;
    options.parallel = false;
    const motion::MotionPlan plan = motion::PlanMotions(assembly, sequence.sequence, removal_paths,
                                                        layout.X_WP_rest(), options);
    std::vector<double> rrt_ms;
    double raw = 0, simplified = 0, insertion = 0, check_ms = 0;
    std::string failures;
    int replans = 0;
    for (const motion::Motion& m : plan.motions) {
      replans += std::max(0, m.attempts - 1);
      if (m.rrt_ms > 0) rrt_ms.push_back(m.rrt_ms);
      raw += m.length_raw;
      simplified += m.length_simplified;
      insertion += m.insertion_length;
      check_ms += m.check_ms;
      if (m.status != motion::MotionStatus::kSolved) {
        failures += fmt::format("{}{} ({})", failures.empty() ? "" : "; ", m.message,
                                motion::ToString(m.status));
      }
    }
    std::size_t resting_fallbacks = 0;
    for (const motion::RestingPose& p : layout.poses) {
      resting_fallbacks +=
          p.status == motion::RestingStatus::kComputed || p.status == motion::RestingStatus::kGiven
              ? 0
              : 1;
    }
    std::printf(
        "| %s | %zu | %s | %zu/%zu | %d | %zu | %.1f | %.1f | %.4g | %.4g | %.4g | %.0f | %.0f | "
        "%.0f | %.0f | %s |\n",
        Label(folder).c_str(), assembly.num_parts(), geometry::ToString(assembly.units()),
        plan.solved, plan.motions.size(), replans, resting_fallbacks, Median(rrt_ms),
        rrt_ms.empty() ? 0.0 : *std::max_element(rrt_ms.begin(), rrt_ms.end()), raw, simplified,
        insertion, check_ms, plan.time_ms, resting_ms, sequence_ms,
        failures.empty() ? "-" : failures.c_str());
    return plan.all_solved() ? 0 : 1;
  } catch (const std::exception& e) {
    std::printf("| %s | failed: %s |\n", Label(folder).c_str(), e.what());
    return 3;
  }
}

int Main(int argc, char** argv) {
  CLI::App app{"bench_motion: the motion level per real assembly, as a Markdown table"};
  TableArgs args;
  AddTableArgs(app, &args, 3);
  std::uint64_t seed = 1;
  app.add_option("--seed", seed, "Seed of the motion planner")->capture_default_str();
  if (const auto code = ParseCommandLine(app, argc, argv)) return *code;
  if (!args.row.empty()) {
    return MeasureRow(args.row[0], RowNumber(args.row[1], "--row time limit"),
                      RowInteger(args.row[2], "--row seed"));
  }
  if (args.folders.empty()) args.folders = io::FindAssemblyFolders(ASSEMBLE_ASSEMBLIES_DIR);
  const double time_limit = args.time_limit;
  const std::vector<fs::path>& folders = args.folders;
  std::printf("## bench_motion\n\n");
  std::printf("machine: %s; parts planned one at a time; seed %llu\n\n", MachineLine().c_str(),
              static_cast<unsigned long long>(seed));
  std::printf(
      "target: every part gets a motion; RRT-Connect median < 100 ms per part. Lengths in the "
      "assembly's "
      "units, planning metric (centre translation + radius × angle), summed over parts; raw = "
      "RRT-Connect's "
      "path, simplified = after shortcutting; insertion = reversed removal paths; re-planned = "
      "parts planned "
      "again at the check's resolution after the independent check refused a path. motion ms = the "
      "whole "
      "level (RRT, simplification, output, independent check); sequence ms = the disassembly level "
      "that "
      "produced the removal paths (time limit %.0f s).\n\n",
      time_limit);
  std::printf(
      "| assembly | parts | units | motions | re-planned | resting fallbacks | RRT ms median | RRT "
      "ms max | length raw | "
      "length simplified | insertion length | check ms | motion ms | resting ms | sequence ms | "
      "failures |\n"
      "|---|--:|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|---|\n");
  int result = 0;
  for (const fs::path& folder : folders) {
    const int status = RunSelfInChild(
        {"--row", folder.string(), fmt::format("{}", time_limit), fmt::format("{}", seed)},
        Label(folder));
    if (status > 1) result = status;
  }
  return result;
}

}  // namespace
}  // namespace assemble::bench

int main(int argc, char** argv) { return assemble::bench::Main(argc, argv); }
