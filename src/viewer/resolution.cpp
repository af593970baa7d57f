#include "viewer/resolution.h"

#include <algorithm>
#include <cmath>

namespace bendray {

double ResolutionGovernor::next(double frameMs, bool moving) {
  if (!moving || !(targetMs_ > 0)) {
    scale_ = 1;
    return scale_;
  }
  // A frame's time goes with its pixels, the square of the scale.
  if (frameMs > targetMs_) scale_ *= std::max(std::sqrt(targetMs_ / frameMs), 0.5);
  else if (frameMs < 0.7 * targetMs_)
    scale_ *= std::min(std::sqrt(0.85 * targetMs_ / std::max(frameMs, 1e-3)), 1.25);
  scale_ = std::clamp(scale_, minScale_, 1.0);
  return scale_;
}

}  // namespace bendray
