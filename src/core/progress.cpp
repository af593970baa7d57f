#include "core/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace bendray {

std::atomic<bool>& interruptFlag() {
  static std::atomic<bool> flag{false};
  return flag;
}

Progress::Progress(std::string label, std::int64_t total, bool quiet)
    : label_(std::move(label)), total_(total), active_(!quiet && isatty(STDERR_FILENO)),
      start_(std::chrono::steady_clock::now()) {
  if (!active_) return;
  monitor_ = std::thread([this] {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_) {
      cv_.wait_for(lock, std::chrono::milliseconds(200));
      if (!stop_) draw(false);
    }
  });
}

Progress::~Progress() { finish(); }

void Progress::finish() {
  if (!active_) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stop_) return;
    stop_ = true;
  }
  cv_.notify_all();
  if (monitor_.joinable()) monitor_.join();
  draw(true);
  std::fputc('\n', stderr);
}

void Progress::draw(bool final) {
  const std::int64_t done = final ? total_ : done_.load(std::memory_order_relaxed);
  const double frac = total_ > 0 ? static_cast<double>(done) / static_cast<double>(total_) : 1.0;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const int width = 30;
  const int filled = static_cast<int>(frac * width);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(width, '.');
  std::string eta = "--";
  if (frac > 0.01 && !final) eta = fmt::format("{:.0f}s", elapsed * (1.0 - frac) / frac);
  std::fprintf(stderr, "\r%s [%s] %3.0f%%  %.1fs  ETA %s   ", label_.c_str(), bar.c_str(),
               frac * 100.0, elapsed, final ? "0s" : eta.c_str());
  std::fflush(stderr);
}

}  // namespace bendray
