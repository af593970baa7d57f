#include "viewer/frame_stats.h"

#include "core/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace bendray {

double percentile(std::vector<double> values, double p) {
  BENDRAY_CHECK(!values.empty() && p > 0 && p <= 100, "a percentile of some values");
  std::sort(values.begin(), values.end());
  const auto rank =
      static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(values.size())));
  return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
}

FrameSummary summarizeFrames(const std::vector<double>& ms) {
  FrameSummary s;
  s.frames = static_cast<int>(ms.size());
  if (ms.empty()) return s;
  s.p50 = percentile(ms, 50);
  s.p99 = percentile(ms, 99);
  s.max = *std::max_element(ms.begin(), ms.end());
  return s;
}

std::string frameSummaryLine(const FrameSummary& frames, int width, int height, double gpuP50) {
  return fmt::format(
      "view: {} frames at {}x{}: p50 {:.3f} ms, p99 {:.3f} ms, max {:.3f} ms ({:.1f} fps at p50; GPU "
      "p50 {:.3f} ms)",
      frames.frames, width, height, frames.p50, frames.p99, frames.max,
      frames.p50 > 0 ? 1000.0 / frames.p50 : 0.0, gpuP50);
}

}  // namespace bendray
