// bench_contact: the contact level on real assemblies, as Markdown tables. For every assembly: a
// disassembly sequence (straight sweeps and pushes, every removal accepted), then per part the
// contact model (surface samples, antipodal pairs ranked by Ferrari–Canny ε, timed once) and the
// contact for its removal motion with the parts still present (grasp, push or why none, timed),
// and finally the disassembly again with the contact check as its isExec, counting the removals
// it rejects.
//
//   bench_contact [--time-limit S] [--samples N] [FOLDER...]   default: every assembly under
//                                                              ASSEMBLE_ASSEMBLIES_DIR
//   bench_contact --assembly FOLDER S N                        one assembly, in this process
//
// Each assembly runs in a fresh child process so that its peak RSS is its own.
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "assemble/common/timer.h"
#include "assemble/contact/contact_planner.h"
#include "assemble/disassembly/contact_check.h"
#include "assemble/disassembly/planner.h"
#include "assemble/io/assembly_loader.h"
#include "bench/bench_util.h"

namespace assemble::bench {
namespace {

namespace fs = std::filesystem;

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

int MeasureAssembly(const fs::path& folder, double time_limit, std::size_t samples) {
  try {
    const io::LoadedAssembly loaded = io::LoadAssembly(folder);
    const geometry::Assembly& assembly = loaded.assembly;
    std::printf("### %s (%zu parts, diagonal %.4g %s)\n\n", Label(folder).c_str(),
                assembly.num_parts(), assembly.Diagonal(), geometry::ToString(assembly.units()));
    const disassembly::PhysicsRemovalOracle oracle(assembly, {});
    disassembly::PlannerOptions planner_options;
    planner_options.time_limit_s = time_limit;
    const disassembly::AlwaysExecutable always;
    const disassembly::DisassemblyResult plan =
        disassembly::PlanDisassembly(assembly, oracle, always, planner_options);

    contact::ContactOptions options;
    options.samples = samples;
    const disassembly::ContactExecutabilityCheck check(assembly, options);
    const contact::ContactPlanner& planner = check.planner();

    // Removal k of the sequence, per part (the base part has none).
    std::vector<int> removal_of(assembly.num_parts(), -1);
    for (std::size_t k = 0; k < plan.removals.size(); ++k)
      removal_of[plan.removal_order[k]] = static_cast<int>(k);

    std::printf(
        "| part | triangles | pairs | best ε | median ε | model ms | removal | contact | quality | "
        "grasps tried | rejected: part / table / start / motion | check ms | reason |\n"
        "|---|--:|--:|--:|--:|--:|---|---|--:|--:|---|--:|---|\n");
    std::vector<double> model_ms, check_ms, best_eps, pair_counts;
    std::size_t grasps = 0, pushes = 0, nones = 0;
    for (std::size_t p = 0; p < assembly.num_parts(); ++p) {
      const geometry::PartGeometry& geometry = assembly.geometry(p);
      geometry.mass_properties();  // derived data the model reads, not the model's own time
      geometry.collision_mesh();
      const Stopwatch model_clock;
      const contact::PartContactModel& model = planner.Model(geometry);
      const double build_ms = model_clock.ElapsedMs();
      model_ms.push_back(build_ms);
      std::vector<double> eps;
      for (const contact::GraspPair& pair : model.pairs()) eps.push_back(pair.epsilon);
      const double best = eps.empty() ? 0 : eps.front();
      best_eps.push_back(best);
      pair_counts.push_back(static_cast<double>(model.pairs().size()));
      std::string removal = "base", kind = "-", quality = "-", tried = "-", rejected = "-",
                  time = "-", reason;
      if (removal_of[p] >= 0) {
        const auto k = static_cast<std::size_t>(removal_of[p]);
        const Stopwatch check_clock;
        const contact::ContactResult r =
            check.FindContact(p, plan.removal_statics[k], plan.removals[k]);
        const double ms = check_clock.ElapsedMs();
        check_ms.push_back(ms);
        removal = disassembly::ToString(plan.removals[k].method);
        kind = contact::ToString(r.status);
        quality =
            r.status == contact::ContactStatus::kNone ? "-" : fmt::format("{:.4g}", r.quality);
        tried = fmt::format("{}", r.grasps_tried);
        rejected = fmt::format("{} / {} / {} / {}", r.grasps_hit_part, r.grasps_hit_table,
                               r.grasps_hit_start, r.grasps_hit_motion);
        time = fmt::format("{:.1f}", ms);
        reason = r.reason;
        grasps += r.status == contact::ContactStatus::kGrasp;
        pushes += r.status == contact::ContactStatus::kPush;
        nones += r.status == contact::ContactStatus::kNone;
      }
      std::printf("| %s | %zu | %zu | %.4g | %.4g | %.1f | %s | %s | %s | %s | %s | %s | %s |\n",
                  assembly.part(p).id.c_str(), assembly.part(p).mesh.num_faces(),
                  model.pairs().size(), best, Median(eps), build_ms, removal.c_str(), kind.c_str(),
                  quality.c_str(), tried.c_str(), rejected.c_str(), time.c_str(), reason.c_str());
    }

    // The disassembly again, with the contact check as isExec (models already built).
    const Stopwatch exec_clock;
    const disassembly::DisassemblyResult with_contacts =
        disassembly::PlanDisassembly(assembly, oracle, check, planner_options);
    const double exec_ms = exec_clock.ElapsedMs();
    std::printf(
        "\nsequence without contacts: %s (%zu removals). Contacts for those removals: %zu grasps, "
        "%zu pushes, %zu none. Median per part: %.0f pairs, best ε %.4g, model %.1f ms, check %.1f "
        "ms "
        "(max %.1f ms).\nWith the contact check as isExec: %s in %.0f ms, %zu removals rejected, "
        "%zu "
        "checks (%zu grasps, %zu pushes). Peak RSS %.0f MB.\n\n",
        disassembly::ToString(plan.status), plan.removals.size(), grasps, pushes, nones,
        Median(pair_counts), Median(best_eps), Median(model_ms), Median(check_ms),
        check_ms.empty() ? 0.0 : *std::max_element(check_ms.begin(), check_ms.end()),
        disassembly::ToString(with_contacts.status), exec_ms, with_contacts.stats.exec_rejections,
        check.grasps() + check.pushes() + check.rejections(), check.grasps(), check.pushes(),
        PeakRssMb());
    return plan.status == disassembly::PlanStatus::kSolved ? 0 : 1;
  } catch (const std::exception& e) {
    std::printf("| %s | failed: %s |\n\n", Label(folder).c_str(), e.what());
    return 3;
  }
}

int Main(int argc, char** argv) {
  CLI::App app{"bench_contact: the contact level per real assembly and part, as a Markdown table"};
  TableArgs args;
  AddTableArgs(app, &args, 0);
  std::size_t samples = contact::ContactOptions{}.samples;
  app.add_option("--samples", samples, "Surface samples per part")
      ->capture_default_str()
      ->check(Positive());
  std::vector<std::string> row;  // FOLDER TIME_LIMIT SAMPLES: one assembly in this process
  app.add_option("--assembly", row, "One assembly in this process")->expected(3)->group("");
  if (const auto code = ParseCommandLine(app, argc, argv)) return *code;
  if (!row.empty()) return MeasureAssembly(row[0], RowNumber(row[1], "--assembly time limit"),
                                          RowInteger(row[2], "--assembly samples"));
  if (args.folders.empty()) args.folders = io::FindAssemblyFolders(ASSEMBLE_ASSEMBLIES_DIR);
  const double time_limit = args.time_limit;
  const std::vector<fs::path>& folders = args.folders;
  std::printf("## bench_contact\n\n");
  std::printf("machine: %s\n\n", MachineLine().c_str());
  std::printf(
      "target: every part gets a contact for its removal motion or a clear reason; median check "
      "under 10 ms per part. %zu surface samples per part, default gripper (fractions of the "
      "assembly diagonal, see contact/gripper.h), μ = 0.2. model = samples + antipodal pairs + ε "
      "(once per part); check = one ContactPlanner::Plan for the part's removal with the parts "
      "still present. pairs = antipodal pairs with ε > 0, each tried at 8 approach directions.\n\n",
      samples);
  int result = 0;
  for (const fs::path& folder : folders) {
    const int status = RunSelfInChild(
        {"--assembly", folder.string(), fmt::format("{}", time_limit), fmt::format("{}", samples)},
        Label(folder));
    if (status > 1) result = status;
  }
  return result;
}

}  // namespace
}  // namespace assemble::bench

int main(int argc, char** argv) { return assemble::bench::Main(argc, argv); }
