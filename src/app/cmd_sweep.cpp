// bendray sweep SWEEP.toml -o DIR [--quiet] [--no-charts] [--threads N] [--rows a:b
// [--skip-complete]]
#include "analysis/pieces.h"
#include "analysis/sweep.h"
#include "app/commands.h"
#include "core/error.h"

#include <cstdio>

namespace bendray {

namespace {
struct SweepArgs {
  std::string sweep, output;
  std::string rows;
  int threads = -1;
  bool quiet = false, noCharts = false, skipComplete = false;
} args;

int run() {
  SweepSpec spec = loadSweep(args.sweep);
  if (args.threads >= 0) spec.threads = args.threads;
  SweepOptions options;
  options.quiet = args.quiet;
  options.charts = !args.noCharts;
  if (!args.rows.empty()) {
    const IndexRange r =
        parseIndexRange(args.rows, static_cast<int>(spec.configs.size()) - 1, "--rows");
    options.rowFirst = r.first;
    options.rowLast = r.last;
    options.skipComplete = args.skipComplete;
  } else if (args.skipComplete) {
    throw InputError("", 0, "--skip-complete", "keeps complete pieces: it needs --rows");
  }
  const SweepOutcome outcome = runSweep(spec, args.output, options);
  std::printf("%s\n", outcome.resultsCsv.string().c_str());
  return kExitSuccess;
}
}  // namespace

CommandSpec registerSweep(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "sweep", "Render a grid of settings, time and compare each with a reference");
  sub->add_option("sweep", args.sweep, "Sweep file (TOML)")->required();
  sub->add_option("-o,--output", args.output, "Output folder")->required();
  sub->add_flag("-q,--quiet", args.quiet, "No per-configuration lines");
  sub->add_flag("--no-charts", args.noCharts, "Skip the charts and report.html");
  sub->add_option("--threads", args.threads,
                  "Worker threads of the CPU renders (0: all cores; default: the file's threads)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option(
      "--rows", args.rows,
      "Render configurations a:b only (both included, from 0; the config column) as a piece for bendray merge");
  sub->add_flag("--skip-complete", args.skipComplete,
                "With --rows: keep the piece if it is complete already");
  return {sub, &run};
}

}  // namespace bendray
