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
  const Scene scene = loadScene(test::sourceDir() + "/scenes/demo.toml",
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
  // One band at this size: its first dispatches are the sample chunks (each followed by
  // those that resume its rays still alive).
  EXPECT_EQ(all.tiles - all.resumes, 1);
  EXPECT_EQ(threes.tiles - threes.resumes, 3);
  EXPECT_EQ(ones.tiles - ones.resumes, 8);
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

// Lavapipe's loop cap counts every pass of every loop of an invocation: 64 samples of the
// demo run to their end in one invocation are cut short there, and before rays resumed
// across dispatches such a frame came out silently wrong (18 dB PSNR against the CPU).
// With the default pass budget all 64 samples go in one first dispatch, the rays resume
// as often as they need, and the image is the CPU's 64-sample image.
TEST(GpuSamples, ManySamplesMatchTheCpu) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(test::sourceDir() + "/scenes/demo.toml",
                                {"render.width=32", "render.height=18", "render.samples=64"});
  const Film reference = cpuReference(scene);
  VulkanRenderer gpu(scene, validated());
  VulkanStats stats;
  const Film test = gpu.render(&stats);
  EXPECT_EQ(stats.loopCapPixels, 0);
  EXPECT_EQ(stats.samplesPerDispatch, 64);
  double diff = 0, lit = 0;
  for (int j = 0; j < reference.height(); ++j)
    for (int i = 0; i < reference.width(); ++i) {
      diff += std::abs(colorSum(reference.get(i, j)) - colorSum(test.get(i, j)));
      lit += colorSum(reference.get(i, j));
    }
  std::printf("64 samples: mean colour difference %.3g of the mean colour\n", diff / lit);
  EXPECT_GT(lit, 0.1 * static_cast<double>(reference.pixelCount()));
  EXPECT_LT(diff / lit, 0.005);  // 0.0011 on lavapipe
  // No pass budget (the megakernel): where the device caps an invocation's loops
  // (lavapipe, docs/vulkan.md) the pixels are cut short, which the renderer must detect
  // and report; the rays it ended are resumed by the next dispatch, but their state may
  // have been cut in the middle of a query, so they stay flagged. Where the device has no
  // cap, every ray ends in its first dispatch and the image is the CPU's too. Which holds
  // follows the detection, not the device's name.
  VulkanOptions once = validated();
  once.passesPerDispatch = -1;
  VulkanRenderer whole(scene, once);
  VulkanStats cut;
  const Film single = whole.render(&cut);
  double singleDiff = 0;
  for (int j = 0; j < reference.height(); ++j)
    for (int i = 0; i < reference.width(); ++i)
      singleDiff += std::abs(colorSum(reference.get(i, j)) - colorSum(single.get(i, j)));
  std::printf("64 samples without a pass budget: %lld pixels cut short, colour off by %.3g\n",
              static_cast<long long>(cut.loopCapPixels), singleDiff / lit);
  EXPECT_EQ(cut.passBudget, 0);
  if (cut.loopCapPixels > 0) {
    EXPECT_GT(cut.resumes, 0) << "rays the device ended were not resumed";
    EXPECT_NE(loopCapWarning(cut), "");
  } else {
    EXPECT_EQ(cut.resumes, 0);
    EXPECT_LT(singleDiff / lit, 0.01) << "pixels came out wrong and none was flagged as cut short";
  }
}

}  // namespace
}  // namespace bendray
