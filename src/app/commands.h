// The subcommands of the bendray command line, one file each.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace bendray {

// Adds every subcommand's options to the app.
void registerCommands(CLI::App& app);
// Runs the subcommand the user chose; returns the exit status (errors are thrown).
int runSelectedCommand(CLI::App& app);

// Per-command registration and run functions.
struct CommandSpec {
  CLI::App* sub = nullptr;
  int (*run)() = nullptr;
};
CommandSpec registerRender(CLI::App& app);
CommandSpec registerTrace(CLI::App& app);
CommandSpec registerInfo(CLI::App& app);
CommandSpec registerCompare(CLI::App& app);
CommandSpec registerProfile(CLI::App& app);
CommandSpec registerSweep(CLI::App& app);
CommandSpec registerReport(CLI::App& app);
CommandSpec registerMerge(CLI::App& app);
CommandSpec registerSlurm(CLI::App& app);
CommandSpec registerView(CLI::App& app);

// Parses "A,B" or "A,B,C,..." numbers for --pixel and --ray; throws InputError naming
// the option.
std::vector<double> parseNumberList(const std::string& text, std::size_t count,
                                    const std::string& option);

}  // namespace bendray
