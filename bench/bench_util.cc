#include "bench/bench_util.h"

#include <sched.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <fmt/format.h>
#include <tbb/task_arena.h>

extern char** environ;

namespace assemble::bench {
namespace fs = std::filesystem;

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

std::string MachineLine() {
  return fmt::format("{}, {} usable CPUs (TBB concurrency {})", CpuModel(), UsableCpus(),
                     tbb::this_task_arena::max_concurrency());
}

double ResidentMb() {
  std::ifstream statm("/proc/self/statm");
  long total_pages = 0, resident_pages = 0;
  statm >> total_pages >> resident_pages;
  return static_cast<double>(resident_pages) * static_cast<double>(sysconf(_SC_PAGESIZE)) /
         (1024.0 * 1024.0);
}

double PeakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

std::string Label(const fs::path& folder) {
  fs::path p = fs::absolute(folder).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return (p.parent_path().filename() / p.filename()).generic_string();
}

int RunSelfInChild(const std::vector<std::string>& args, const std::string& label) {
  std::fflush(stdout);
  std::vector<std::string> storage = {"/proc/self/exe"};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawn_error = posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv.data(), environ);
  if (spawn_error != 0) {
    std::printf("| %s | failed: cannot start a child process: %s |\n", label.c_str(),
                std::strerror(spawn_error));
    return 3;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return 3;
  }
  if (WIFSIGNALED(status)) {
    std::printf("| %s | crashed: signal %d (%s) |\n", label.c_str(), WTERMSIG(status),
                strsignal(WTERMSIG(status)));
    return 3;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 3;
}

CLI::Validator Positive() {
  return CLI::Validator(
      [](const std::string& text) -> std::string {
        double value = 0;
        if (CLI::detail::lexical_cast(text, value) && value > 0) return {};
        return "expected a number above zero, got '" + text + "'";
      },
      "POSITIVE");
}

void AddTableArgs(CLI::App& app, TableArgs* args, int row_values) {
  app.add_option("--time-limit", args->time_limit, "Seconds per assembly for the sequence level")
      ->capture_default_str()
      ->check(Positive());
  app.add_option("folders", args->folders,
                 "Assembly folders (default: every assembly under ASSEMBLE_ASSEMBLIES_DIR)");
  if (row_values > 0) {
    app.add_option("--row", args->row, "One row in this process (what the parent passes)")
        ->expected(row_values)
        ->group("");  // hidden
  }
}

std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return std::nullopt;
}

double RowNumber(const std::string& text, const char* what) {
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE ||
      !std::isfinite(value)) {
    std::fprintf(stderr, "%s: expected a number, got '%s'\n", what, text.c_str());
    std::exit(2);
  }
  return value;
}

std::uint64_t RowInteger(const std::string& text, const char* what) {
  char* end = nullptr;
  errno = 0;
  const unsigned long long value = std::strtoull(text.c_str(), &end, 10);
  if (text.empty() || text[0] == '-' || end != text.c_str() + text.size() || errno == ERANGE) {
    std::fprintf(stderr, "%s: expected a whole number, got '%s'\n", what, text.c_str());
    std::exit(2);
  }
  return value;
}

}  // namespace assemble::bench
