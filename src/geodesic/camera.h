// The pinhole camera of docs/conventions.md "Camera", carried by the observer of
// CameraSettings::observer (static by default; docs/conventions.md "Moving observers"),
// boosted by its velocity. Pixel coordinates are continuous: pixel (i, j) covers
// [i, i+1) x [j, j+1), its centre is (i + 0.5, j + 0.5), j counts rows from the top.
#pragma once

#include "scene/scene.h"
#include "spacetime/observer.h"

namespace bendray {

class Camera {
 public:
  // Throws RuntimeError when the camera sits inside a horizon or its observer cannot exist.
  Camera(const CameraSettings& settings, int width, int height, const Spacetime& st);

  // Unit local direction (right, up, forward components in the observer's frame).
  dvec3 localDirection(double px, double py) const;
  // The backward-traced state of the ray through (px, py).
  GeodesicState ray(double px, double py) const;
  // Angular size of one pixel at the image centre, radians.
  double pixelAngle() const { return pixelAngle_; }
  const Tetrad& tetrad() const { return tetrad_; }

 private:
  const Spacetime& st_;
  Tetrad tetrad_;
  int width_, height_;
  double tanHalf_, aspect_, pixelAngle_;
};

// The backward-traced state leaving `position` along the world coordinate direction
// `direction`, projected onto the static observer's rest space there
// (docs/conventions.md "A direction at a point").
GeodesicState rayFromPoint(const Spacetime& st, const dvec3& position, const dvec3& direction);

}  // namespace bendray
