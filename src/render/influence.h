// Influence regions of the adaptive Vulkan renderer (docs/vulkan.md "The influence radius").
#pragma once

#include "render/scene_bounds.h"
#include "scene/scene.h"
#include "spacetime/spacetime.h"

#include <vector>

namespace bendray {

struct InfluenceInput {
  double accuracy = 0.25;  // render.accuracy, pixels
  double pixelAngle = 0;   // radians
  // Distance from each mass to the farthest point of finite scene geometry (0: none),
  // and whether the scene has infinite geometry (planes).
  std::vector<double> geometryReach;
  bool infiniteGeometry = false;
};

// The radius R_i of the sphere around each mass outside which a straight ray, with the
// first-order tail (kernels/shared/straight_tail.h) applied, stays within the accuracy
// target: each of the N masses gets eps = accuracy * pixelAngle / N, and
//   escape directions:  R_esc = |M| sqrt(k / eps),  k = 2 (15 pi / 4) + 4 |a| / |M|
//   (twice the second-order remainder (15 pi/4)(M/b)^2 of the weak-field series,
//   docs/physics.md, as measured for rays starting at finite distance in tests/vulkan, plus
//   the spin term 4 a M / b^2), and at least 10 |M|, twice the capture radius and
//   twice a gravitating body's radius;
//   hit points: a straight stretch passing the mass at b > R ignores up to 4 |M| / R of
//   bending before it reaches geometry, so R_hit = 4 |M| / eps, needed only out to the
//   farthest geometry: R = max(R_esc, min(R_hit, reach)).
std::vector<double> influenceRadii(const std::vector<MassTerm>& masses,
                                   const InfluenceInput& input);

// The input for a scene whose geometry has `bounds`, seen at `pixelAngle`: render.accuracy,
// and each mass's distance to the farthest corner of the finite geometry's box.
InfluenceInput influenceInput(const Scene& scene, const std::vector<MassTerm>& masses,
                              double pixelAngle, const GeometryBounds& bounds);

// The radii the adaptive renderer uses for `scene` (its geometry's bounds from
// sceneGeometryBounds, meshes loaded), without a device: `profile` charts them.
std::vector<double> sceneInfluenceRadii(const Scene& scene, const Spacetime& spacetime,
                                        double pixelAngle);

}  // namespace bendray
