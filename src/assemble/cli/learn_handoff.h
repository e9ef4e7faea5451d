#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "assemble/cli/commands.h"

/// The learned sequencer (PAST) links libtorch, whose loading and static initialisers cost about
/// 0.8 s of every process start on this machine (`assemble --version`: 1.09 s with it, 0.11 s
/// without). So `assemble` itself carries no torch: `train`, `eval` and `plan --sequencer
/// past|past-verified` run in the sibling binary `assemble-learn` (every verb, torch included),
/// which `assemble` executes in its own place with the same arguments.
namespace assemble::cli {

/// Keeps the command line for RunInLearnBinary (call first thing in main).
void SetCommandLine(int argc, char** argv);

/// Replaces this process with `assemble-learn` (beside this executable) on the same arguments.
/// Returns only when that fails: prints one error line and returns kExitBadInput.
int RunInLearnBinary();

/// Registers `name` with `description` as a verb that RunInLearnBinary runs: every argument,
/// --help included, goes to assemble-learn.
Runner AddLearnHandOffCommand(CLI::App& app, const std::string& name,
                              const std::string& description);

}  // namespace assemble::cli
