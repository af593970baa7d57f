// Scene buffers split into chunks (gpuChunkShift, VulkanOptions::chunkBytes).
#include "core/error.h"
#include "loader/scene_loader.h"
#include "vulkan/display_pass.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include <cstdlib>
#include <cstring>
#include <string>

namespace bendray {
namespace {

using test::scenePath;
using test::validated;

TEST(GpuChunks, ShiftFitsTheLimitAndAtMostFourChunks) {
  EXPECT_EQ(gpuChunkShift(10, 32, 1000), 30);   // 320 bytes fit: one buffer
  EXPECT_EQ(gpuChunkShift(1, 4000, 1000), 30);  // a single element cannot be split
  EXPECT_EQ(gpuChunkShift(50, 32, 1000), 4);    // 16 per chunk (512 bytes), 4 chunks hold 64
  EXPECT_EQ(gpuChunkShift(100, 32, 1000), 5);   // 16 per chunk would need 7: grown to 32
  EXPECT_EQ(gpuChunkShift(3240320, 96, 134217728), 20);      // the 3.2M-triangle dragon on lavapipe
  EXPECT_EQ(gpuChunkShift(6480639, 32, 134217728), 22);      // its BVH nodes
  EXPECT_EQ(gpuChunkShift(1920 * 1080, 96, 134217728), 20);  // a 1080p frame's pixel records
}

// A mesh placed twice (two-level BVH) beside the hole, its nodes and triangles split into
// several buffers: the image is the one of the unsplit upload, bit for bit.
TEST(GpuChunks, SplitBuffersRenderTheSameImage) {
  REQUIRE_DEVICE();
  Scene scene =
      loadScene(scenePath("schwarzschild_checker.toml"), {"render.width=48", "render.height=36"});
  ObjectSpec mesh;
  mesh.type = ObjectKind::Instances;
  mesh.path = test::sourceDir() + "/tests/fuzz/data/tri.obj";
  mesh.subdivide = 4;  // 2 x 256 triangles
  mesh.instances = {
      glm::translate(dmat4(1.0), dvec3(4, -2, 0)) * glm::scale(dmat4(1.0), dvec3(5.0)),
      glm::translate(dmat4(1.0), dvec3(-9, -1, 3)) * glm::scale(dmat4(1.0), dvec3(4.0))};
  scene.objects.push_back(mesh);
  VulkanRenderer whole(scene, validated());
  EXPECT_EQ(whole.nodeChunks(), 1);
  EXPECT_EQ(whole.triangleChunks(), 1);
  EXPECT_EQ(whole.pixelChunks(), 1);
  VulkanOptions small = validated();
  small.chunkBytes =
      4096;  // 64 nodes, 85 -> 64 triangle records per chunk, grown to fit four chunks
  VulkanRenderer split(scene, small);
  EXPECT_GT(split.nodeChunks(), 1);
  EXPECT_GT(split.triangleChunks(), 1);
  EXPECT_LE(split.triangleChunks(), BR_CHUNKS);
  // 1,728 pixel records: 42 fit 4,096 bytes, 32 a chunk would need 54; grown to 512.
  EXPECT_EQ(split.pixelChunks(), 4);
  EXPECT_EQ(split.pixelChunkShift(), 9);
  VulkanStats sa, sb;
  const Film a = whole.render(&sa), b = split.render(&sb);
  int hits = 0;
  for (int j = 0; j < a.height(); ++j)
    for (int i = 0; i < a.width(); ++i) {
      for (Aov aov : {Aov::Fate, Aov::Id, Aov::Steps, Aov::R, Aov::HitX, Aov::HitY})
        ASSERT_EQ(a.at(aov, i, j), b.at(aov, i, j)) << i << "," << j;
      hits += static_cast<int>(a.at(Aov::Fate, i, j)) == 2;
    }
  EXPECT_GT(hits, 50);  // the mesh is in view
  EXPECT_EQ(sb.validationErrors + sb.validationWarnings, 0);
}

// A view larger than the scene's frame regrows the pixel records in chunks (here from
// 48 x 36 to 97 x 61 pixels, three chunks of 2,048); they read back joined and the display
// pass converts them as it converts one buffer, word for word.
TEST(GpuChunks, SplitPixelRecordsReadBackAndDisplayAsOneBuffer) {
  REQUIRE_DEVICE();
  const Scene scene =
      loadScene(scenePath("schwarzschild_checker.toml"), {"render.width=48", "render.height=36"});
  VulkanOptions small = validated();
  small.chunkBytes = 96 * 2048;
  VulkanRenderer whole(scene, validated()), split(scene, small);
  EXPECT_EQ(split.pixelChunks(), 1);  // 1,728 records fit one chunk
  CameraSettings camera = scene.camera;
  camera.position += dvec3(0, 2, 0);
  const std::size_t pixels = 97 * 61;
  for (VulkanRenderer* r : {&whole, &split}) {
    r->setView(camera, 97, 61, 1);
    r->dispatchView(0, 1);
  }
  EXPECT_EQ(whole.pixelChunks(), 1);
  EXPECT_EQ(split.pixelChunks(), 3);
  EXPECT_EQ(split.pixelChunkShift(), 11);
  std::vector<gpu::GpuPixel> a(pixels);
  std::memcpy(a.data(), whole.viewPixels(), pixels * sizeof(gpu::GpuPixel));
  const gpu::GpuPixel* b = split.viewPixels();
  int escaped = 0, captured = 0;
  for (std::size_t k = 0; k < pixels; ++k) {
    ASSERT_EQ(a[k].fate, b[k].fate) << k;
    ASSERT_EQ(a[k].steps, b[k].steps) << k;
    ASSERT_EQ(a[k].color.x, b[k].color.x) << k;
    ASSERT_EQ(a[k].escape.x, b[k].escape.x) << k;
    escaped += a[k].fate == 0.0f;
    captured += a[k].fate == 1.0f;
  }
  EXPECT_GT(escaped, 100);
  EXPECT_GT(captured, 100);  // the shadow spans chunks 0 and 1 at least
  DisplayPass passA(whole, true), passB(split, true);
  for (const Overlay overlay : {Overlay::Colour, Overlay::Fates, Overlay::Steps}) {
    SCOPED_TRACE(toString(overlay));
    const DisplayCounts ca = passA.run(overlay, 1.0, 1), cb = passB.run(overlay, 1.0, 1);
    EXPECT_EQ(ca.fates, cb.fates);
    EXPECT_EQ(ca.stepsPerPixel, cb.stepsPerPixel);
    std::vector<std::uint32_t> wa(passA.downloadBgra(), passA.downloadBgra() + pixels);
    const std::uint32_t* wb = passB.downloadBgra();
    int differ = 0;
    for (std::size_t k = 0; k < pixels; ++k) differ += wa[k] != wb[k];
    EXPECT_EQ(differ, 0);
  }
}

// A view that needs more pixel records than the device can allocate is refused
// (RuntimeError) and leaves the view as it was: its size, its records and its image
// (BENDRAY_VK_FAULT=oom:N fails the N-th allocation, here the first of setView's chunks).
TEST(GpuChunks, AViewWhoseRecordsCannotBeAllocatedLeavesTheViewAsItWas) {
  REQUIRE_DEVICE();
  const Scene scene =
      loadScene(scenePath("schwarzschild_checker.toml"), {"render.width=48", "render.height=36"});
  const std::size_t pixels = 48 * 36;
  std::vector<gpu::GpuPixel> before(pixels);
  int made = 0;
  {
    VulkanRenderer plain(scene, validated());
    made = plain.context().allocations();
    plain.setView(scene.camera, 48, 36, 1);
    plain.dispatchView(0, 1);
    std::memcpy(before.data(), plain.viewPixels(), pixels * sizeof(gpu::GpuPixel));
  }
  // The constructor's allocations are `made` or a few more (staging copies freed again):
  // the first N past them that the constructor survives fails setView's first chunk.
  bool refused = false;
  for (int n = made + 1; n <= made + 4 && !refused; ++n) {
    const std::string plan = "oom:" + std::to_string(n);
    setenv("BENDRAY_VK_FAULT", plan.c_str(), 1);
    std::unique_ptr<VulkanRenderer> r;
    try {
      r = std::make_unique<VulkanRenderer>(scene, validated());
    } catch (const RuntimeError&) {
      continue;  // n was one of the constructor's own allocations
    }
    CameraSettings moved = scene.camera;
    moved.position += dvec3(0, 2, 0);
    try {
      r->setView(moved, 97, 61, 1);
    } catch (const RuntimeError& e) {
      refused = true;
      EXPECT_NE(std::string(e.what()).find("out of device memory"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("for the pixel buffer"), std::string::npos) << e.what();
    }
    unsetenv("BENDRAY_VK_FAULT");
    if (!refused) break;
    EXPECT_EQ(r->viewWidth(), 48);
    EXPECT_EQ(r->viewHeight(), 36);
    EXPECT_EQ(r->pixelChunks(), 1);
    r->dispatchView(0, 1);  // the old view, as before the refusal
    const gpu::GpuPixel* after = r->viewPixels();
    for (std::size_t k = 0; k < pixels; ++k) {
      ASSERT_EQ(after[k].fate, before[k].fate) << k;
      ASSERT_EQ(after[k].escape.x, before[k].escape.x) << k;
    }
  }
  unsetenv("BENDRAY_VK_FAULT");
  EXPECT_TRUE(refused) << "no allocation past the constructor's failed setView";
}

}  // namespace
}  // namespace bendray
