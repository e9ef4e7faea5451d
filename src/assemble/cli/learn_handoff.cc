#include "assemble/cli/learn_handoff.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

namespace assemble::cli {
namespace {
int g_argc = 0;
char** g_argv = nullptr;
}  // namespace

void SetCommandLine(int argc, char** argv) {
  g_argc = argc;
  g_argv = argv;
}

int RunInLearnBinary() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path learn =
      (ec ? std::filesystem::path(g_argc > 0 ? g_argv[0] : "assemble") : self).parent_path() /
      "assemble-learn";
  std::vector<char*> argv(g_argv, g_argv + g_argc);
  argv.push_back(nullptr);
  std::fflush(stdout);
  ::execv(learn.c_str(), argv.data());
  std::fprintf(stderr,
               "error: %s: cannot run the learned-sequencer binary (%s); it is built beside "
               "assemble as the target assemble-learn (CMake option ASSEMBLE_BUILD_LEARN, on by "
               "default)\n",
               learn.c_str(), std::strerror(errno));
  return kExitBadInput;
}

Runner AddLearnHandOffCommand(CLI::App& app, const std::string& name,
                              const std::string& description) {
  CLI::App* cmd = app.add_subcommand(name, description);
  cmd->set_help_flag();  // --help too goes to assemble-learn, which knows the options
  cmd->allow_extras();
  cmd->prefix_command();
  return [] { return RunInLearnBinary(); };
}

}  // namespace assemble::cli
