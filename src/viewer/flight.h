// The viewer's camera (docs/viewer.md, "Flying"): free flight (W/S forward and back, A/D
// sideways, Q/E down and up, the mouse turns) at a speed proportional to the distance to
// the nearest mass (so a hole is approached as fast from far away as near it) times
// 1.25^wheel, or an orbit around one mass (the mouse or A/D/Q/E turn around it, W/S move
// in and out).
#pragma once

#include "scene/scene.h"

#include <vector>

namespace bendray {

struct FlightInput {
  bool forward = false, back = false, left = false, right = false, up = false, down = false;
  double turnX = 0, turnY = 0;  // mouse motion in pixels (right, down)
  double dt = 0;                // seconds since the last update
};

class Flight {
 public:
  // The free camera at `start`; `masses` are the scene's (their positions and masses).
  Flight(const CameraSettings& start, std::vector<MassSpec> masses);

  // Moves the camera; true when it changed.
  bool update(const FlightInput& in);
  // Wheel clicks: the speed is multiplied by 1.25 per click.
  void scroll(double clicks);
  // Orbit around mass `index` at the current distance, or free flight for -1.
  void orbit(int index);
  int orbiting() const { return orbit_; }
  void setCamera(const CameraSettings& c);

  CameraSettings camera() const;
  // Scene units per second of forward motion now.
  double speed() const;
  // Distance from the camera to the nearest mass's centre (to the start's look_at without
  // masses).
  double nearestDistance() const;

  static constexpr double kRadiansPerPixel = 0.003;

 private:
  dvec3 forward() const;
  std::vector<MassSpec> masses_;
  dvec3 position_, worldUp_;
  double yaw_ = 0, pitch_ = 0;  // radians: yaw about worldUp_, pitch above its plane
  double fov_;
  double speedClicks_ = 0;
  double freeScale_;  // distance scale without masses
  dvec3 lookAtStart_;
  int orbit_ = -1;
  dvec3 e1_, e2_;  // the plane perpendicular to worldUp_: yaw 0 looks along e1_
};

}  // namespace bendray
