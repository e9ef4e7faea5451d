// `assemble`: the command-line front end. This is the only place that catches exceptions and
// chooses exit codes.
#include <cstdio>
#include <exception>
#include <map>
#include <string>

#include <CLI/CLI.hpp>

#include "assemble/cli/commands.h"
#include "assemble/cli/learn_handoff.h"
#include "assemble/common/error.h"
#include "assemble/common/log.h"

int main(int argc, char** argv) {
  using namespace assemble;
  cli::SetCommandLine(argc, argv);
  CLI::App app{"assemble: a robotic assembly planner (sequence, motion and contact levels)",
               "assemble"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "assemble 0.1.0");
  bool verbose = false, quiet = false;
  app.add_flag("-v,--verbose", verbose, "Print debug messages (mesh clean-up details, timings)");
  app.add_flag("-q,--quiet", quiet, "Print errors only");

  std::map<CLI::App*, cli::Runner> runners;
  const auto add = [&](cli::Runner runner) { runners[app.get_subcommands({}).back()] = runner; };
  add(cli::AddInspectCommand(app));
  add(cli::AddDisassembleCommand(app));
  add(cli::AddContactsCommand(app));
  add(cli::AddPlanCommand(app));
  add(cli::AddVerifyCommand(app));
  add(cli::AddDatasetCommand(app));
  add(cli::AddGenerateCommand(app));
#if ASSEMBLE_LEARN_IN_PROCESS
  add(cli::AddTrainCommand(app));
  add(cli::AddEvalCommand(app));
#else
  add(cli::AddLearnHandOffCommand(app, "train", cli::kTrainDescription));
  add(cli::AddLearnHandOffCommand(app, "eval", cli::kEvalDescription));
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? cli::kExitOk : cli::kExitBadInput;
  }
  log::SetLevel(verbose ? log::Level::kDebug : quiet ? log::Level::kError : log::Level::kWarn);
  try {
    for (const auto& [subcommand, runner] : runners) {
      if (subcommand->parsed()) return runner();
    }
    return cli::kExitBadInput;
  } catch (const InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return cli::kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "error: out of memory (is an input file too large?)\n");
    return cli::kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return cli::kExitInternal;
  }
}
