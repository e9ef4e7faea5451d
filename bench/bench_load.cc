// bench_load: time and memory to load an assembly and build its cached derived geometry, printed
// as one Markdown table row per assembly.
//
//   bench_load [FOLDER...]   one row per assembly folder (default: fabrica/gamepad and
//                            industreal/gears_4part under ASSEMBLE_ASSEMBLIES_DIR)
//   bench_load --row FOLDER  measures FOLDER in this process and prints its row only
//   --per-part               also prints a row per part (the time of each part's own call, taken
//                            inside the parallel loop) and the parts' warnings (on stderr)
//
// Every folder is measured in a fresh child process (this program re-executed with --row), so the
// peak RSS of a row is that assembly's own and not the largest of the rows before it.

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

#include "assemble/common/error.h"
#include "assemble/common/timer.h"
#include "assemble/io/assembly_loader.h"
#include "bench/bench_util.h"

namespace assemble::bench {
namespace {

namespace fs = std::filesystem;
using geometry::Assembly;
using geometry::PartGeometry;

// The project's performance target for one assembly: load + every cache built.
constexpr double kTargetMs = 1000;
constexpr double kTargetMb = 500;

constexpr const char* kTableHeader =
    "| assembly | parts | triangles | load ms | mass ms | BVH ms | samples ms | SDF ms | total ms "
    "| peak RSS MB | RSS +MB | warnings | target |\n"
    "|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|---|\n";

// Builds one cache of every part in parallel, as a caller that needs it for all parts would.
// Returns the wall time of the whole loop; `part_ms` receives each part's own call time.
template <typename Build>
double TimeOverParts(const Assembly& assembly, Build build, std::vector<double>* part_ms) {
  part_ms->assign(assembly.num_parts(), 0.0);
  const Stopwatch watch;
  tbb::parallel_for(std::size_t{0}, assembly.num_parts(), [&](std::size_t i) {
    const Stopwatch part_watch;
    build(assembly.geometry(i));
    (*part_ms)[i] = part_watch.ElapsedMs();
  });
  return watch.ElapsedMs();
}

void PrintParts(const std::string& label, const Assembly& assembly,
                const std::vector<double> (&part_ms)[4]) {
  for (std::size_t i = 0; i < assembly.num_parts(); ++i) {
    const geometry::Part& part = assembly.part(i);
    double sum = 0;
    for (const std::vector<double>& stage : part_ms) sum += stage[i];
    std::vector<std::string> warnings = part.mesh_report.Warnings();
    for (const std::string& w : assembly.geometry(i).warnings()) warnings.push_back(w);
    std::printf("| %s/%s | | %zu | | %.1f | %.1f | %.1f | %.1f | %.1f | | | %zu | |\n",
                label.c_str(), part.id.c_str(), part.mesh.num_faces(), part_ms[0][i], part_ms[1][i],
                part_ms[2][i], part_ms[3][i], sum, warnings.size());
    for (const std::string& w : warnings) {
      std::fprintf(stderr, "%s/%s: warning: %s\n", label.c_str(), part.id.c_str(), w.c_str());
    }
  }
}

int MeasureOne(const fs::path& folder, bool per_part) {
  const std::string label = Label(folder);
  const double rss_before = ResidentMb();
  try {
    Stopwatch watch;
    const io::LoadedAssembly loaded = io::LoadAssembly(folder);
    const double load_ms = watch.ElapsedMs();
    const Assembly& assembly = loaded.assembly;
    std::vector<double> part_ms[4];
    const double mass_ms = TimeOverParts(
        assembly, [](const PartGeometry& g) { g.mass_properties(); }, &part_ms[0]);
    const double bvh_ms = TimeOverParts(
        assembly, [](const PartGeometry& g) { g.collision_mesh(); }, &part_ms[1]);
    const double samples_ms = TimeOverParts(
        assembly, [](const PartGeometry& g) { g.samples(); }, &part_ms[2]);
    const double sdf_ms = TimeOverParts(
        assembly, [](const PartGeometry& g) { g.sdf(); }, &part_ms[3]);
    const double total_ms = load_ms + mass_ms + bvh_ms + samples_ms + sdf_ms;
    const double peak_mb = PeakRssMb();
    const double rss_increase_mb = ResidentMb() - rss_before;

    std::size_t triangles = 0, warnings = 0;
    for (std::size_t i = 0; i < assembly.num_parts(); ++i) {
      triangles += assembly.part(i).mesh.num_faces();
      warnings += assembly.part(i).mesh_report.Warnings().size();
      warnings += assembly.geometry(i).warnings().size();
    }
    const bool slow = total_ms >= kTargetMs, big = peak_mb >= kTargetMb;
    const char* target = !slow && !big ? "met"
                         : slow && big ? "MISSED (time, memory)"
                         : slow        ? "MISSED (time)"
                                       : "MISSED (memory)";
    std::printf(
        "| %s | %zu | %zu | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.0f | %.0f | %zu | %s |\n",
        label.c_str(), assembly.num_parts(), triangles, load_ms, mass_ms, bvh_ms, samples_ms,
        sdf_ms, total_ms, peak_mb, rss_increase_mb, warnings, target);
    if (per_part) PrintParts(label, assembly, part_ms);
    return 0;
  } catch (const InputError& e) {
    std::printf("| %s | failed: %s |\n", label.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::printf("| %s | internal error: %s |\n", label.c_str(), e.what());
    return 3;
  }
}

int Main(int argc, char** argv) {
  CLI::App app{"bench_load: load and cache-build time and memory per assembly, as a Markdown table"};
  bool per_part = false;
  std::vector<fs::path> folders;
  std::optional<fs::path> row_folder;
  app.add_flag("--per-part", per_part, "A row per part too");
  app.add_option("folders", folders, "Assembly folders (default: gamepad and gears_4part)");
  app.add_option("--row", row_folder, "One row in this process")->group("");
  if (const auto code = ParseCommandLine(app, argc, argv)) return *code;
  if (row_folder) return MeasureOne(*row_folder, per_part);
  if (folders.empty()) {
    const fs::path root = ASSEMBLE_ASSEMBLIES_DIR;
    folders = {root / "fabrica" / "gamepad", root / "industreal" / "gears_4part"};
  }

  std::printf("## bench_load\n\n");
  std::printf("machine: %s; build %s\n\n", MachineLine().c_str(), ASSEMBLE_BUILD_TYPE);
  std::printf(
      "target per assembly: load + cache build < %.0f ms and peak RSS < %.0f MB. Each row "
      "is a fresh process; every stage runs over all parts with tbb::parallel_for; load = "
      "read + validate + clean; SDF at the default SdfOptions.\n\n",
      kTargetMs, kTargetMb);
  std::printf("%s", kTableHeader);
  int result = 0;
  for (const fs::path& folder : folders) {
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) {
      std::printf("| %s | skipped: no assembly folder at %s |\n", Label(folder).c_str(),
                  folder.string().c_str());
      continue;
    }
    std::vector<std::string> args = {"--row", folder.string()};
    if (per_part) args.push_back("--per-part");
    const int status = RunSelfInChild(args, Label(folder));
    if (status != 0) result = status;
  }
  return result;
}

}  // namespace
}  // namespace assemble::bench

int main(int argc, char** argv) { return assemble::bench::Main(argc, argv); }
