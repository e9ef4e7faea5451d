#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

/// Helpers shared by the table-printing benchmarks.
namespace assemble::bench {

/// "CPU model, N usable CPUs (TBB concurrency k)": the machine line of every table.
std::string MachineLine();

std::string CpuModel();
int UsableCpus();
/// Current resident set size (from /proc/self/statm), MB.
double ResidentMb();
/// Peak resident set size of this process (ru_maxrss), MB.
double PeakRssMb();
/// "source/assembly" from a folder's last two components.
std::string Label(const std::filesystem::path& folder);
/// Re-runs this executable with `args` in a child process (so its peak memory is its own) and
/// waits. Prints a table row saying so when the child cannot start or crashes. Returns the
/// child's exit status (3 when it crashed).
int RunSelfInChild(const std::vector<std::string>& args, const std::string& label);

/// The command line the per-assembly table benchmarks share (parsed by CLI11): `--time-limit S`,
/// the assembly folders, and the hidden `--row VALUES...` with which the parent process runs one
/// row in a child (RunSelfInChild).
struct TableArgs {
  double time_limit = 120;  ///< seconds, for the sequence level
  std::vector<std::filesystem::path> folders;
  std::vector<std::string> row;  ///< non-empty: measure this one row in this process
};
/// A CLI11 check: a number above zero ("--time-limit: expected a number above zero, got 'soon'").
CLI::Validator Positive();
/// Adds those options to `app`; `--row` takes exactly `row_values` values (0: no --row).
void AddTableArgs(CLI::App& app, TableArgs* args, int row_values);
/// Parses the command line. nullopt: go on; else the exit code to return at once (0 after
/// --help, 2 for a bad command line, with CLI11's message on stderr).
std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv);
/// One value of the hidden `--row` / `--assembly` lists as a finite number; a value typed by hand
/// that is not one ends the process with exit 2 and a one-line message naming `what`.
double RowNumber(const std::string& text, const char* what);
/// The same for a whole number of 0 or more (seeds and counts: every 64-bit value exact).
std::uint64_t RowInteger(const std::string& text, const char* what);

}  // namespace assemble::bench
