// Camera paths (docs/scale.md "Camera paths"): a TOML file of [[keyframes]], each with
// `time` (seconds), `position`, `look_at`, and optional `up` and `fov`, plus top-level
// `fps` (frames per second, default 30) and `interpolation` ("catmull-rom", the default,
// or "linear"). Frame k is the camera at time t0 + k / fps, for every such time up to the
// last keyframe's. Read from a file by app/camera_path_file.h.
#pragma once

#include "scene/scene.h"

#include <filesystem>
#include <string>
#include <vector>

namespace bendray {

struct CameraKeyframe {
  double time = 0;
  dvec3 position{0, 0, 0};
  dvec3 lookAt{0, 0, 0};
  dvec3 up{0, 1, 0};
  double fov = 40;
};

enum class PathInterpolation { CatmullRom, Linear };

struct CameraPath {
  std::filesystem::path file;
  std::string text;  // the file's bytes (part of a frame's scene hash)
  double fps = 30;
  PathInterpolation interpolation = PathInterpolation::CatmullRom;
  std::vector<CameraKeyframe> keyframes;  // times strictly increasing

  int frameCount() const;
  double frameTime(int frame) const;
  // The camera at `time` (clamped to the path's span). Position and look_at: a cubic
  // Hermite spline through the keyframes with Catmull-Rom tangents for uneven times,
  // m_k = (p_{k+1} - p_{k-1}) / (t_{k+1} - t_{k-1}) (one-sided at the ends), or straight
  // lines; up: linear, normalised; fov: linear.
  CameraSettings at(double time) const;
};

}  // namespace bendray
