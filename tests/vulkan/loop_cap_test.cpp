// Pixels a device cut short (VulkanStats::loopCapPixels, loopCapWarning).
#include "loader/scene_loader.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace bendray {
namespace {

using test::scenePath;
using test::validated;

// lavapipe ends all loops of a group of SIMD lanes once they have run 65535 passes in all
// (render.comp's loop-cap probe): there the checker scene's uniform rays at a step of 0.1
// (about 1400 steps each) are cut short at about 960 steps and flagged, while a GPU traces
// them to escape. No device flags the step of 0.25 (about 560 steps) or the adaptive frame.
TEST(LoopCap, PixelsCutShortByTheDeviceAreCountedAndReported) {
  REQUIRE_DEVICE();
  const auto render = [](std::vector<std::string> overrides) {
    overrides.insert(overrides.end(),
                     {"render.width=32", "render.height=24", "integrator.max_steps=100000"});
    VulkanRenderer gpu(loadScene(scenePath("schwarzschild_checker.toml"), overrides), validated());
    VulkanStats stats;
    const Film film = gpu.render(&stats);
    EXPECT_EQ(film.metadata.at("bendray:loop_cap_pixels"), std::to_string(stats.loopCapPixels));
    return stats;
  };
  constexpr int kBudget = static_cast<int>(Fate::BudgetExhausted);
  const VulkanStats adaptive = render({});
  EXPECT_EQ(adaptive.loopCapPixels, 0);
  EXPECT_EQ(loopCapWarning(adaptive), "");
  const VulkanStats coarse = render({"vulkan.mode=uniform", "vulkan.uniform_step=0.25"});
  EXPECT_EQ(coarse.loopCapPixels, 0);
  EXPECT_EQ(coarse.fates[kBudget], 0);
  const VulkanStats fine = render({"vulkan.mode=uniform", "vulkan.uniform_step=0.1"});
  // Rays of about 1400 steps: a device with the cap (lavapipe) cuts them short and must
  // say so; one without finishes them all. Which holds follows the detection.
  if (fine.loopCapPixels > 0) {
    // Every escaping ray is cut short; the captured ones share groups with them.
    EXPECT_EQ(fine.fates[static_cast<int>(Fate::Escaped)], 0);
    EXPECT_GT(fine.fates[kBudget], 600);
    EXPECT_GE(fine.loopCapPixels, fine.fates[kBudget]);
    // The count is of whole groups of lanes that share the counter (a subgroup: 8 on a
    // 256-bit CPU, docs/vulkan.md); a count per sample or per dispatch would not be.
    EXPECT_EQ(fine.loopCapPixels % fine.subgroupSize, 0)
        << fine.loopCapPixels << " of subgroups of " << fine.subgroupSize;
    EXPECT_NE(loopCapWarning(fine).find(fmt::format("{} of 768 pixels were cut short by {}",
                                                    fine.loopCapPixels, fine.device)),
              std::string::npos)
        << loopCapWarning(fine);
  } else {
    EXPECT_EQ(fine.loopCapPixels, 0) << fine.device;
    EXPECT_EQ(fine.fates[kBudget], 0) << fine.device;
  }
}

}  // namespace
}  // namespace bendray
