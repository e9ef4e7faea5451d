// `assemble plan`: the three levels in one command, then plan.json and the viewer page.
#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "assemble/cli/commands.h"
#include "assemble/cli/contact_options.h"
#include "assemble/cli/load_options.h"
#include "assemble/common/interrupt.h"
#include "assemble/common/timer.h"
#include "assemble/contact/gripper.h"
#if ASSEMBLE_LEARN_IN_PROCESS
#include "assemble/learn/past_sequencer.h"
#else
#include "assemble/cli/learn_handoff.h"
#endif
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

#if ASSEMBLE_LEARN_IN_PROCESS
// The bundled PAST model: models/past-small.pt under the working directory, else under the
// source tree this binary was built from.
std::string DefaultPastModel() {
  const std::filesystem::path local = "models/past-small.pt";
  if (std::filesystem::exists(local)) return local.string();
  return (std::filesystem::path(ASSEMBLE_SOURCE_DIR) / "models/past-small.pt").string();
}
#endif

}  // namespace

Runner AddPlanCommand(CLI::App& app) {
  struct Args {
    std::string assembly;
    std::string outdir;
    std::uint64_t seed = 1;
    double time_limit = 120;
    double motion_time = 5;
    ContactArgs contact;
    bool snapshots = false;
    bool no_contact_check = false;
    bool holders = false;
    std::string sequencer = "physics";
    std::string model;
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
  AddContactOptions(cmd, &args->contact);
  cmd->add_flag("--snapshots", args->snapshots,
                "Also write OUTDIR/step_NN.png per step (headless Chromium)");
  cmd->add_flag("--no-contact-check", args->no_contact_check,
                "Do not require a feasible contact for each removal while sequencing");
  cmd->add_flag("--holders", args->holders,
                "The cell has a holder (a rack or slot that keeps a part upright, not modelled): "
                "a part that no placement standing by itself leaves a hold for waits in it. "
                "Default: no holders; such a part lies on its most stable face");
  cmd->add_option("--sequencer", args->sequencer,
                  "physics (default), past (the PAST network's order) or past-verified (PAST's "
                  "most probable part that the removal oracle confirms, each step)")
      ->check(CLI::IsMember({"physics", "past", "past-verified"}));
  cmd->add_option("--model", args->model,
                  "PAST model file for --sequencer past / past-verified (default: the bundled "
                  "models/past-small.pt)");
  AddLoadOptions(cmd, &args->load);
  return [args]() {
#if !ASSEMBLE_LEARN_IN_PROCESS
    // PAST needs libtorch, which only assemble-learn loads (learn_handoff.h).
    if (args->sequencer != "physics") return RunInLearnBinary();
#endif
    if (args->assembly.empty()) args->assembly = DefaultAssembly();
    const io::LoadedAssembly loaded = io::LoadAssembly(args->assembly, ToLoadOptions(args->load));
    const geometry::Assembly& assembly = loaded.assembly;
    const std::filesystem::path outdir =
        args->outdir.empty() ? std::filesystem::path(assembly.name() + "-plan")
                             : std::filesystem::path(args->outdir);
    // Fail on a missing three.js now, not after minutes of planning.
    plan::FindThreeJs();
    // The tool and gripper files too: a bad one is the only thing printed.
    const contact::ContactOptions contact_options = ToContactOptions(args->contact, args->seed);
    InstallInterruptHandler();
    std::printf("seed       %llu\n", static_cast<unsigned long long>(args->seed));
    std::printf("assembly   %s, %zu parts, units %s\n", assembly.name().c_str(), assembly.num_parts(),
                geometry::ToString(assembly.units()));
    std::fflush(stdout);

    plan::PipelineOptions options;
    options.seed = args->seed;
    // The gripper file's mu stands unless --mu is given (it used to be overwritten by 0.2).
    options.contact = contact_options;
    options.motion.time_budget_s = args->motion_time;
    options.resting.holder_fallback = args->holders;
    disassembly::PlannerOptions planner;
    planner.time_limit_s = args->time_limit;
    planner.show_progress = true;
    plan::PhysicsSequencer physics(disassembly::RemovalOptions{}, planner, options.contact,
                                   !args->no_contact_check);
#if ASSEMBLE_LEARN_IN_PROCESS
    std::unique_ptr<learn::PastSequencer> past;
    std::string sequencer_name = "physics";
    if (args->sequencer != "physics") {
      const std::string model_path = args->model.empty() ? DefaultPastModel() : args->model;
      learn::PastSequencerOptions past_options;
      past_options.mode = args->sequencer == "past" ? learn::PastMode::kNetwork
                                                    : learn::PastMode::kVerified;
      past_options.contact = options.contact;
      past_options.contact_check = !args->no_contact_check;
      past_options.time_limit_s = args->time_limit;
      past_options.seed = args->seed;
      past_options.model_name = model_path;
      past = std::make_unique<learn::PastSequencer>(
          std::make_shared<const learn::PastModel>(learn::PastModel::Load(model_path)),
          past_options);
      sequencer_name = args->sequencer + " " + model_path;
      std::printf("sequencer  %s\n", sequencer_name.c_str());
    }
    plan::Sequencer& sequencer = past ? static_cast<plan::Sequencer&>(*past) : physics;
#else
    const std::string sequencer_name = "physics";
    plan::Sequencer& sequencer = physics;
#endif
    plan::PipelineResult result = plan::RunPipeline(assembly, sequencer, options);
    result.plan.sequencer = sequencer_name;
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
    for (const std::string& warning : result.resting_warnings) {
      std::printf("resting    %s\n", warning.c_str());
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
          c.kind == plan::PlanContact::Kind::kGrasp     ? fmt::format("e {:.3g}", c.quality)
          : c.kind == plan::PlanContact::Kind::kSuction ? fmt::format("u {:.3g}", c.utilisation)
          : c.kind == plan::PlanContact::Kind::kPush    ? fmt::format("r {:.3g}", c.residual)
                                                        : "-";
      const std::string status = step.motion_status != "ok"                 ? step.motion_status
                                 : c.kind == plan::PlanContact::Kind::kNone ? c.status
                                 : c.press
                                     ? fmt::format("ok, then pressed {:.4g} home", c.press->length)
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
