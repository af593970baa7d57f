#include "render/influence.h"

#include <algorithm>
#include <cmath>

namespace bendray {

std::vector<double> influenceRadii(const std::vector<MassTerm>& masses,
                                   const InfluenceInput& input) {
  std::vector<double> radii;
  if (masses.empty()) return radii;
  const double eps = input.accuracy * input.pixelAngle / static_cast<double>(masses.size());
  for (std::size_t i = 0; i < masses.size(); ++i) {
    const MassTerm& m = masses[i];
    const double mass = std::abs(m.mass);
    const double k = 2.0 * 15.0 * kPi / 4.0 + (mass > 0 ? 4.0 * std::abs(m.a) / mass : 0.0);
    double r = mass * std::sqrt(k / eps);
    r = std::max({r, 10.0 * mass, 2.0 * m.captureRadius, 2.0 * m.bodyRadius});
    const double reach = input.infiniteGeometry
                             ? kInfinity
                             : (i < input.geometryReach.size() ? input.geometryReach[i] : 0.0);
    const double rHit = 4.0 * mass / eps;
    r = std::max(r, std::min(rHit, reach));
    radii.push_back(r);
  }
  return radii;
}

InfluenceInput influenceInput(const Scene& scene, const std::vector<MassTerm>& masses,
                              double pixelAngle, const GeometryBounds& bounds) {
  InfluenceInput in;
  in.accuracy = scene.render.accuracy;
  in.pixelAngle = pixelAngle;
  in.infiniteGeometry = bounds.planes;
  for (const MassTerm& m : masses) {
    double reach = 0;
    if (!bounds.finite.empty())
      for (int c = 0; c < 8; ++c)
        reach = std::max(reach, glm::length(bounds.finite.corner(c) - m.center));
    in.geometryReach.push_back(reach);
  }
  return in;
}

std::vector<double> sceneInfluenceRadii(const Scene& scene, const Spacetime& spacetime,
                                        double pixelAngle) {
  const InfluenceInput in =
      influenceInput(scene, spacetime.masses(), pixelAngle, sceneGeometryBounds(scene));
  return influenceRadii(spacetime.masses(), in);
}

}  // namespace bendray
