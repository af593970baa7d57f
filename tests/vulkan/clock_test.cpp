// The timed kernel (VK_KHR_shader_clock) and the cycles it reports.
#include "loader/scene_loader.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <gtest/gtest.h>

namespace bendray {
namespace {

using test::scenePath;
using test::validated;

// The timed kernel (VK_KHR_shader_clock) renders the same image as the untimed one and
// splits each invocation's cycles: integration steps take none in flat spacetime, and
// the steps and queries together never take more than the whole invocation.
TEST(GpuClock, SplitsCyclesWithoutChangingTheImage) {
  REQUIRE_DEVICE();
  const Scene scene =
      loadScene(scenePath("kerr_disk.toml"), {"render.width=40", "render.height=24"});
  VulkanOptions timed = validated();
  timed.clock = true;
  VulkanRenderer clocked(scene, timed);
  VulkanStats c;
  const Film a = clocked.render(&c);
  if (!c.clocked) GTEST_SKIP() << c.device << " has no VK_KHR_shader_clock subgroup clock";
  VulkanRenderer plain(scene, validated());
  VulkanStats u;
  const Film b = plain.render(&u);
  EXPECT_FALSE(u.clocked);
  EXPECT_EQ(u.cyclesTotal, 0.0);
  EXPECT_EQ(c.steps, u.steps);
  EXPECT_EQ(c.queries, u.queries);
  for (int j = 0; j < a.height(); ++j)
    for (int i = 0; i < a.width(); ++i) {
      ASSERT_EQ(a.at(Aov::Fate, i, j), b.at(Aov::Fate, i, j)) << i << "," << j;
      ASSERT_EQ(a.at(Aov::Steps, i, j), b.at(Aov::Steps, i, j)) << i << "," << j;
      ASSERT_EQ(a.at(Aov::R, i, j), b.at(Aov::R, i, j)) << i << "," << j;
    }
  EXPECT_GT(c.cyclesSteps, 0.0);
  EXPECT_GT(c.cyclesQueries, 0.0);
  EXPECT_LT(c.cyclesSteps + c.cyclesQueries, c.cyclesTotal);
  ASSERT_EQ(c.pixelCycles.size(), a.pixelCount());
  double sum = 0;
  for (float v : c.pixelCycles) {
    EXPECT_GT(v, 0.0f);
    sum += v;
  }
  EXPECT_NEAR(sum, c.cyclesTotal, 1e-6 * c.cyclesTotal);
  EXPECT_EQ(c.validationErrors + c.validationWarnings, 0);

  Scene flat = scene;
  flat.spacetime.model = ModelKind::Flat;
  VulkanRenderer straight(flat, timed);
  VulkanStats f;
  straight.render(&f);
  ASSERT_TRUE(f.clocked);
  EXPECT_EQ(f.steps, 0);
  EXPECT_EQ(f.cyclesSteps, 0.0);
  EXPECT_GT(f.cyclesQueries, 0.0);
}

}  // namespace
}  // namespace bendray
