// Helpers of the analysis tests: temporary folders and running the bendray executable.
#pragma once

#include "analysis/sweep.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace bendray::testing {

// A fresh folder under the system temporary directory, removed at scope exit.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    static std::atomic<int> counter{0};
    path_ = std::filesystem::temp_directory_path() /
            ("bendray-analysis-" + tag + "-" + std::to_string(getpid()) + "-" +
             std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

inline std::string quoted(const std::string& s) { return "'" + s + "'"; }

// Runs a shell command line; returns its exit status (-1 when it did not exit).
inline int runCommand(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// bendray ARGS with stdout and stderr to `log`; returns the exit status.
inline int runBendray(const std::string& args, const std::filesystem::path& log) {
  return runCommand(quoted(BENDRAY_BINARY) + " " + args + " > " + quoted(log.string()) + " 2>&1");
}

inline std::string readText(const std::filesystem::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline void writeText(const std::filesystem::path& file, const std::string& text) {
  std::ofstream(file) << text;
}

// A Schwarzschild hole (mass 1) before a checkered sky, no objects: every ray escapes
// or is captured, so escape errors measure the integration alone.
inline std::string schwarzschildScene(int width, int height) {
  return "[render]\nwidth = " + std::to_string(width) + "\nheight = " + std::to_string(height) +
         "\n[camera]\nposition = [0, 2, -30]\nlook_at = [0, 0, 0]\nup = [0, 1, 0]\nfov = 40\n"
         "[spacetime]\nmodel = \"schwarzschild\"\n[[spacetime.masses]]\nposition = [0, 0, 0]\nmass = 1\n"
         "[integrator]\nmethod = \"dopri5\"\ntolerance = 1e-9\nmax_steps = 20000\n"
         "[background]\ntype = \"checker\"\ncolor = [0.05, 0.05, 0.08]\ncolor2 = [0.6, 0.6, 0.7]\nsize = 10\n";
}

// runSweep into `out` without progress lines or charts (the tests read the rows and
// results.csv).
inline SweepOutcome quietSweep(const SweepSpec& spec, const std::filesystem::path& out) {
  SweepOptions options;
  options.quiet = true;
  options.charts = false;
  return runSweep(spec, out, options);
}

}  // namespace bendray::testing
