// `assemble contacts`: the contact level on its own, for one part — its best grasps along its
// removal motion and the push fallback.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "assemble/cli/commands.h"
#include "assemble/cli/contact_options.h"
#include "assemble/cli/contact_json.h"
#include "assemble/cli/load_options.h"
#include "assemble/common/interrupt.h"
#include "assemble/common/timer.h"
#include "assemble/contact/contact_planner.h"
#include "assemble/disassembly/contact_check.h"
#include "assemble/disassembly/planner.h"
#include "assemble/io/atomic_file.h"
#include "assemble/io/json_util.h"

namespace assemble::cli {
namespace {

using nlohmann::json;

std::string Vec(const Eigen::Vector3d& v) {
  return fmt::format("({:.4g}, {:.4g}, {:.4g})", v.x(), v.y(), v.z());
}

// Unit vectors to three decimals, without "-0.000".
std::string Dir(const Eigen::Vector3d& v) {
  const auto c = [](double x) { return std::abs(x) < 5e-4 ? 0.0 : x; };
  return fmt::format("({:.3f}, {:.3f}, {:.3f})", c(v.x()), c(v.y()), c(v.z()));
}

std::vector<std::string> Ids(const geometry::Assembly& assembly, disassembly::PartSet set) {
  std::vector<std::string> ids;
  for (std::size_t p : disassembly::Members(set)) ids.push_back(assembly.part(p).id);
  return ids;
}

}  // namespace

Runner AddContactsCommand(CLI::App& app) {
  struct Args {
    std::string assembly;
    std::string part;
    std::size_t top = 5;
    std::string json_path;
    std::uint64_t seed = 1;
    double time_limit = 120;
    bool unchecked = false;
    ContactArgs contact;
    LoadArgs load;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "contacts",
      "List the best grasps (points, normals, Ferrari-Canny epsilon) and the push fallback for one "
      "part along its removal motion (from the first feasible sequence). Exit 0 when the part has "
      "a feasible contact, 1 when not.");
  cmd->add_option("assembly", args->assembly, "Folder of part meshes, assembly.json or ASAP config.json")
      ->required();
  cmd->add_option("--part", args->part, "Id of the part")->required();
  cmd->add_option("--top", args->top, "How many grasps to list (default 5)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{10000}));
  cmd->add_option("--json", args->json_path, "Write the report (assemble-contacts/1) here");
  cmd->add_option("--seed", args->seed, "Seed of the surface samples (printed; default 1)");
  cmd->add_option("--time-limit", args->time_limit,
                  "Seconds for finding the removal motion before giving up (default 120)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--unchecked-sequence", args->unchecked,
                "Take the removal motion from the first sequence found without the contact "
                "check (what `plan` would use if every removal could be carried; faster to ask "
                "why a part is refused). Without it, that sequence is used only when none "
                "passes the check");
  AddContactOptions(cmd, &args->contact);
  AddLoadOptions(cmd, &args->load);
  return [args]() {
    const io::LoadedAssembly loaded = io::LoadAssembly(args->assembly, ToLoadOptions(args->load));
    const geometry::Assembly& assembly = loaded.assembly;
    const std::optional<std::size_t> part = assembly.FindPart(args->part);
    if (!part) {
      std::string ids;
      for (const geometry::Part& p : assembly.parts()) ids += (ids.empty() ? "" : ", ") + p.id;
      throw InputError(fmt::format("{}: no part '{}' (parts: {})", args->assembly, args->part, ids));
    }
    if (assembly.num_parts() > disassembly::kMaxParts) {
      throw InputError(fmt::format("{}: {} parts; disassembly supports at most {}", args->assembly,
                                   assembly.num_parts(), disassembly::kMaxParts));
    }
    InstallInterruptHandler();
    std::printf("seed       %llu\n", static_cast<unsigned long long>(args->seed));
    std::fflush(stdout);
    const contact::ContactOptions contact_options = ToContactOptions(args->contact, args->seed);
    const disassembly::ContactExecutabilityCheck check(assembly, contact_options);

    // The part's removal motion: from the first feasible sequence with the contact level as isExec
    // (the same sequence `assemble plan` uses).
    const Stopwatch clock;
    const disassembly::PhysicsRemovalOracle oracle(assembly, disassembly::RemovalOptions{});
    disassembly::PlannerOptions planner_options;
    planner_options.time_limit_s = args->time_limit;
    planner_options.show_progress = true;
    const disassembly::AlwaysExecutable always;
    disassembly::DisassemblyResult sequence = disassembly::PlanDisassembly(
        assembly, oracle,
        args->unchecked ? static_cast<const disassembly::ExecutabilityCheck&>(always) : check,
        planner_options);
    bool unchecked_sequence = args->unchecked;
    if (!unchecked_sequence && sequence.status == disassembly::PlanStatus::kNoSolution) {
      // No sequence passes the contact check: report the part along the first sequence found
      // without it, which is what a user needs to see why the check refuses it.
      disassembly::DisassemblyResult plain =
          disassembly::PlanDisassembly(assembly, oracle, always, planner_options);
      if (plain.status == disassembly::PlanStatus::kSolved) {
        std::printf(
            "note       no sequence passes the contact check (%s); the part's removal "
            "below is from the first sequence found without it\n",
            sequence.message.c_str());
        sequence = std::move(plain);
        unchecked_sequence = true;
      }
    }
    const double sequence_ms = clock.ElapsedMs();
    if (sequence.status != disassembly::PlanStatus::kSolved) {
      std::fflush(stdout);
      std::fprintf(stderr, "no sequence, so no removal motion for '%s': %s\n", args->part.c_str(),
                   sequence.message.c_str());
      return kExitNoSolution;
    }
    disassembly::Removal removal;  // the base part: its assembled pose alone, nothing around it
    disassembly::PartSet statics = 0;
    std::string motion_text = "base part (placed first): grasps at its assembled pose, no other part present";
    for (std::size_t k = 0; k < sequence.removals.size(); ++k) {
      if (sequence.removal_order[k] != *part) continue;
      removal = sequence.removals[k];
      statics = sequence.removal_statics[k];
      motion_text = fmt::format("removed {} of {} ({} {} poses, {} static parts present)", k + 1,
                                assembly.num_parts() - 1, disassembly::ToString(removal.method),
                                removal.path_W.size(), disassembly::Count(statics));
    }
    const Stopwatch contact_clock;
    const contact::ContactReport report = check.Report(*part, statics, removal, args->top);
    const double contact_ms = contact_clock.ElapsedMs();
    const contact::PartContactModel& model = check.planner().Model(assembly.geometry(*part));
    const contact::ContactResult& best = report.best;

    std::printf("assembly   %s, %zu parts, units %s\n", assembly.name().c_str(), assembly.num_parts(),
                geometry::ToString(assembly.units()));
    std::printf("part       %s: %s\n", args->part.c_str(), motion_text.c_str());
    std::printf("candidates %zu surface samples, %zu antipodal pairs within the opening (mu %.3g); "
                "%zu grasps checked along %zu poses: %zu hit the part itself, %zu the table, %zu a "
                "static part at the start, %zu later\n",
                model.samples().size(), model.pairs().size(), check.planner().gripper().mu,
                best.grasps_tried, best.motion_poses, best.grasps_hit_part, best.grasps_hit_table,
                best.grasps_hit_start, best.grasps_hit_motion);
    if (!report.grasps.empty()) {
      std::printf("\n%4s %10s %9s  %-30s %-30s %s\n", "rank", "epsilon", "width", "point A (part frame)",
                  "point B", "normals A, B");
      for (std::size_t r = 0; r < report.grasps.size(); ++r) {
        const contact::ContactResult& g = report.grasps[r];
        std::printf("%4zu %10.4g %9.4g  %-30s %-30s %s %s\n", r + 1, g.quality, g.width,
                    Vec(g.points_P[0]).c_str(), Vec(g.points_P[1]).c_str(),
                    Dir(g.normals_P[0]).c_str(), Dir(g.normals_P[1]).c_str());
      }
    } else {
      std::printf("\ngrasps     none feasible\n");
    }
    if (!report.grasps.empty() && report.grasps.front().press) {
      const contact::Press& press = *report.grasps.front().press;
      std::printf(
          "press      the grasp lets go %.4g from the assembled pose, where the part is "
          "captured (%zu captured release poses); the pusher presses at %s normal %s\n",
          press.length, report.grasps.front().press_releases, Vec(press.point_P).c_str(),
          Dir(press.normal_P).c_str());
    }
    const contact::ContactResult& suction = report.suction;
    if (suction.status == contact::ContactStatus::kSuction) {
      std::printf(
          "\nsuction    point %s normal %s, utilisation %.3g (%zu of %zu samples hold the "
          "weight, %zu of those checked do not seal, %zu collide)\n",
          Vec(suction.points_P[0]).c_str(), Dir(suction.normals_P[0]).c_str(), suction.utilisation,
          suction.suction_candidates, model.samples().size(), suction.suction_no_seal,
          suction.suction_rejected);
    } else {
      std::printf("\nsuction    none: %s\n", suction.reason.c_str());
    }
    const contact::ContactResult& push = report.push;
    if (push.status == contact::ContactStatus::kPush) {
      std::printf("\npush       point %s normal %s force %s, residual %.3g (%zu of %zu samples within "
                  "the residual, %zu rejected by collision)\n",
                  Vec(push.points_P[0]).c_str(), Dir(push.normals_P[0]).c_str(),
                  Vec(push.force_P).c_str(), push.quality, push.pushes_in_residual,
                  push.push_candidates, push.pushes_rejected);
    } else {
      std::printf("\npush       none: %s\n", push.reason.c_str());
    }
    std::printf("best       %s%s\n", contact::ToString(best.status),
                best.status == contact::ContactStatus::kNone ? (": " + best.reason).c_str()
                : best.status == contact::ContactStatus::kGrasp
                    ? fmt::format(" (epsilon {:.4g})", best.quality).c_str()
                : best.status == contact::ContactStatus::kSuction
                    ? fmt::format(" (utilisation {:.3g})", best.utilisation).c_str()
                    : fmt::format(" (residual {:.3g})", best.quality).c_str());
    std::printf("time       sequence %.1f ms, contacts %.1f ms (part model %.1f ms)\n", sequence_ms,
                contact_ms, model.build_ms());

    if (!args->json_path.empty()) {
      json j;
      j["format"] = "assemble-contacts/1";
      j["units"] = geometry::ToString(assembly.units());
      j["assembly"] = assembly.name();
      json path = json::array();
      for (const Eigen::Isometry3d& X : removal.path_W) path.push_back(io::internal::PoseToJson(X));
      j["motion"] = {
          {"part", args->part},
          {"static", Ids(assembly, statics)},
          {"method", removal.path_W.empty() ? "none" : disassembly::ToString(removal.method)},
          {"contact_checked_sequence", !unchecked_sequence},
          {"path", path}};
      j["grasps"] = json::array();
      for (const contact::ContactResult& g : report.grasps) j["grasps"].push_back(ContactToJson(g));
      j["suction"] = ContactToJson(suction);
      j["push"] = ContactToJson(push);
      j["best"] = ContactToJson(best);
      j["stats"] = {{"seed", args->seed},
                    {"mu", check.planner().gripper().mu},
                    {"samples", model.samples().size()},
                    {"pairs", model.pairs().size()},
                    {"grasps_tried", best.grasps_tried},
                    {"suction_candidates", suction.suction_candidates},
                    {"suction_tried", suction.suction_tried},
                    {"motion_poses", best.motion_poses},
                    {"time_ms", {{"sequence", sequence_ms}, {"contacts", contact_ms}}}};
      io::WriteFileAtomically(args->json_path, j.dump(1) + "\n");
    }
    return best.status == contact::ContactStatus::kNone ? kExitNoSolution : kExitOk;
  };
}

}  // namespace assemble::cli
