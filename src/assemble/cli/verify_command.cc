// `assemble verify`: an independent check of a plan file.
#include <cstdio>
#include <memory>

#include "assemble/cli/commands.h"
#include "assemble/plan/verify.h"

namespace assemble::cli {

Runner AddVerifyCommand(CLI::App& app) {
  struct Args {
    std::string plan;
    plan::VerifyOptions options;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "verify",
      "Check a plan (assemble-plan/1) independently, with FCL on its meshes: exit 0 when it holds, "
      "1 with every violation listed when it does not.");
  cmd->add_option("plan", args->plan, "plan.json")->required();
  cmd->add_option("--tolerance", args->options.penetration_tolerance_relative,
                  "Penetration allowed, fraction of the assembly diagonal (default 0.004)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--step", args->options.interpolation_step_relative,
                  "Interpolation step, fraction of the assembly diagonal (default 0.002)")
      ->check(CLI::Range(1e-6, 1.0));
  return [args]() {
    const plan::VerifyReport report = plan::VerifyPlan(args->plan, args->options);
    for (const plan::Violation& v : report.violations) {
      std::string where = v.step < 0 ? "plan" : "step " + std::to_string(v.step + 1);
      if (v.pose >= 0) where += ", pose " + std::to_string(v.pose);
      std::printf("violation  %s: %s\n", where.c_str(), v.what.c_str());
    }
    std::printf("%s  %zu steps, %zu interpolated poses checked, penetration tolerance %.4g %s: %zu "
                "violation%s\n",
                report.ok() ? "ok        " : "FAILED    ", report.steps, report.poses_checked,
                report.tolerance, report.units.c_str(), report.violations.size(),
                report.violations.size() == 1 ? "" : "s");
    return report.ok() ? kExitOk : kExitNoSolution;
  };
}

}  // namespace assemble::cli
