// What a scene asks of the Vulkan backend beyond what the loader checks: the backend's own
// limits (docs/vulkan.md, "What the backend draws"). Checked before any device work, so a
// scene it cannot draw is refused like bad input (exit status 2, file and key) instead of
// failing half way through a render.
#pragma once

#include "scene/scene.h"

namespace bendray {

// Throws InputError naming the scene file and key when `scene` (as rendered: after the
// auto choice, so masses it drops do not count) needs what the backend lacks: more than
// BR_MAX_MASSES masses (spacetime.masses), or a sky image that is not equirectangular
// (width = 2 x height: background.path; cube maps are drawn by the CPU reference only).
void checkVulkanCapabilities(const Scene& scene);

}  // namespace bendray
