// A progress bar with ETA on a terminal (stderr); silent when stderr is not a terminal or
// when quiet. Thread-safe: workers call advance(), a monitor thread draws.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

namespace bendray {

class Progress {
 public:
  Progress(std::string label, std::int64_t total, bool quiet);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void advance(std::int64_t n = 1) { done_.fetch_add(n, std::memory_order_relaxed); }
  void finish();
  bool active() const { return active_; }

 private:
  void draw(bool final);
  std::string label_;
  std::int64_t total_;
  std::atomic<std::int64_t> done_{0};
  bool active_;
  std::chrono::steady_clock::time_point start_;
  std::thread monitor_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
};

// Set by SIGINT/SIGTERM handlers (installed by the command line); long loops poll it.
std::atomic<bool>& interruptFlag();

}  // namespace bendray
