// An X server for the viewer's tests: a process started in the background with its log,
// an Xvfb display, and screenshots of a window read from xwd's dump.
#pragma once

#include "common/process.h"

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace viewer_test {

// Commands and their output (tests/common/process.h).
using bendray::testing::runBendray;
using bendray::testing::RunResult;
using bendray::testing::shell;

// A process started with /bin/sh -c, stdout and stderr to `log`.
class Background {
 public:
  Background(const std::string& command, const std::filesystem::path& log);
  ~Background();
  pid_t pid() const { return pid_; }
  // The exit status once the process ends within `timeout` (-1: still running, killed; -2:
  // ended by a signal).
  int wait(std::chrono::milliseconds timeout);
  bool running();
  // SIGTERM, then SIGKILL after five seconds.
  void terminate();
  std::string log() const;

 private:
  pid_t pid_ = -1;
  int status_ = -1;
  bool done_ = false;
  std::filesystem::path log_;
};

// An Xvfb server on a free display; `ok()` false (with the log in `error()`) when it
// could not start.
class Xvfb {
 public:
  explicit Xvfb(const std::filesystem::path& dir);
  ~Xvfb();
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }
  const std::string& display() const { return display_; }  // ":N"
  bool running() const { return server_ && server_->running(); }
  std::string log() const { return server_ ? server_->log() : ""; }

 private:
  std::string display_, error_;
  bool ok_ = false;
  std::unique_ptr<Background> server_;
};

struct Screenshot {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;                            // width x height x 3
  double meanAbsDifference(const Screenshot& other) const;  // per channel, 0-255
  // Fraction of pixels whose largest channel difference is more than `tolerance`.
  double fractionDifferent(const Screenshot& other, int tolerance) const;
  bool blank() const;  // every pixel the same
};
// The window `id` on `display` as xwd dumps it; throws std::runtime_error with the reason.
Screenshot screenshot(const std::string& display, const std::string& id);

}  // namespace viewer_test
