// Device-free checks of what the Vulkan backend reads back: the kernel's fate values
// (out of range ones reported, not clamped), timestamps masked to their valid bits, and
// the GPU BVH builder's failures thrown without leaking Embree's objects.
#include "core/error.h"
#include "vulkan/bvh_builder.h"
#include "vulkan/context.h"
#include "vulkan/vulkan_renderer.h"

#include <shared/gpu_scene.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

namespace bendray {
namespace {

// The kernel's fate values: each Fate, each with the loop-cap flag, and what no kernel
// should write (out of range, fractional, NaN), which is counted, never clamped into a
// valid fate (a clamp made 7 "failed" and -1 "escaped" silently).
TEST(GpuFates, OutOfRangeValuesAreReportedNotClamped) {
  for (int f = 0; f < kFateCount; ++f) {
    const GpuFate plain = decodeGpuFate(static_cast<float>(f));
    EXPECT_EQ(plain.fate, static_cast<Fate>(f));
    EXPECT_FALSE(plain.loopCap);
    EXPECT_FALSE(plain.outOfRange);
    const GpuFate cut = decodeGpuFate(static_cast<float>(f + BR_FATE_LOOP_CAP));
    EXPECT_EQ(cut.fate, static_cast<Fate>(f));
    EXPECT_TRUE(cut.loopCap);
    EXPECT_FALSE(cut.outOfRange);
  }
  for (float bad :
       {-1.0f, 5.0f, 7.0f, 15.0f, 21.0f, 40.0f, 2.5f, 1e30f, -1e30f,
        std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    const GpuFate d = decodeGpuFate(bad);
    EXPECT_TRUE(d.outOfRange) << bad;
    EXPECT_FALSE(d.loopCap) << bad;
    EXPECT_EQ(d.fate, Fate::NumericalFailure) << bad;
  }
  VulkanStats stats;
  stats.device = "a device";
  stats.fates = {10, 0, 0, 0, 2};
  EXPECT_EQ(invalidFateWarning(stats), "");
  stats.invalidFatePixels = 2;
  EXPECT_EQ(invalidFateWarning(stats).rfind(
                "2 of 12 pixels came back from a device with no valid fate", 0),
            0u)
      << invalidFateWarning(stats);
}

// Timestamps with fewer than 64 valid bits: the bits above are ignored and a counter
// that wrapped between the two reads still gives the ticks between them.
TEST(GpuTimestamps, TicksAreMaskedToTheValidBits) {
  EXPECT_EQ(vk::timestampTicks(100, 350, 64), 250u);
  EXPECT_EQ(vk::timestampTicks(100, 350, 36), 250u);
  // Undefined high bits differ between the two reads.
  EXPECT_EQ(vk::timestampTicks(0xABC0000000000005ull, 0x1230000000000009ull, 36), 4u);
  // A 36-bit counter that wrapped: from 2^36 - 10 to 5 is 15 ticks.
  EXPECT_EQ(vk::timestampTicks((std::uint64_t{1} << 36) - 10, 5, 36), 15u);
  EXPECT_EQ(vk::timestampTicks(0xF0, 0x10, 8), 0x20u);
}

// No device needed: a BVH over a few boxes flattens into nodes whose leaves cover every
// item once; placed past what a leaf reference can address, the build throws (it
// aborted before) and releases Embree's device and BVH (LeakSanitizer, tools/asan.sh,
// sees a leak otherwise).
TEST(GpuBvh, ItemsPastTheLeafReferenceRangeThrowAndLeakNothing) {
  std::vector<Bounds3f> boxes;
  for (int k = 0; k < 40; ++k) {
    Bounds3f b;
    b.lower = vec3(static_cast<float>(k), 0.0f, 0.0f);
    b.upper = b.lower + vec3(0.5f);
    boxes.push_back(b);
  }
  std::vector<gpu::GpuBvhNode> nodes;
  std::vector<int> order;
  const BvhRoot root = buildBvh(boxes, 0, nodes, order);
  EXPECT_GE(root.ref, 0);
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  ASSERT_EQ(sorted.size(), boxes.size());
  for (std::size_t k = 0; k < sorted.size(); ++k) EXPECT_EQ(sorted[k], static_cast<int>(k));
  nodes.clear();
  order.clear();
  try {
    buildBvh(boxes, static_cast<int>(kMaxBvhItems) - 10, nodes, order);
    ADD_FAILURE() << "no error";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("more BVH items than a GPU leaf reference can address"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace bendray
