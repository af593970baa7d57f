#include "app/commands.h"

#include "core/error.h"

#include <fmt/format.h>

#include <cmath>
#include <sstream>

namespace bendray {

namespace {
std::vector<CommandSpec>& commands() {
  static std::vector<CommandSpec> list;
  return list;
}
}  // namespace

void registerCommands(CLI::App& app) {
  commands().push_back(registerRender(app));
  commands().push_back(registerTrace(app));
  commands().push_back(registerInfo(app));
  commands().push_back(registerCompare(app));
  commands().push_back(registerProfile(app));
  commands().push_back(registerSweep(app));
  commands().push_back(registerReport(app));
  commands().push_back(registerMerge(app));
  commands().push_back(registerSlurm(app));
  commands().push_back(registerView(app));
}

int runSelectedCommand(CLI::App&) {
  for (const CommandSpec& c : commands())
    if (c.sub->parsed()) return c.run();
  throw InputError("", 0, "", "no command given (try --help)");
}

std::vector<double> parseNumberList(const std::string& text, std::size_t count,
                                    const std::string& option) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      const double v = std::stod(item, &used);
      if (used != item.size() || !std::isfinite(v)) throw std::invalid_argument(item);
      out.push_back(v);
    } catch (const std::exception&) {
      throw InputError("", 0, option,
                       fmt::format("expected {} comma-separated numbers, found '{}'", count, text));
    }
  }
  if (out.size() != count)
    throw InputError("", 0, option,
                     fmt::format("expected {} comma-separated numbers, found '{}'", count, text));
  return out;
}

}  // namespace bendray
