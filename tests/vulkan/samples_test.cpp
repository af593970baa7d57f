// A frame's samples, dispatched together or apart (VulkanOptions::samplesPerDispatch).
#include "loader/scene_loader.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace bendray {
namespace {

using test::colorSum;
using test::cpuReference;
using test::validated;

// A frame's samples may come in several dispatches (VulkanOptions::samplesPerDispatch):
// chunks of 1, of 3 (uneven: 3 + 3 + 2) and all 8 at once give the same fates, ids, hit
// points, escape directions and step counts, and the same colours to float rounding.
TEST(GpuSamples, ChunkedDispatchesGiveTheImageOfOne) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(std::string(BENDRAY_SOURCE_DIR) + "/scenes/demo.toml",
                                {"render.width=32", "render.height=18", "render.samples=8"});
  const auto render = [&](int perDispatch, VulkanStats& stats) {
    VulkanOptions o = validated();
    o.samplesPerDispatch = perDispatch;
    VulkanRenderer gpu(scene, o);
    Film film = gpu.render(&stats);
    EXPECT_EQ(gpu.context().validationErrors() + gpu.context().validationWarnings(), 0);
    return film;
  };
  VulkanStats all, threes, ones;
  const Film a = render(8, all), b = render(3, threes), c = render(1, ones);
  // One band at this size: its dispatches are the sample chunks.
  EXPECT_EQ(all.tiles, 1);
  EXPECT_EQ(threes.tiles, 3);
  EXPECT_EQ(ones.tiles, 8);
  EXPECT_EQ(all.samplesPerDispatch, 8);
  EXPECT_EQ(ones.samplesPerDispatch, 1);
  EXPECT_EQ(all.loopCapPixels + threes.loopCapPixels + ones.loopCapPixels, 0);
  for (const VulkanStats* s : {&threes, &ones}) {
    EXPECT_EQ(s->steps, all.steps);
    EXPECT_EQ(s->queries, all.queries);
    EXPECT_EQ(s->stepsInside, all.stepsInside);
    EXPECT_EQ(s->rejected, all.rejected);
  }
  double worst = 0, lit = 0;
  for (const Film* f : {&b, &c})
    for (int j = 0; j < a.height(); ++j)
      for (int i = 0; i < a.width(); ++i) {
        const PixelResult p = a.get(i, j), q = f->get(i, j);
        ASSERT_EQ(p.fate, q.fate) << i << "," << j;
        ASSERT_EQ(p.id, q.id) << i << "," << j;
        ASSERT_EQ(p.steps, q.steps) << i << "," << j;
        ASSERT_EQ(p.hit, q.hit) << i << "," << j;
        ASSERT_EQ(p.escape, q.escape) << i << "," << j;
        worst = std::max(worst, std::abs(colorSum(p) - colorSum(q)) / (colorSum(p) + 1e-3));
        lit += colorSum(p);
      }
  EXPECT_GT(lit, 0.0);
  EXPECT_LT(worst, 1e-5);
}

// Lavapipe's loop cap counts every sample of an invocation: 64 samples of the demo in one
// dispatch are cut short there, and before samples were dispatched apart such a frame
// came out silently wrong (18 dB PSNR against the CPU). One sample a dispatch, the
// default on a CPU device, traces them all and matches the CPU's 64-sample image.
TEST(GpuSamples, ManySamplesMatchTheCpu) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(std::string(BENDRAY_SOURCE_DIR) + "/scenes/demo.toml",
                                {"render.width=32", "render.height=18", "render.samples=64"});
  const Film reference = cpuReference(scene);
  VulkanRenderer gpu(scene, validated());
  VulkanStats stats;
  const Film test = gpu.render(&stats);
  EXPECT_EQ(stats.loopCapPixels, 0);
  const bool lavapipe = stats.device.find("llvmpipe") != std::string::npos;
  if (lavapipe) {
    EXPECT_EQ(stats.samplesPerDispatch, 1);
  }
  double diff = 0, lit = 0;
  for (int j = 0; j < reference.height(); ++j)
    for (int i = 0; i < reference.width(); ++i) {
      diff += std::abs(colorSum(reference.get(i, j)) - colorSum(test.get(i, j)));
      lit += colorSum(reference.get(i, j));
    }
  std::printf("64 samples: mean colour difference %.3g of the mean colour\n", diff / lit);
  EXPECT_GT(lit, 0.1 * static_cast<double>(reference.pixelCount()));
  EXPECT_LT(diff / lit, 0.01);
  // All 64 samples in one dispatch: where the device caps an invocation's loops
  // (lavapipe, docs/vulkan.md) the pixels are cut short, which the renderer must detect
  // (they come out off by far more than the chunked image); where it does not, the image
  // is the CPU's too. Which holds follows the detection, not the device's name.
  VulkanOptions once = validated();
  once.samplesPerDispatch = 64;
  VulkanRenderer whole(scene, once);
  VulkanStats cut;
  const Film single = whole.render(&cut);
  double singleDiff = 0;
  for (int j = 0; j < reference.height(); ++j)
    for (int i = 0; i < reference.width(); ++i)
      singleDiff += std::abs(colorSum(reference.get(i, j)) - colorSum(single.get(i, j)));
  std::printf("64 samples in one dispatch: %lld pixels cut short, colour off by %.3g\n",
              static_cast<long long>(cut.loopCapPixels), singleDiff / lit);
  if (cut.loopCapPixels > 0) {
    EXPECT_GT(singleDiff / lit, 0.05) << "pixels flagged as cut short came out right";
  } else {
    EXPECT_LT(singleDiff / lit, 0.01) << "pixels came out wrong and none was flagged as cut short";
  }
}

}  // namespace
}  // namespace bendray
