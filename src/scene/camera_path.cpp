#include "scene/camera_path.h"

#include <algorithm>
#include <cmath>

namespace bendray {

namespace {

// Cubic Hermite basis on [0, 1] with end tangents scaled by the interval length h.
dvec3 hermite(const dvec3& p0, const dvec3& m0, const dvec3& p1, const dvec3& m1, double h,
              double s) {
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * h * m0 + (-2 * s3 + 3 * s2) * p1 +
         (s3 - s2) * h * m1;
}

// Catmull-Rom tangent (a time derivative) at keyframe k of the values `get` picks.
template <class Get>
dvec3 tangent(const std::vector<CameraKeyframe>& keys, std::size_t k, Get get) {
  const std::size_t a = k == 0 ? 0 : k - 1, b = std::min(k + 1, keys.size() - 1);
  return (get(keys[b]) - get(keys[a])) / (keys[b].time - keys[a].time);
}

}  // namespace

int CameraPath::frameCount() const {
  const double span = keyframes.back().time - keyframes.front().time;
  return static_cast<int>(std::floor(span * fps + 1e-9)) + 1;
}

double CameraPath::frameTime(int frame) const { return keyframes.front().time + frame / fps; }

CameraSettings CameraPath::at(double time) const {
  CameraSettings c;
  if (keyframes.size() == 1 || time <= keyframes.front().time) {
    const CameraKeyframe& k = time <= keyframes.front().time ? keyframes.front() : keyframes.back();
    c.position = k.position, c.lookAt = k.lookAt, c.up = k.up, c.fov = k.fov;
    return c;
  }
  if (time >= keyframes.back().time) {
    const CameraKeyframe& k = keyframes.back();
    c.position = k.position, c.lookAt = k.lookAt, c.up = k.up, c.fov = k.fov;
    return c;
  }
  std::size_t i = 0;
  while (keyframes[i + 1].time <= time) ++i;
  const CameraKeyframe& a = keyframes[i];
  const CameraKeyframe& b = keyframes[i + 1];
  const double h = b.time - a.time, s = (time - a.time) / h;
  if (interpolation == PathInterpolation::CatmullRom) {
    const auto pos = [](const CameraKeyframe& k) { return k.position; };
    const auto look = [](const CameraKeyframe& k) { return k.lookAt; };
    c.position = hermite(a.position, tangent(keyframes, i, pos), b.position,
                         tangent(keyframes, i + 1, pos), h, s);
    c.lookAt = hermite(a.lookAt, tangent(keyframes, i, look), b.lookAt,
                       tangent(keyframes, i + 1, look), h, s);
  } else {
    c.position = a.position + s * (b.position - a.position);
    c.lookAt = a.lookAt + s * (b.lookAt - a.lookAt);
  }
  const dvec3 up = a.up + s * (b.up - a.up);
  c.up = glm::length(up) > 0 ? glm::normalize(up) : a.up;
  c.fov = a.fov + s * (b.fov - a.fov);
  return c;
}

}  // namespace bendray
