// `assemble plan`: the three levels in one command, then plan.json and the viewer page.
#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "assemble/cli/commands.h"
#include "assemble/cli/load_options.h"
#include "assemble/common/interrupt.h"
#include "assemble/common/timer.h"
#include "assemble/contact/gripper.h"
#include "assemble/plan/pipeline.h"
#include "assemble/plan/viewer.h"

namespace assemble::cli {

namespace {

// The bundled example: examples/beam under the working directory, else under the source tree
// this binary was built from.
std::string DefaultAssembly() {
  const std::filesystem::path local = "examples/beam";
  if (std::filesystem::exists(local)) return local.string();
  return (std::filesystem::path(ASSEMBLE_SOURCE_DIR) / "examples/beam").string();
}

}  // namespace

Runner AddPlanCommand(CLI::App& app) {
  struct Args {
    std::string assembly;
    std::string outdir;
    std::uint64_t seed = 1;
    double time_limit = 120;
    double motion_time = 5;
    double mu = 0.2;
    std::string gripper_path;
    bool snapshots = false;
    bool no_contact_check = false;
    LoadArgs load;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "plan",
      "Plan the whole assembly (sequence, motions, contacts); write OUTDIR/plan.json and the "
      "viewer OUTDIR/index.html. Exit 0 when every step has a motion and a contact, 1 when not.");
  cmd->add_option("assembly", args->assembly,
                  "Folder of part meshes, assembly.json or ASAP config.json (default: the bundled "
                  "example, examples/beam)");
  cmd->add_option("-o,--output", args->outdir, "Output folder (default: ./<assembly name>-plan)");
  cmd->add_option("--seed", args->seed, "Seed for every randomized step (printed; default 1)");
  cmd->add_option("--time-limit", args->time_limit,
                  "Seconds for the sequence level before giving up (default 120)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--motion-time", args->motion_time,
                  "Seconds of RRT-Connect per part before giving up (default 5)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--mu", args->mu, "Friction coefficient for grasps and pushes (default 0.2)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--gripper", args->gripper_path,
                  "Gripper description (JSON; fields and defaults in docs/formats.md)");
  cmd->add_flag("--snapshots", args->snapshots,
                "Also write OUTDIR/step_NN.png per step (headless Chromium)");
  cmd->add_flag("--no-contact-check", args->no_contact_check,
                "Do not require a feasible contact for each removal while sequencing");
  AddLoadOptions(cmd, &args->load);
  return [args]() {
    if (args->assembly.empty()) args->assembly = DefaultAssembly();
    const io::LoadedAssembly loaded = io::LoadAssembly(args->assembly, ToLoadOptions(args->load));
    const geometry::Assembly& assembly = loaded.assembly;
    const std::filesystem::path outdir =
        args->outdir.empty() ? std::filesystem::path(assembly.name() + "-plan")
                             : std::filesystem::path(args->outdir);
    // Fail on a missing three.js now, not after minutes of planning.
    plan::FindThreeJs();
    InstallInterruptHandler();
    std::printf("seed       %llu\n", static_cast<unsigned long long>(args->seed));
    std::printf("assembly   %s, %zu parts, units %s\n", assembly.name().c_str(), assembly.num_parts(),
                geometry::ToString(assembly.units()));
    std::fflush(stdout);

    plan::PipelineOptions options;
    options.seed = args->seed;
    options.contact.seed = args->seed;
    if (!args->gripper_path.empty()) options.contact.gripper = contact::LoadGripperFile(args->gripper_path);
    options.contact.gripper.mu = args->mu;
    options.motion.time_budget_s = args->motion_time;
    disassembly::PlannerOptions planner;
    planner.time_limit_s = args->time_limit;
    planner.show_progress = true;
    plan::PhysicsSequencer sequencer(disassembly::RemovalOptions{}, planner, options.contact,
                                     !args->no_contact_check);
    const plan::PipelineResult result = plan::RunPipeline(assembly, sequencer, options);
    if (InterruptRequested()) {
      std::fprintf(stderr, "interrupted: nothing written\n");
      return kExitNoSolution;
    }
    std::printf("sequence   %s\n", result.sequence_summary.c_str());
    if (result.status == plan::PipelineResult::Status::kNoSequence) {
      std::fflush(stdout);
      std::fprintf(stderr, "no plan: %s\n", result.message.c_str());
      return kExitNoSolution;
    }
    const plan::Plan& plan = result.plan;
    std::printf("\n%4s  %-20s %-22s %10s  %-7s %10s  %s\n", "step", "part", "waits for", "path",
                "contact", "quality", "status");
    for (std::size_t k = 0; k < plan.steps.size(); ++k) {
      const plan::PlanStep& step = plan.steps[k];
      std::string waits;
      for (std::size_t q : step.statics) waits += (waits.empty() ? "" : " ") + assembly.part(q).id;
      if (waits.empty()) waits = "-";
      if (waits.size() > 22) waits = waits.substr(0, 19) + "...";
      const plan::PlanContact& c = step.contact;
      const std::string quality =
          c.kind == plan::PlanContact::Kind::kGrasp  ? fmt::format("e {:.3g}", c.quality)
          : c.kind == plan::PlanContact::Kind::kPush ? fmt::format("r {:.3g}", c.residual)
                                                     : "-";
      const std::string status = step.motion_status != "ok" ? step.motion_status
                                 : c.kind == plan::PlanContact::Kind::kNone ? c.status
                                                                           : "ok";
      std::printf("%4zu  %-20s %-22s %10.4g  %-7s %10s  %s\n", k + 1, assembly.part(step.part).id.c_str(),
                  waits.c_str(), step.path_length, plan::ToString(c.kind), quality.c_str(),
                  status.c_str());
    }
    std::printf("\ntime       sequence %.0f ms, motion %.0f ms, contact %.0f ms, total %.0f ms\n",
                plan.times.sequence_ms, plan.times.motion_ms, plan.times.contact_ms, plan.times.total_ms);
    const std::filesystem::path json = plan::WritePlan(plan, outdir);
    const std::filesystem::path index = plan::WriteViewer(plan, outdir);
    std::printf("wrote      %s\n           %s  (open it in a browser)\n", json.string().c_str(),
                std::filesystem::absolute(index).string().c_str());
    if (args->snapshots) {
      const auto pngs = plan::WriteSnapshots(index, plan.steps.size(), outdir);
      std::printf("           %zu snapshots %s ... %s\n", pngs.size(), pngs.front().string().c_str(),
                  pngs.back().string().c_str());
    }
    if (result.status == plan::PipelineResult::Status::kComplete) return kExitOk;
    std::fflush(stdout);
    std::fprintf(stderr, "incomplete plan: %s\n", result.message.c_str());
    return kExitNoSolution;
  };
}

}  // namespace assemble::cli
