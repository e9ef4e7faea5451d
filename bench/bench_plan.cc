// bench_plan: the whole multi-level plan (`assemble plan` without writing files) on real
// assemblies, as a Markdown table: parts, how many steps are complete (a motion and a contact),
// the tool that holds the part in each step (G grasp, S suction, P push, - none), time per level
// and in all, peak memory, whether the independent check passes, and why a plan is not complete.
//
//   bench_plan [--time-limit S] [FOLDER...]   default: every assembly under ASSEMBLE_ASSEMBLIES_DIR
//   bench_plan --row FOLDER S                 one row, in this process
//
// Each row runs in a fresh child process so that its peak RSS is its own.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <unistd.h>

#include "assemble/common/timer.h"
#include "assemble/io/assembly_loader.h"
#include "assemble/plan/pipeline.h"
#include "assemble/plan/plan.h"
#include "assemble/plan/verify.h"
#include "bench/bench_util.h"

namespace assemble::bench {
namespace {

namespace fs = std::filesystem;

int MeasureRow(const fs::path& folder, double time_limit) {
  try {
    const Stopwatch load_clock;
    const io::LoadedAssembly loaded = io::LoadAssembly(folder);
    const double load_ms = load_clock.ElapsedMs();
    disassembly::PlannerOptions planner;
    planner.time_limit_s = time_limit;
    plan::PipelineOptions options;
    plan::PhysicsSequencer sequencer(disassembly::RemovalOptions{}, planner, options.contact);
    const plan::PipelineResult result = plan::RunPipeline(loaded.assembly, sequencer, options);
    const plan::Plan& p = result.plan;
    std::size_t complete = 0, regrasps = 0;
    for (const plan::PlanStep& step : p.steps) regrasps += step.regrasp.has_value();
    std::string tools;
    for (std::size_t k = 0; k < result.steps.size(); ++k) {
      const plan::StepReport& s = result.steps[k];
      const bool pressed = k < p.steps.size() && p.steps[k].contact.press.has_value();
      complete += s.motion_status == motion::MotionStatus::kSolved &&
                  s.contact_status != contact::ContactStatus::kNone;
      tools += s.contact_status == contact::ContactStatus::kGrasp     ? (pressed ? 'g' : 'G')
               : s.contact_status == contact::ContactStatus::kSuction ? 'S'
               : s.contact_status == contact::ContactStatus::kPush    ? 'P'
                                                                      : '-';
    }
    // Why not complete: the first problem, cut at a table cell's width.
    std::string reason = result.message.substr(0, result.message.find(';'));
    if (reason.size() > 120) reason = reason.substr(0, 117) + "...";
    for (char& c : reason) {
      if (c == '|') c = '/';
    }
    std::string verified = "-";
    if (result.status != plan::PipelineResult::Status::kNoSequence) {
      const fs::path dir = fs::temp_directory_path() / fmt::format("bench_plan_{}", ::getpid());
      const plan::VerifyReport report = plan::VerifyPlan(plan::WritePlan(p, dir));
      verified = report.ok() ? "ok" : fmt::format("{} violations", report.violations.size());
      fs::remove_all(dir);
    }
    const char* status = result.status == plan::PipelineResult::Status::kComplete ? "complete"
                         : result.status == plan::PipelineResult::Status::kIncomplete
                             ? "incomplete"
                             : "no sequence";
    std::printf(
        "| %s | %zu | %s | %zu / %zu | %s | %zu | %.0f | %.0f | %.0f | %.0f | %.0f | %s | %.0f | "
        "%s "
        "|\n",
        Label(folder).c_str(), loaded.assembly.num_parts(), status, complete,
        loaded.assembly.num_parts(), tools.empty() ? "-" : tools.c_str(), regrasps, load_ms,
        p.times.sequence_ms, p.times.motion_ms, p.times.contact_ms, load_ms + p.times.total_ms,
        verified.c_str(), PeakRssMb(), reason.empty() ? "-" : reason.c_str());
    return result.status == plan::PipelineResult::Status::kComplete ? 0 : 1;
  } catch (const std::exception& e) {
    std::printf("| %s | failed: %s |\n", Label(folder).c_str(), e.what());
    return 3;
  }
}

int Main(int argc, char** argv) {
  CLI::App app{"bench_plan: the whole plan per real assembly, as a Markdown table"};
  TableArgs args;
  AddTableArgs(app, &args, 2);
  if (const auto code = ParseCommandLine(app, argc, argv)) return *code;
  if (!args.row.empty()) return MeasureRow(args.row[0], RowNumber(args.row[1], "--row time limit"));
  if (args.folders.empty()) args.folders = io::FindAssemblyFolders(ASSEMBLE_ASSEMBLIES_DIR);
  const double time_limit = args.time_limit;
  const std::vector<fs::path>& folders = args.folders;
  std::printf("## bench_plan\n\n");
  std::printf("machine: %s\n\n", MachineLine().c_str());
  std::printf(
      "target: total under 1.5 s median. total = load + sequence (setup included) + motion + "
      "contact; complete = steps with a motion and a contact; tools = what holds the part in "
      "each step, in assembly order (G grasp, g grasp then pressed home, S suction cup, P push, - "
      "none); regrasps = steps "
      "whose part is turned onto another face and picked up again; check = assemble "
      "verify on the written plan; why = the first incomplete step. Sequence time limit %.0f "
      "s.\n\n",
      time_limit);
  std::printf(
      "| assembly | parts | plan | complete steps | tools | regrasps | load ms | sequence ms "
      "| motion ms | contact ms | total ms | check | peak RSS MB | why |\n"
      "|---|--:|---|--:|---|--:|--:|--:|--:|--:|--:|---|--:|---|\n");
  int result = 0;
  for (const fs::path& folder : folders) {
    const int status =
        RunSelfInChild({"--row", folder.string(), fmt::format("{}", time_limit)}, Label(folder));
    if (status > 1) result = status;
  }
  return result;
}

}  // namespace
}  // namespace assemble::bench

int main(int argc, char** argv) { return assemble::bench::Main(argc, argv); }
