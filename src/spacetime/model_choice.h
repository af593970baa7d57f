// Resolving `spacetime.model = "auto"`.
#pragma once

#include "scene/scene.h"

namespace bendray {

// The model a scene renders with: the scene's own unless it says auto, in which case
// kerr when any mass spins and schwarzschild otherwise (flat without masses).
ModelKind resolveModel(const Scene& scene);

}  // namespace bendray
