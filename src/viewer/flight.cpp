#include "viewer/flight.h"

#include "core/math.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace bendray {

namespace {
constexpr double kPitchLimit = 1.55;  // radians, short of straight up or down
}

Flight::Flight(const CameraSettings& start, std::vector<MassSpec> masses)
    : masses_(std::move(masses)), fov_(start.fov) {
  worldUp_ = glm::normalize(start.up);
  // e1_, e2_: a right-handed basis of the plane perpendicular to up.
  const dvec3 helper = std::abs(worldUp_.x) < 0.9 ? dvec3(1, 0, 0) : dvec3(0, 0, 1);
  e1_ = glm::normalize(glm::cross(helper, worldUp_));
  e2_ = glm::cross(worldUp_, e1_);
  lookAtStart_ = start.lookAt;
  freeScale_ = std::max(glm::length(start.lookAt - start.position), 1e-3);
  setCamera(start);
}

void Flight::setCamera(const CameraSettings& c) {
  position_ = c.position;
  fov_ = c.fov;
  const dvec3 d = glm::normalize(c.lookAt - c.position);
  pitch_ = std::asin(std::clamp(glm::dot(d, worldUp_), -1.0, 1.0));
  yaw_ = std::atan2(glm::dot(d, e2_), glm::dot(d, e1_));
  pitch_ = std::clamp(pitch_, -kPitchLimit, kPitchLimit);
}

dvec3 Flight::forward() const {
  return std::cos(pitch_) * (std::cos(yaw_) * e1_ + std::sin(yaw_) * e2_) +
         std::sin(pitch_) * worldUp_;
}

double Flight::nearestDistance() const {
  if (masses_.empty()) return freeScale_;
  double best = std::numeric_limits<double>::infinity();
  for (const MassSpec& m : masses_) best = std::min(best, glm::length(position_ - m.position));
  return best;
}

double Flight::speed() const {
  // Half the distance to the nearest mass per second (not under one Schwarzschild radius
  // of the heaviest nearby mass, so the camera still moves beside a horizon).
  double floor = 1e-3;
  for (const MassSpec& m : masses_) floor = std::max(floor, 2.0 * std::abs(m.mass));
  return 0.5 * std::max(nearestDistance(), floor) * std::pow(1.25, speedClicks_);
}

void Flight::scroll(double clicks) {
  speedClicks_ = std::clamp(speedClicks_ + clicks, -30.0, 30.0);
}

void Flight::orbit(int index) {
  orbit_ = index >= 0 && index < static_cast<int>(masses_.size()) ? index : -1;
  if (orbit_ >= 0) {
    // Face the mass.
    CameraSettings c = camera();
    c.lookAt = masses_[static_cast<std::size_t>(orbit_)].position;
    if (glm::length(c.lookAt - c.position) > 0) setCamera(c);
  }
}

bool Flight::update(const FlightInput& in) {
  const double move = speed() * in.dt;
  const auto axis = [](bool plus, bool minus) { return (plus ? 1.0 : 0.0) - (minus ? 1.0 : 0.0); };
  const double f = axis(in.forward, in.back), s = axis(in.right, in.left), u = axis(in.up, in.down);
  if (f == 0 && s == 0 && u == 0 && in.turnX == 0 && in.turnY == 0) return false;
  if (orbit_ < 0) {
    yaw_ -= in.turnX * kRadiansPerPixel;
    pitch_ = std::clamp(pitch_ - in.turnY * kRadiansPerPixel, -kPitchLimit, kPitchLimit);
    const dvec3 fw = forward();
    const dvec3 right = glm::normalize(glm::cross(fw, worldUp_));
    position_ += move * (f * fw + s * right + u * worldUp_);
    return true;
  }
  // Orbit: spherical coordinates about the mass; the camera keeps looking at it.
  const dvec3 c = masses_[static_cast<std::size_t>(orbit_)].position;
  dvec3 r = position_ - c;
  double radius = glm::length(r);
  double azimuth = std::atan2(glm::dot(r, e2_), glm::dot(r, e1_));
  double elevation = std::asin(std::clamp(glm::dot(r, worldUp_) / radius, -1.0, 1.0));
  const double angular = move / std::max(radius, 1e-9);
  azimuth += s * angular - in.turnX * kRadiansPerPixel;
  elevation =
      std::clamp(elevation + u * angular + in.turnY * kRadiansPerPixel, -kPitchLimit, kPitchLimit);
  radius = std::max(radius - f * move, 1e-6);
  r = radius * (std::cos(elevation) * (std::cos(azimuth) * e1_ + std::sin(azimuth) * e2_) +
                std::sin(elevation) * worldUp_);
  position_ = c + r;
  const dvec3 d = -r / radius;
  pitch_ = std::asin(std::clamp(glm::dot(d, worldUp_), -1.0, 1.0));
  yaw_ = std::atan2(glm::dot(d, e2_), glm::dot(d, e1_));
  return true;
}

CameraSettings Flight::camera() const {
  CameraSettings c;
  c.position = position_;
  c.lookAt = orbit_ >= 0 ? masses_[static_cast<std::size_t>(orbit_)].position
                         : position_ + forward() * std::max(nearestDistance(), 1e-3);
  c.up = worldUp_;
  c.fov = fov_;
  return c;
}

}  // namespace bendray
