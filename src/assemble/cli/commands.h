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
Runner AddTrainCommand(CLI::App& app);  ///< in assemble-learn only (learn_handoff.h)
Runner AddEvalCommand(CLI::App& app);   ///< in assemble-learn only

/// The descriptions of the learned-sequencer verbs (shared by both binaries).
inline constexpr const char* kTrainDescription =
    "Train PAST on a dataset (assemble dataset's output folder): OUTDIR/model.pt, "
    "checkpoint.pt (resume by rerunning), metrics.csv, metrics.json, report.html.";
inline constexpr const char* kEvalDescription =
    "Evaluate PAST models on a dataset split: 1-Acc, Seq-Acc, CT (the paper's Table I) and "
    "accuracy and pose error against the number of parts.";

}  // namespace assemble::cli
