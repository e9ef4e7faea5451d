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
#include <sched.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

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
#include <tbb/task_arena.h>

#include "assemble/common/error.h"
#include "assemble/common/timer.h"
#include "assemble/io/assembly_loader.h"

extern char** environ;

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

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.starts_with("model name")) {
      const std::size_t colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(" \t", colon + 1));
    }
  }
  return "unknown CPU";
}

int UsableCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0) return CPU_COUNT(&set);
  return static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
}

// Current resident set size, from /proc/self/statm (second field, in pages).
double ResidentMb() {
  std::ifstream statm("/proc/self/statm");
  long total_pages = 0, resident_pages = 0;
  statm >> total_pages >> resident_pages;
  return static_cast<double>(resident_pages) * static_cast<double>(sysconf(_SC_PAGESIZE)) /
         (1024.0 * 1024.0);
}

// Peak resident set size of this process (ru_maxrss is in KiB on Linux).
double PeakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

// "source/assembly" from the folder's last two components.
std::string Label(const fs::path& folder) {
  fs::path p = fs::absolute(folder).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return (p.parent_path().filename() / p.filename()).generic_string();
}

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

// Runs `bench_load --row folder` in a child process and waits for it. Returns its exit status.
int MeasureInChild(const char* self, const fs::path& folder, bool per_part) {
  std::fflush(stdout);
  std::string self_name = self, row_flag = "--row", folder_arg = folder.string();
  std::string per_part_flag = "--per-part";
  char* child_argv[] = {self_name.data(), row_flag.data(), folder_arg.data(),
                        per_part ? per_part_flag.data() : nullptr, nullptr};
  pid_t pid = 0;
  const int spawn_error =
      posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, child_argv, environ);
  if (spawn_error != 0) {
    std::printf("| %s | failed: cannot start a child process: %s |\n", Label(folder).c_str(),
                std::strerror(spawn_error));
    return 3;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return 3;
  }
  if (WIFSIGNALED(status)) {
    std::printf("| %s | crashed: signal %d (%s) |\n", Label(folder).c_str(), WTERMSIG(status),
                strsignal(WTERMSIG(status)));
    return 3;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 3;
}

int Main(int argc, char** argv) {
  bool per_part = false;
  std::optional<fs::path> row_folder;
  std::vector<fs::path> folders;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--per-part") {
      per_part = true;
    } else if (arg == "--row" && i + 1 < argc) {
      row_folder = argv[++i];
    } else if (arg == "--help" || arg == "-h" || arg.starts_with("-")) {
      std::printf(
          "usage: %s [--per-part] [ASSEMBLY_FOLDER...]\n"
          "       %s [--per-part] --row ASSEMBLY_FOLDER\n",
          argv[0], argv[0]);
      return arg == "--help" || arg == "-h" ? 0 : 2;
    } else {
      folders.emplace_back(arg);
    }
  }
  if (row_folder) return MeasureOne(*row_folder, per_part);
  if (folders.empty()) {
    const fs::path root = ASSEMBLE_ASSEMBLIES_DIR;
    folders = {root / "fabrica" / "gamepad", root / "industreal" / "gears_4part"};
  }

  std::printf("## bench_load\n\n");
  std::printf("machine: %s, %d usable CPUs (TBB concurrency %d); build %s\n\n", CpuModel().c_str(),
              UsableCpus(), tbb::this_task_arena::max_concurrency(), ASSEMBLE_BUILD_TYPE);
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
    const int status = MeasureInChild(argv[0], folder, per_part);
    if (status != 0) result = status;
  }
  return result;
}

}  // namespace
}  // namespace assemble::bench

int main(int argc, char** argv) { return assemble::bench::Main(argc, argv); }
