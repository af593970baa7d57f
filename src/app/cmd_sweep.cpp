// bendray sweep SWEEP.toml -o DIR [--quiet] [--no-charts]
#include "analysis/sweep.h"
#include "app/commands.h"
#include "core/error.h"

#include <cstdio>

namespace bendray {

namespace {
struct SweepArgs {
  std::string sweep, output;
  bool quiet = false, noCharts = false;
} args;

int run() {
  const SweepSpec spec = loadSweep(args.sweep);
  SweepOptions options;
  options.quiet = args.quiet;
  options.charts = !args.noCharts;
  const SweepOutcome outcome = runSweep(spec, args.output, options);
  std::printf("%s\n", outcome.resultsCsv.string().c_str());
  return kExitSuccess;
}
}  // namespace

CommandSpec registerSweep(CLI::App& app) {
  CLI::App* sub = app.add_subcommand("sweep", "Render a grid of settings, time and compare each with a reference");
  sub->add_option("sweep", args.sweep, "Sweep file (TOML)")->required();
  sub->add_option("-o,--output", args.output, "Output folder")->required();
  sub->add_flag("-q,--quiet", args.quiet, "No per-configuration lines");
  sub->add_flag("--no-charts", args.noCharts, "Skip the charts and report.html");
  return {sub, &run};
}

}  // namespace bendray
