#include "vulkan/capabilities.h"

#include "core/error.h"
#include "image/image_module.h"

#include <fmt/format.h>
#include <shared/gpu_scene.h>

namespace bendray {

void checkVulkanCapabilities(const Scene& scene) {
  const std::string file = scene.file.string();
  const std::size_t masses =
      scene.spacetime.model == ModelKind::Flat ? 0 : scene.spacetime.masses.size();
  if (masses > BR_MAX_MASSES)
    throw InputError(
        file, 0, "spacetime.masses",
        fmt::format("the Vulkan backend draws at most {} masses, the scene has {}; render it with "
                    "--backend cpu",
                    BR_MAX_MASSES, masses));
  if (scene.background.type != BackgroundKind::Image) return;
  const std::string path = scene.background.path.string();
  int width = 0, height = 0;
  if (const std::string why = imageModule().readSize(scene.background.path, width, height);
      !why.empty())
    throw InputError(file, 0, "background.path", fmt::format("'{}': {}", path, why));
  if (width != 2 * height)
    throw InputError(
        file, 0, "background.path",
        fmt::format(
            "the Vulkan backend draws equirectangular skies only (width = 2 x height); '{}' "
            "is {} x {} (a cube map?): render it with --backend cpu",
            path, width, height));
}

}  // namespace bendray
