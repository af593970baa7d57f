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
// (profiling.glsl's loop-cap probe): the checker scene's uniform rays at a step of 0.1
// (about 1400 steps each), each run in one invocation, are cut short there at about 960
// steps and flagged, while a GPU traces them to escape. With rays that resume
// across dispatches (the default pass budget) no device cuts them: every ray ends as the
// CPU's would, escaped or captured, and none is flagged.
TEST(LoopCap, PixelsCutShortByTheDeviceAreCountedAndReported) {
  REQUIRE_DEVICE();
  const auto render = [](std::vector<std::string> overrides, int passes = 0) {
    overrides.insert(overrides.end(),
                     {"render.width=32", "render.height=24", "integrator.max_steps=100000"});
    VulkanOptions o = validated();
    o.passesPerDispatch = passes;
    VulkanRenderer gpu(loadScene(scenePath("schwarzschild_checker.toml"), overrides), o);
    VulkanStats stats;
    const Film film = gpu.render(&stats);
    EXPECT_EQ(film.metadata.at("bendray:loop_cap_pixels"), std::to_string(stats.loopCapPixels));
    return stats;
  };
  constexpr int kBudget = static_cast<int>(Fate::BudgetExhausted);
  constexpr int kEscaped = static_cast<int>(Fate::Escaped);
  const VulkanStats adaptive = render({});
  EXPECT_EQ(adaptive.loopCapPixels, 0);
  EXPECT_EQ(loopCapWarning(adaptive), "");
  const VulkanStats resumed = render({"vulkan.mode=uniform", "vulkan.uniform_step=0.1"});
  EXPECT_EQ(resumed.loopCapPixels, 0);
  EXPECT_EQ(resumed.fates[kBudget], 0);
  EXPECT_GT(resumed.fates[kEscaped], 600);
  EXPECT_GT(resumed.steps, 1000 * 700);  // the rays are long
  const VulkanStats fine = render({"vulkan.mode=uniform", "vulkan.uniform_step=0.1"}, -1);
  // Rays of about 1400 steps with no pass budget (the megakernel): a device with the cap
  // (lavapipe) cuts them short and must say so; the rays it ended are resumed by the next
  // dispatch but stay flagged (their state may have been cut mid-query). One without the
  // cap finishes them all in one dispatch. Which holds follows the detection.
  EXPECT_EQ(fine.passBudget, 0);
  if (fine.loopCapPixels > 0) {
    EXPECT_GT(fine.resumes, 0);
    // The count is of whole groups of lanes that share the counter (a subgroup: 8 on a
    // 256-bit CPU, docs/vulkan.md); a count per sample or per dispatch would not be.
    EXPECT_EQ(fine.loopCapPixels % fine.subgroupSize, 0)
        << fine.loopCapPixels << " of subgroups of " << fine.subgroupSize;
    EXPECT_NE(loopCapWarning(fine).find(fmt::format("{} of 768 pixels were cut short by {}",
                                                    fine.loopCapPixels, fine.device)),
              std::string::npos)
        << loopCapWarning(fine);
  } else {
    EXPECT_EQ(fine.resumes, 0) << fine.device;
    EXPECT_EQ(fine.fates[kBudget], 0) << fine.device;
    EXPECT_EQ(fine.fates[kEscaped], resumed.fates[kEscaped]) << fine.device;
  }
}

}  // namespace
}  // namespace bendray
