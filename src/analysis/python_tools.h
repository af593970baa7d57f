// Running the plotting scripts of tools/ with Debian's Python (the python3 first on PATH
// may lack matplotlib, so /usr/bin/python3 unless BENDRAY_PYTHON names another
// interpreter; docs/analysis.md "Finding the tools").
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace bendray {

// The tools/ folder: $BENDRAY_TOOLS_DIR, else ../share/bendray beside the executable's
// folder (an installed bendray), else tools/ beside the executable or up to three folders
// above it (a build tree inside the source tree), else nullopt.
std::optional<std::filesystem::path> toolsDirectory();

// Runs `python script args...` and returns its exit status; -1 when the interpreter or
// the script is missing. Never throws for a failing script: charts are optional.
int runPythonTool(const std::string& script, const std::vector<std::string>& args,
                  std::string* why = nullptr);

}  // namespace bendray
