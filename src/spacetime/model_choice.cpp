#include "spacetime/model_choice.h"

namespace bendray {

ModelKind resolveModel(const Scene& scene) {
  if (scene.spacetime.model != ModelKind::Auto) return scene.spacetime.model;
  if (scene.spacetime.masses.empty()) return ModelKind::Flat;
  for (const MassSpec& m : scene.spacetime.masses)
    if (m.spin > 0) return ModelKind::Kerr;
  return ModelKind::Schwarzschild;
}

}  // namespace bendray
