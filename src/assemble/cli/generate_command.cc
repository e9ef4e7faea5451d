#include <unistd.h>

#include <cstdio>
#include <memory>
#include <string>

#include "assemble/cli/commands.h"
#include "assemble/common/error.h"
#include "assemble/common/interrupt.h"
#include "assemble/generate/generator.h"

namespace assemble::cli {

Runner AddGenerateCommand(CLI::App& app) {
  struct Args {
    std::string family = "mix";
    long long count = 0;
    std::uint64_t seed = 1;
    std::string out;
    bool no_progress = false;
    int max_parts = generate::kMaxBlueprintParts;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "generate",
      "Write procedural CAD blueprints (one mesh per part in assembled pose + blueprint.json) into "
      "DIR/<id>/; blueprints already there are kept.");
  cmd->add_option("--family", args->family,
                  "plates, shaft, bracket, box, slide, gears, mix, or all (cycles through them); "
                  "default mix");
  cmd->add_option("--count", args->count, "Number of blueprints (k = 0 .. count-1)")->required();
  cmd->add_option("--seed", args->seed,
                  "Seed: blueprint k depends only on (seed, family, k); default 1");
  cmd->add_option("-o,--out", args->out, "Output folder")->required();
  cmd->add_option("--max-parts", args->max_parts,
                  "Part budget: each blueprint draws its own from 2 to this (2-20; a mix has at "
                  "least 7 parts; default 20)");
  cmd->add_flag("--no-progress", args->no_progress, "No progress bar");
  return [args]() {
    InstallInterruptHandler();
    generate::CorpusOptions options;
    options.family = args->family;
    options.count = args->count;
    options.seed = args->seed;
    options.out = args->out;
    options.show_progress = !args->no_progress;
    options.generate.max_parts = args->max_parts;
    const generate::CorpusResult r = generate::GenerateCorpus(options);
    std::printf("seed       %llu\n", static_cast<unsigned long long>(args->seed));
    std::printf("blueprints %zu written (%zu parts), %zu already there, in %.1f s -> %s\n",
                r.written, r.parts, r.skipped, r.seconds, args->out.c_str());
    if (r.interrupted) {
      std::printf("interrupted: the blueprints written are complete; run again to finish\n");
      return kExitBadInput;
    }
    return kExitOk;
  };
}

}  // namespace assemble::cli
