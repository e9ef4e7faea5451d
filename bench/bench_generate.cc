// bench_generate: the procedural blueprints and what the planner's full enumeration costs on
// them, per family, as a Markdown table. For each family the first blueprints (k = 0, 1, ...)
// with at most --max-parts parts are written to a temporary folder, loaded as the dataset writer
// loads them, and enumerated twice: with the default oracle (sweeps, then pushes) and with
// straight sweeps only (RemovalOptions::use_physics = false). With --cage-baseline a third time
// without cage proofs (RemovalOptions::cage_proofs = false), to measure what they save; "same
// graph" then counts blueprints whose state graphs (states, removable and feasible-next parts)
// are identical both ways.
//
//   bench_generate [--per-family N] [--max-parts P] [--seed S] [--time-limit SECONDS]
//                  [--cage-baseline] [FAMILY...]
//
// Times are process CPU time (all threads, getrusage), the cost per core; wall time is printed
// beside the enumeration's.
#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "assemble/common/timer.h"
#include "assemble/disassembly/planner.h"
#include "assemble/generate/generator.h"
#include "assemble/io/assembly_loader.h"
#include "bench/bench_util.h"

namespace assemble::bench {
namespace {

namespace fs = std::filesystem;

double CpuMs() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return 1e3 * (usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-3 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double Max(const std::vector<double>& v) {
  return v.empty() ? 0 : *std::max_element(v.begin(), v.end());
}

struct Enumeration {
  disassembly::DisassemblyResult result;
  double cpu_ms = 0;
  double wall_ms = 0;
};

Enumeration Enumerate(const geometry::Assembly& assembly, bool physics, double time_limit,
                      bool cage_proofs = true) {
  Enumeration e;
  const double cpu0 = CpuMs();
  const Stopwatch wall;
  disassembly::RemovalOptions removal;
  removal.use_physics = physics;
  removal.cage_proofs = cage_proofs;
  const disassembly::PhysicsRemovalOracle oracle(assembly, removal);
  disassembly::PlannerOptions options;
  options.enumerate_all = true;
  options.time_limit_s = time_limit;
  e.result =
      disassembly::PlanDisassembly(assembly, oracle, disassembly::AlwaysExecutable{}, options);
  e.cpu_ms = CpuMs() - cpu0;
  e.wall_ms = wall.ElapsedMs();
  return e;
}

int Main(int argc, char** argv) {
  CLI::App app{"bench_generate: generated blueprints per family and the planner on them"};
  int per_family = 3, max_parts = 10;
  std::uint64_t seed = 1;
  double time_limit = 600;
  std::vector<std::string> family_names;
  bool cage_baseline = false;
  app.add_flag("--cage-baseline", cage_baseline,
               "Enumerate once more without cage proofs, for comparison");
  app.add_option("--per-family", per_family, "Blueprints per family")
      ->capture_default_str()
      ->check(Positive());
  app.add_option("--max-parts", max_parts, "Part budget per blueprint")
      ->capture_default_str()
      ->check(CLI::Range(2, 20));
  app.add_option("--seed", seed, "Seed of the blueprints")->capture_default_str();
  app.add_option("--time-limit", time_limit, "Seconds per enumeration")
      ->capture_default_str()
      ->check(Positive());
  app.add_option("families", family_names, "Families (default: all)")
      ->check([](const std::string& name) {
        return generate::ParseFamily(name) ? std::string() : "unknown family " + name;
      });
  if (const auto code = ParseCommandLine(app, argc, argv)) return *code;
  std::vector<generate::Family> families;
  for (const std::string& name : family_names) families.push_back(*generate::ParseFamily(name));
  if (families.empty()) families = generate::AllFamilies();
  const fs::path dir =
      fs::temp_directory_path() / fmt::format("bench_generate_{}", static_cast<long>(getpid()));

  std::printf("## bench_generate\n\n");
  std::printf("machine: %s\n\n", MachineLine().c_str());
  std::printf(
      "target: >= 1 blueprint per second per core including the planner's full enumeration, for "
      "blueprints up to 10 parts. Per family the first %d blueprints (seed %llu) with at most %d "
      "parts; times are CPU ms per blueprint (all threads), enumeration = load + oracle setup + "
      "PlanDisassembly(enumerate_all), time limit %.0f s. \"sweeps only\" repeats it with "
      "use_physics = false; \"agrees\" counts blueprints where both find the same number of "
      "sequences. \"pushes\" = removals of the reported sequence that needed a pushed "
      "simulation.%s\n\n",
      per_family, static_cast<unsigned long long>(seed), max_parts, time_limit,
      cage_baseline ? " \"no cage\" enumerates without cage proofs (cage_proofs = false); \"same "
                      "graph\" counts blueprints whose state graphs are identical both ways."
                    : "");
  std::printf(
      "| family | blueprints | parts min / median / max | generate ms | enumerate ms median / max "
      "| enumerate wall ms median | sequences median | solved | pushes / removals | sweeps only ms "
      "median / max | sweeps only agrees | blueprints / s / core |%s\n"
      "|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|%s\n",
      cage_baseline ? " cage proofs | no cage ms median / max | same graph |" : "",
      cage_baseline ? "--:|--:|--:|" : "");
  for (generate::Family family : families) {
    std::vector<double> parts, gen_ms, enum_ms, enum_wall, sequences, sweep_ms, nocage_ms;
    int solved = 0, agrees = 0, pushes = 0, removals = 0, same_graph = 0;
    std::size_t cage_proofs = 0;
    for (std::uint64_t k = 0; static_cast<int>(parts.size()) < per_family && k < 400; ++k) {
      const double cpu0 = CpuMs();
      const generate::Blueprint bp = generate::GenerateBlueprint(family, seed, k);
      const double ms = CpuMs() - cpu0;
      gen_ms.push_back(ms);
      if (static_cast<int>(bp.parts.size()) > max_parts) continue;
      generate::WriteBlueprint(bp, dir / bp.id);
      const double load0 = CpuMs();
      const io::LoadedAssembly loaded = io::LoadAssembly(dir / bp.id);
      const double load_ms = CpuMs() - load0;
      parts.push_back(static_cast<double>(bp.parts.size()));
      const Enumeration full = Enumerate(loaded.assembly, true, time_limit);
      enum_ms.push_back(load_ms + full.cpu_ms);
      enum_wall.push_back(full.wall_ms);
      const bool ok = full.result.status == disassembly::PlanStatus::kSolved;
      solved += ok;
      if (ok) sequences.push_back(full.result.num_sequences);
      for (const disassembly::Removal& r : full.result.removals) {
        ++removals;
        pushes += r.method == disassembly::RemovalMethod::kPhysics;
      }
      const Enumeration sweeps = Enumerate(loaded.assembly, false, time_limit);
      sweep_ms.push_back(load_ms + sweeps.cpu_ms);
      agrees += ok && sweeps.result.status == disassembly::PlanStatus::kSolved &&
                sweeps.result.num_sequences == full.result.num_sequences;
      std::fprintf(stderr,
                   "  %s: %zu parts (%s), %s, %.0f sequences, %.0f ms (sweeps only %.0f ms, %.0f "
                   "sequences)\n",
                   bp.id.c_str(), bp.parts.size(), bp.variant.c_str(),
                   disassembly::ToString(full.result.status), full.result.num_sequences,
                   full.cpu_ms, sweeps.cpu_ms, sweeps.result.num_sequences);
      cage_proofs += full.result.stats.cage_proofs;
      if (cage_baseline) {
        // A fresh load: the assembly caches each part's field, which the first run built.
        const double reload0 = CpuMs();
        const io::LoadedAssembly fresh = io::LoadAssembly(dir / bp.id);
        const double reload_ms = CpuMs() - reload0;
        const Enumeration plain = Enumerate(fresh.assembly, true, time_limit, false);
        nocage_ms.push_back(reload_ms + plain.cpu_ms);
        bool same = plain.result.status == full.result.status &&
                    plain.result.states.size() == full.result.states.size();
        for (std::size_t j = 0; same && j < full.result.states.size(); ++j) {
          const disassembly::StateInfo& a = full.result.states[j];
          const disassembly::StateInfo& b = plain.result.states[j];
          same = a.parts == b.parts && a.removable == b.removable &&
                 a.feasible_next == b.feasible_next;
        }
        same_graph += same;
      }
      fs::remove_all(dir / bp.id);
    }
    const double per_blueprint = Median(gen_ms) + Median(enum_ms);
    std::printf(
        "| %s | %zu | %.0f / %.0f / %.0f | %.0f | %.0f / %.0f | %.0f | %.0f | %d / %zu | %d / %d | "
        "%.0f / %.0f | %d / %zu | %.2f |",
        generate::ToString(family), parts.size(),
        parts.empty() ? 0 : *std::min_element(parts.begin(), parts.end()), Median(parts),
        Max(parts), Median(gen_ms), Median(enum_ms), Max(enum_ms), Median(enum_wall),
        Median(sequences), solved, parts.size(), pushes, removals, Median(sweep_ms), Max(sweep_ms),
        agrees, parts.size(), per_blueprint > 0 ? 1000 / per_blueprint : 0);
    if (cage_baseline) {
      std::printf(" %zu | %.0f / %.0f | %d / %zu |", cage_proofs, Median(nocage_ms),
                  Max(nocage_ms), same_graph, parts.size());
    }
    std::printf("\n");
    std::fflush(stdout);
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  return 0;
}

}  // namespace
}  // namespace assemble::bench

int main(int argc, char** argv) { return assemble::bench::Main(argc, argv); }
