#include "viewer/frame_stats.h"

#include "analysis/compare.h"
#include "core/error.h"

#include <fmt/format.h>

#include <algorithm>

namespace bendray {

double percentile(std::vector<double> values, double p) {
  BENDRAY_CHECK(!values.empty() && p > 0 && p <= 100, "a percentile of some values");
  std::sort(values.begin(), values.end());
  return nearestRank(values, p);
}

FrameSummary summarizeFrames(const std::vector<double>& ms) {
  const Distribution d = distributionOf(ms);
  FrameSummary s;
  s.frames = static_cast<int>(d.count);
  s.p50 = d.p50;
  s.p99 = d.p99;
  s.max = d.max;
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
