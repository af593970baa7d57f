#include "render/render_setup.h"

#include "spacetime/model_choice.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace bendray {

RenderSetup makeRenderSetup(const Scene& scene) {
  RenderSetup s;
  s.scene = applyAutoChoice(scene, true);
  s.model = resolveModel(s.scene);
  s.spacetime = makeSpacetime(
      s.model, s.model == ModelKind::Flat ? std::vector<MassSpec>{} : s.scene.spacetime.masses);
  s.camera = std::make_unique<Camera>(s.scene.camera, s.scene.render.width, s.scene.render.height,
                                      *s.spacetime);
  return s;
}

double footprintSegmentTolerance(const Scene& scene, const Spacetime& spacetime,
                                 const Camera& camera) {
  double dist = spacetime.nearestMassDistance(scene.camera.position);
  if (!std::isfinite(dist)) dist = glm::length(scene.camera.position - scene.camera.lookAt);
  return scene.render.accuracy * camera.pixelAngle() * std::max(dist, 1e-6);
}

}  // namespace bendray
