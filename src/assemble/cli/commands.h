#pragma once

#include <functional>

#include <CLI/CLI.hpp>

/// The `assemble <verb>` subcommands. Each Add* registers its verb on the app and returns the
/// function that runs it after parsing; the function returns the process exit code.
namespace assemble::cli {

/// Exit codes (see docs/architecture.md): 0 done, 1 planning found no solution, 2 bad input or
/// usage, 3 internal error.
inline constexpr int kExitOk = 0;
inline constexpr int kExitNoSolution = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitInternal = 3;

using Runner = std::function<int()>;

Runner AddInspectCommand(CLI::App& app);
Runner AddDisassembleCommand(CLI::App& app);
Runner AddPlanCommand(CLI::App& app);
Runner AddVerifyCommand(CLI::App& app);
Runner AddContactsCommand(CLI::App& app);
Runner AddDatasetCommand(CLI::App& app);
Runner AddGenerateCommand(CLI::App& app);
Runner AddTrainCommand(CLI::App& app);
Runner AddEvalCommand(CLI::App& app);

}  // namespace assemble::cli
