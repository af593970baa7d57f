#include "geodesic/camera.h"

namespace bendray {

Camera::Camera(const CameraSettings& s, int width, int height, const Spacetime& st)
    : st_(st), width_(width), height_(height) {
  tetrad_ = observerTetrad(st, s.position, s.lookAt - s.position, s.up, s.observer);
  tanHalf_ = std::tan(0.5 * s.fov * kPi / 180.0);
  aspect_ = static_cast<double>(width) / height;
  pixelAngle_ = 2.0 * std::atan(tanHalf_ / height);
}

dvec3 Camera::localDirection(double px, double py) const {
  const double u = 2.0 * px / width_ - 1.0;
  const double v = 1.0 - 2.0 * py / height_;
  return glm::normalize(dvec3(u * tanHalf_ * aspect_, v * tanHalf_, 1.0));
}

GeodesicState Camera::ray(double px, double py) const {
  return backwardRayState(st_, tetrad_, localDirection(px, py));
}

GeodesicState rayFromPoint(const Spacetime& st, const dvec3& position, const dvec3& direction) {
  // Any up vector not parallel to the direction: the frame's forward is what matters.
  const dvec3 d = glm::normalize(direction);
  const dvec3 up = std::abs(d.y) < 0.9 ? dvec3(0, 1, 0) : dvec3(1, 0, 0);
  const Tetrad t = observerTetrad(st, position, d, up);
  return backwardRayState(st, t, dvec3(0, 0, 1));
}

}  // namespace bendray
