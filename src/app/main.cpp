// bendray command line (docs/conventions.md "Command line"). Exit status: 0 success,
// 1 runtime failure, 2 bad input (docs/conventions.md "Exit statuses").
#include "app/commands.h"
#include "core/error.h"
#include "core/progress.h"

#include <CLI/CLI.hpp>

#include <csignal>
#include <cstdio>
#include <exception>

namespace {
void onSignal(int) { bendray::interruptFlag().store(true); }
}  // namespace

int main(int argc, char** argv) {
  using namespace bendray;
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);

  CLI::App app{"bendray: light in curved spacetime"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("bendray ") + BENDRAY_VERSION);
  registerCommands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }
  try {
    return runSelectedCommand(app);
  } catch (const InputError& e) {
    std::fprintf(stderr, "bendray: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const RuntimeError& e) {
    std::fprintf(stderr, "bendray: %s\n", e.what());
    return kExitRuntimeFailure;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bendray: unexpected failure: %s\n", e.what());
    return kExitRuntimeFailure;
  }
}
