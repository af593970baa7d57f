// Holding the frame rate (docs/viewer.md, "Holding the frame rate"): while the camera
// moves, the render resolution is a fraction of the window's, lowered when a frame takes
// longer than the target and raised again when frames take less than 70 % of it; once
// the camera stops, frames are rendered at the full resolution and jittered samples
// accumulate.
#pragma once

namespace bendray {

class ResolutionGovernor {
 public:
  explicit ResolutionGovernor(double targetMs, double minScale = 0.125)
      : targetMs_(targetMs), minScale_(minScale) {}

  // The scale (of the window's width and height) for the next frame after one that took
  // `frameMs` at the current scale while the camera moved (moving) or not.
  double next(double frameMs, bool moving);
  double scale() const { return scale_; }
  double targetMs() const { return targetMs_; }

 private:
  double targetMs_, minScale_;
  double scale_ = 1;
};

}  // namespace bendray
