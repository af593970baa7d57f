// A frame dispatched in bands of rows sized by the last band's timing.
#include "loader/scene_loader.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <gtest/gtest.h>

namespace bendray {
namespace {

using test::scenePath;
using test::validated;

// Bands: the first frame starts small and grows (here at most 2x per band), a second
// frame of the same renderer starts from the first one's slowest rows and, with a budget
// no band can reach, is one dispatch; the image is the same bit for bit.
TEST(GpuBands, LaterFramesStartFromTheLastFramesTiming) {
  REQUIRE_DEVICE();
  const Scene scene =
      loadScene(scenePath("kerr_disk.toml"), {"render.width=40", "render.height=48"});
  VulkanOptions o = validated();
  o.firstBandPixels = 1;  // one row, rounded up to a workgroup's 8
  o.bandGrowth = 2;
  o.dispatchMs = 1e9;
  VulkanRenderer gpu(scene, o);
  VulkanStats first, second;
  const Film a = gpu.render(&first), b = gpu.render(&second);
  // Bands are the first dispatches; the rest resume the rays still alive.
  EXPECT_EQ(first.tiles - first.resumes, 3);  // rows 8, 16, 24
  EXPECT_EQ(second.tiles - second.resumes, 1);
  EXPECT_EQ(first.steps, second.steps);
  for (int j = 0; j < a.height(); ++j)
    for (int i = 0; i < a.width(); ++i)
      for (Aov aov :
           {Aov::Fate, Aov::Id, Aov::Steps, Aov::R, Aov::G, Aov::B, Aov::EscapeX, Aov::HitX})
        ASSERT_EQ(a.at(aov, i, j), b.at(aov, i, j)) << i << "," << j;
  EXPECT_EQ(second.validationErrors + second.validationWarnings, 0);
}

}  // namespace
}  // namespace bendray
