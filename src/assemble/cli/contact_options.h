#pragma once

#include <CLI/CLI.hpp>
#include <cctype>
#include <cstdint>
#include <string>

#include "assemble/contact/contact_planner.h"
#include "assemble/contact/gripper.h"
#include "assemble/contact/tools.h"

namespace assemble::cli {

/// The contact-level options the verbs that check contacts share (`plan`, `contacts`,
/// `disassemble --contacts`).
struct ContactArgs {
  double mu = 0.2;
  std::string gripper_path;
  std::string tools_path;
  bool no_suction = false;
  CLI::Option* mu_option = nullptr;       ///< set by AddContactOptions
  CLI::Option* gripper_option = nullptr;  ///< set by AddContactOptions
};

/// Adds --mu, --gripper, --tools and --no-suction. `prefix` starts their help ("With --contacts: "
/// for disassemble).
inline void AddContactOptions(CLI::App* cmd, ContactArgs* args, const std::string& prefix = "") {
  const auto help = [&prefix](std::string text) {
    if (prefix.empty()) text[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(text[0])));
    return prefix + text;
  };
  args->mu_option = cmd->add_option("--mu", args->mu,
                                    help("friction coefficient for grasps and pushes (default: "
                                         "the gripper file's, else 0.2)"))
                        ->check(CLI::NonNegativeNumber);
  args->gripper_option = cmd->add_option(
      "--gripper", args->gripper_path,
      help("gripper description (JSON; fields and defaults in docs/formats.md)"));
  CLI::Option* tools = cmd->add_option(
      "--tools", args->tools_path,
      help("the cell's tools (JSON, assemble-tools/1: a gripper and/or suction cups, docs/"
           "formats.md; default: a gripper and two cups, sized to the assembly)"));
  CLI::Option* no_suction = cmd->add_flag("--no-suction", args->no_suction,
                                          help("the cell has no suction cups, only the gripper"));
  tools->excludes(args->gripper_option);
  tools->excludes(no_suction);
}

/// The contact options the arguments give: the tool file, or the gripper file and the default
/// suction cup (none with --no-suction), with --mu on top of the gripper's when it was given.
inline contact::ContactOptions ToContactOptions(const ContactArgs& args, std::uint64_t seed) {
  contact::ContactOptions options;
  options.seed = seed;
  if (!args.tools_path.empty()) options = contact::LoadToolsFile(args.tools_path, options);
  if (!args.gripper_path.empty()) options.gripper = contact::LoadGripperFile(args.gripper_path);
  if (args.no_suction) options.suction.clear();
  if (args.mu_option != nullptr && args.mu_option->count() > 0) options.gripper.mu = args.mu;
  return options;
}

}  // namespace assemble::cli
