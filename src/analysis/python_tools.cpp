#include "analysis/python_tools.h"

#include <sys/wait.h>
#include <unistd.h>
#include <cstdlib>

namespace bendray {

std::optional<std::filesystem::path> toolsDirectory() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("BENDRAY_TOOLS_DIR"); env && *env) return fs::path(env);
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (error) return std::nullopt;
  // An installed bendray (cmake --install): PREFIX/bin/bendray, PREFIX/share/bendray/.
  const fs::path installed = exe.parent_path().parent_path() / "share" / "bendray";
  if (fs::exists(installed / "plot_sweep.py", error)) return installed;
  fs::path dir = exe.parent_path();
  for (int up = 0; up <= 3 && !dir.empty(); ++up) {
    if (fs::exists(dir / "tools" / "plot_sweep.py", error)) return dir / "tools";
    dir = dir.parent_path();
  }
  return std::nullopt;
}

int runPythonTool(const std::string& script, const std::vector<std::string>& args,
                  std::string* why) {
  const char* env = std::getenv("BENDRAY_PYTHON");
  const std::string python = env && *env ? env : "/usr/bin/python3";
  const auto tools = toolsDirectory();
  if (!tools || !std::filesystem::exists(*tools / script)) {
    if (why) *why = "tools/" + script + " not found (set BENDRAY_TOOLS_DIR)";
    return -1;
  }
  if (access(python.c_str(), X_OK) != 0) {
    if (why) *why = python + " not found";
    return -1;
  }
  std::vector<std::string> argv = {python, (*tools / script).string()};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargs;
  for (std::string& a : argv) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    if (why) *why = "cannot start " + python;
    return -1;
  }
  if (pid == 0) {
    execv(python.c_str(), cargs.data());
    _exit(127);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code != 0 && why)
    *why = python + " " + script + " exited with status " + std::to_string(code);
  return code;
}

}  // namespace bendray
