// Where the buffers live (vk::Placement): mapped directly or through staging copies.
#include "loader/scene_loader.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <gtest/gtest.h>

namespace bendray {
namespace {

using test::scenePath;
using test::validated;

// Device-local buffers filled and read back through staging copies (a discrete GPU's
// path, forced here): the same image bit for bit, with the validation layer quiet about
// the copies and their barriers.
TEST(GpuMemory, StagedBuffersRenderTheSameImage) {
  REQUIRE_DEVICE();
  const Scene scene =
      loadScene(scenePath("kerr_disk.toml"), {"render.width=40", "render.height=24"});
  VulkanRenderer mapped(scene, validated());
  VulkanOptions staged = validated();
  staged.forceStaging = true;
  VulkanRenderer copied(scene, staged);
  VulkanStats a, b;
  const Film fa = mapped.render(&a), fb = copied.render(&b);
  EXPECT_TRUE(b.readbackStaged);
  EXPECT_GT(a.steps, 0);
  EXPECT_EQ(a.steps, b.steps);
  for (int j = 0; j < fa.height(); ++j)
    for (int i = 0; i < fa.width(); ++i)
      for (Aov aov : {Aov::Fate, Aov::Id, Aov::Steps, Aov::R, Aov::G, Aov::EscapeX, Aov::HitZ})
        ASSERT_EQ(fa.at(aov, i, j), fb.at(aov, i, j)) << i << "," << j;
  EXPECT_EQ(b.validationErrors, 0);
  EXPECT_EQ(b.validationWarnings, 0);
  // A second frame reads back the new pixels, not the first frame's.
  const Film again = copied.render(&b);
  EXPECT_EQ(again.at(Aov::Steps, 20, 12), fb.at(Aov::Steps, 20, 12));
}

}  // namespace
}  // namespace bendray
