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
#include "assemble/io/assembly_loader.h"
#include "assemble/io/atomic_file.h"
#include "assemble/io/json_util.h"

namespace assemble::cli {
namespace {

using disassembly::DisassemblyResult;
using nlohmann::json;

std::vector<std::string> Ids(const geometry::Assembly& assembly, const std::vector<std::size_t>& parts) {
  std::vector<std::string> ids;
  for (std::size_t p : parts) ids.push_back(assembly.part(p).id);
  return ids;
}

std::vector<std::string> Ids(const geometry::Assembly& assembly, disassembly::PartSet set) {
  return Ids(assembly, disassembly::Members(set));
}

}  // namespace

/// The disassembly result as JSON, format "assemble-disassembly/1" (docs/formats.md). `contacts`
/// (from --contacts): one per removal, or empty.
std::string DisassemblyToJson(const io::LoadedAssembly& loaded, const DisassemblyResult& result,
                              bool world_axes, std::uint64_t seed,
                              const std::vector<contact::ContactResult>& contacts = {}) {
  const geometry::Assembly& assembly = loaded.assembly;
  json j;
  j["format"] = "assemble-disassembly/1";
  j["units"] = geometry::ToString(assembly.units());
  json parts = json::array();
  for (const geometry::Part& part : assembly.parts()) {
    parts.push_back({{"id", part.id},
                     {"mesh", part.mesh_path.string()},
                     {"assembled_pose", io::internal::PoseToJson(part.X_WP)}});
  }
  j["assembly"] = {{"name", assembly.name()}, {"up", io::internal::ToJson(assembly.up())}, {"parts", parts}};
  j["status"] = disassembly::ToString(result.status);
  if (!result.message.empty()) j["message"] = result.message;
  j["sequence"] = Ids(assembly, result.sequence);
  j["removal_order"] = Ids(assembly, result.removal_order);
  j["removals"] = json::array();
  for (std::size_t k = 0; k < result.removals.size(); ++k) {
    const disassembly::Removal& r = result.removals[k];
    json path = json::array();
    for (const Eigen::Isometry3d& X : r.path_W) path.push_back(io::internal::PoseToJson(X));
    j["removals"].push_back({{"part", assembly.part(result.removal_order[k]).id},
                             {"static", Ids(assembly, result.removal_statics[k])},
                             {"method", disassembly::ToString(r.method)},
                             {"direction", io::internal::ToJson(r.direction_W)},
                             {"path", path}});
    if (!r.then_direction_W.isZero()) {
      j["removals"].back()["then_direction"] = io::internal::ToJson(r.then_direction_W);
    }
    if (k < contacts.size()) j["removals"].back()["contact"] = ContactToJson(contacts[k]);
  }
  if (!result.states.empty()) {
    json states = json::array();
    for (const disassembly::StateInfo& s : result.states) {
      states.push_back({{"parts", Ids(assembly, s.parts)},
                        {"removable", Ids(assembly, s.removable)},
                        {"feasible_next", Ids(assembly, s.feasible_next)},
                        {"sequences", s.sequences}});
    }
    j["enumeration"] = {{"num_sequences", result.num_sequences},
                        {"num_states", result.states.size()},
                        {"states", states}};
  }
  const disassembly::PlannerStats& st = result.stats;
  j["stats"] = {{"seed", seed},
                {"directions", world_axes ? "world-axes" : "inertia-axes"},
                {"time_ms", st.time_ms},
                {"states", st.states},
                {"removal_queries", st.removal_queries},
                {"oracle_calls", st.oracle_calls},
                {"cache_hits_success", st.cache_hits_success},
                {"cache_hits_failure", st.cache_hits_failure},
                {"translation_sweeps", st.translation_sweeps},
                {"simulations", st.simulations},
                {"sweeps_skipped", st.sweeps_skipped},
                {"simulations_skipped", st.simulations_skipped},
                {"cage_proofs", st.cage_proofs},
                {"exec_rejections", st.exec_rejections},
                {"numerical_warnings", st.numerical_warnings}};
  return j.dump(1) + "\n";
}

Runner AddDisassembleCommand(CLI::App& app) {
  struct Args {
    std::string assembly;
    std::string json_path;
    bool all = false;
    bool world_axes = false;
    bool no_physics = false;
    bool no_chain = false;
    bool no_cage = false;
    bool round_screws_only = false;
    std::uint64_t seed = 1;
    double time_limit = 120;
    std::size_t max_states = 200000;
    bool contacts = false;
    ContactArgs contact;
    LoadArgs load;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "disassemble",
      "Find a feasible assembly sequence by taking the assembly apart in simulation (exit 0), or "
      "say why none exists within the limits (exit 1).");
  cmd->add_option("assembly", args->assembly, "Folder of part meshes, assembly.json or ASAP config.json")
      ->required();
  cmd->add_flag("--all", args->all, "Enumerate every feasible sequence (as a state graph)");
  cmd->add_option("--json", args->json_path, "Write the result (assemble-disassembly/1) here");
  cmd->add_option("--seed", args->seed, "Seed for randomized steps (printed; default 1)");
  cmd->add_option("--time-limit", args->time_limit, "Seconds before giving up (default 120)");
  cmd->add_option("--max-states", args->max_states, "States explored before giving up (default 200000)");
  cmd->add_flag("--world-axes", args->world_axes,
                "Baseline: push along world axes only, as Assemble-Them-All does");
  cmd->add_flag("--no-physics", args->no_physics, "Straight translations only (no simulation)");
  cmd->add_flag("--no-chain", args->no_chain,
                "Single pushes only: no second push from where a push stopped");
  cmd->add_flag("--no-cage", args->no_cage,
                "Simulate the pushes of caged parts too (no cage proofs; the same answers, slower)");
  cmd->add_flag("--round-screws-only", args->round_screws_only,
                "Screw pushes only about axes a part is nearly round about: faster, but misses "
                "parts that a turn twists out (docs/architecture.md)");
  // The contact level as the executability check (issue 4).
  CLI::Option* contacts_flag = cmd->add_flag(
      "--contacts", args->contacts,
      "Accept a removal only if a grasp or a push can carry the part along it (contact level)");
  AddContactOptions(cmd, &args->contact, "With --contacts: ");
  args->contact.mu_option->needs(contacts_flag);
  args->contact.gripper_option->needs(contacts_flag);
  AddLoadOptions(cmd, &args->load);
  return [args]() {
    const io::LoadedAssembly loaded = io::LoadAssembly(args->assembly, ToLoadOptions(args->load));
    const geometry::Assembly& assembly = loaded.assembly;
    if (assembly.num_parts() > disassembly::kMaxParts) {
      throw InputError(fmt::format("{}: {} parts; disassembly supports at most {}", args->assembly,
                                   assembly.num_parts(), disassembly::kMaxParts));
    }
    InstallInterruptHandler();
    std::printf("seed       %llu\n", static_cast<unsigned long long>(args->seed));
    std::fflush(stdout);
    const Stopwatch clock;
    disassembly::RemovalOptions removal_options;
    removal_options.directions = args->world_axes ? disassembly::DirectionSet::kWorldAxes
                                                  : disassembly::DirectionSet::kInertiaAxes;
    removal_options.use_physics = !args->no_physics;
    removal_options.chain_pushes = !args->no_chain;
    removal_options.cage_proofs = !args->no_cage;
    if (args->round_screws_only) {
      removal_options.max_screw_anisotropy = disassembly::RemovalOptions::kRoundScrewsOnly;
    }
    const disassembly::PhysicsRemovalOracle oracle(assembly, removal_options);
    const double setup_ms = clock.ElapsedMs();
    disassembly::PlannerOptions options;
    options.enumerate_all = args->all;
    options.time_limit_s = args->time_limit;
    options.max_states = args->max_states;
    options.show_progress = true;
    const disassembly::AlwaysExecutable always;
    std::unique_ptr<disassembly::ContactExecutabilityCheck> contact_check;
    if (args->contacts) {
      const contact::ContactOptions contact_options = ToContactOptions(args->contact, args->seed);
      contact_check = std::make_unique<disassembly::ContactExecutabilityCheck>(assembly, contact_options);
    }
    const disassembly::ExecutabilityCheck& exec =
        contact_check ? static_cast<const disassembly::ExecutabilityCheck&>(*contact_check) : always;
    const DisassemblyResult result = disassembly::PlanDisassembly(assembly, oracle, exec, options);
    std::vector<contact::ContactResult> contacts;  // --contacts: the contact of every removal
    if (contact_check) {
      for (std::size_t k = 0; k < result.removals.size(); ++k) {
        contacts.push_back(contact_check->FindContact(result.removal_order[k], result.removal_statics[k],
                                                      result.removals[k]));
      }
    }

    std::printf("assembly   %s, %zu parts, units %s\n", assembly.name().c_str(), assembly.num_parts(),
                geometry::ToString(assembly.units()));
    std::printf("status     %s%s%s\n", disassembly::ToString(result.status),
                result.message.empty() ? "" : ": ", result.message.c_str());
    if (!result.sequence.empty()) {
      std::string sequence;
      for (std::size_t p : result.sequence) sequence += (sequence.empty() ? "" : " ") + assembly.part(p).id;
      std::printf("sequence   %s   (assembly order; removal is the reverse)\n", sequence.c_str());
      std::printf("\n%-24s %-12s %9s  %s\n", "removed part", "method", "poses", "direction");
      for (std::size_t k = 0; k < result.removals.size(); ++k) {
        const disassembly::Removal& r = result.removals[k];
        std::printf("%-24s %-12s %9zu  (%.3f, %.3f, %.3f)",
                    assembly.part(result.removal_order[k]).id.c_str(), disassembly::ToString(r.method),
                    r.path_W.size(), r.direction_W.x(), r.direction_W.y(), r.direction_W.z());
        if (!r.then_direction_W.isZero()) {
          std::printf(" then (%.3f, %.3f, %.3f)", r.then_direction_W.x(), r.then_direction_W.y(),
                      r.then_direction_W.z());
        }
        std::printf("\n");
      }
      std::printf("%-24s %s\n", assembly.part(result.removal_order.back()).id.c_str(), "base (stays)");
    }
    if (!contacts.empty()) {
      std::printf("\n%-24s %-8s %12s  %s\n", "removed part", "contact", "quality", "points (part frame)");
      for (std::size_t k = 0; k < contacts.size(); ++k) {
        const contact::ContactResult& c = contacts[k];
        std::string points;
        for (const Eigen::Vector3d& p : c.points_P) {
          points += fmt::format("{}({:.4g}, {:.4g}, {:.4g})", points.empty() ? "" : " ", p.x(), p.y(), p.z());
        }
        if (c.press) points += fmt::format(", then pressed {:.4g} home", c.press->length);
        std::printf("%-24s %-8s %12s  %s\n", assembly.part(result.removal_order[k]).id.c_str(),
                    contact::ToString(c.status),
                    c.status == contact::ContactStatus::kNone ? "-" : fmt::format("{:.4g}", c.quality).c_str(),
                    c.status == contact::ContactStatus::kNone ? c.reason.c_str() : points.c_str());
      }
    }
    if (args->all && result.status == disassembly::PlanStatus::kSolved) {
      std::printf("\nfeasible sequences  %.17g over %zu states\n", result.num_sequences, result.states.size());
    }
    const disassembly::PlannerStats& st = result.stats;
    std::printf("\ntime       %.1f ms (setup %.1f ms)\n", st.time_ms + setup_ms, setup_ms);
    std::printf("queries    %zu: %zu computed (%zu sweeps, %zu simulations), %zu saved by the cache "
                "(%zu from successes, %zu from failures)\n",
                st.removal_queries, st.oracle_calls, st.translation_sweeps, st.simulations,
                st.cache_hits_success + st.cache_hits_failure, st.cache_hits_success,
                st.cache_hits_failure);
    std::printf("memory     %zu sweeps and %zu simulations not run: remembered failures\n",
                st.sweeps_skipped, st.simulations_skipped);
    std::printf("cages      %zu parts proved caged: no push simulated\n", st.cage_proofs);
    if (contact_check) {
      std::printf(
          "contacts   %zu removals rejected by the contact check (mu %.3g; %zu grasps, %zu "
          "suction holds, %zu pushes accepted)\n",
          st.exec_rejections, contact_check->planner().gripper().mu, contact_check->grasps(),
          contact_check->suctions(), contact_check->pushes());
    }
    if (st.numerical_warnings > 0) std::printf("warnings   %zu numerical (simulations stopped)\n", st.numerical_warnings);
    if (!args->json_path.empty()) {
      io::WriteFileAtomically(args->json_path,
                              DisassemblyToJson(loaded, result, args->world_axes, args->seed, contacts));
    }
    if (result.status == disassembly::PlanStatus::kSolved) return kExitOk;
    std::fflush(stdout);
    std::fprintf(stderr, "no sequence: %s\n", result.message.c_str());
    return kExitNoSolution;
  };
}

}  // namespace assemble::cli
