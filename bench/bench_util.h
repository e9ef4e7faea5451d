#pragma once

#include <filesystem>
#include <string>
#include <vector>

/// Helpers shared by the table-printing benchmarks (bench_load, bench_disassembly).
namespace assemble::bench {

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

}  // namespace assemble::bench
