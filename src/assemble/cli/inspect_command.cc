#include <cstdio>
#include <memory>
#include <string>

#include "assemble/cli/commands.h"
#include "assemble/common/error.h"
#include "assemble/io/assembly_loader.h"
#include "assemble/io/atomic_file.h"
#include "assemble/io/inspect.h"
#include "assemble/cli/load_options.h"

namespace assemble::cli {

Runner AddInspectCommand(CLI::App& app) {
  struct Args {
    std::string assembly;
    std::string json_path;
    LoadArgs load;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "inspect", "Summarise an assembly: parts, mesh quality, volumes, contacts at the assembled "
                 "pose. Exit 0 when usable, 2 when not.");
  cmd->add_option("assembly", args->assembly,
                  "Folder of part meshes, assembly.json manifest or ASAP config.json")
      ->required();
  cmd->add_option("--json", args->json_path, "Also write the report as JSON to this file");
  AddLoadOptions(cmd, &args->load);
  return [args]() {
    const io::LoadedAssembly loaded = io::LoadAssembly(args->assembly, ToLoadOptions(args->load));
    const io::InspectReport report = io::Inspect(loaded);
    std::fputs(io::FormatInspectReport(report).c_str(), stdout);
    if (!args->json_path.empty()) io::WriteFileAtomically(args->json_path, io::InspectReportToJson(report));
    if (!report.usable()) {
      std::fprintf(stderr, "error: %s: %s\n", args->assembly.c_str(), report.problem.c_str());
      return kExitBadInput;
    }
    return kExitOk;
  };
}

}  // namespace assemble::cli
