// Frame times of a run of the viewer's loop: median, 99th percentile and maximum
// (nearest rank: the smallest time that at least p % of the frames do not exceed).
#pragma once

#include <string>
#include <vector>

namespace bendray {

struct FrameSummary {
  int frames = 0;
  double p50 = 0, p99 = 0, max = 0;  // milliseconds
};

// Nearest-rank percentile p in (0, 100] of `values` (not empty).
double percentile(std::vector<double> values, double p);
FrameSummary summarizeFrames(const std::vector<double>& ms);

// The headless line (docs/viewer.md): "view: N frames at WxH: p50 A ms, p99 B ms, max C ms"
// and the GPU time's median.
std::string frameSummaryLine(const FrameSummary& frames, int width, int height, double gpuP50);

}  // namespace bendray
