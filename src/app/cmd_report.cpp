// bendray report DIR: DIR/report.html for a sweep or profile folder.
#include "analysis/report.h"
#include "app/commands.h"
#include "core/error.h"

#include <cstdio>

namespace bendray {

namespace {
struct ReportArgs {
  std::string dir;
} args;

int run() {
  std::printf("%s\n", writeReport(args.dir).string().c_str());
  return kExitSuccess;
}
}  // namespace

CommandSpec registerReport(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "report", "Write a self-contained report.html for a sweep or profile folder");
  sub->add_option("dir", args.dir, "Folder written by bendray sweep or bendray profile")
      ->required()
      ->check(CLI::ExistingDirectory);
  return {sub, &run};
}

}  // namespace bendray
