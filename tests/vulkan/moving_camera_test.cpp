// A boosted and an orbiting camera on the GPU: the kernel launches its rays from the CPU's
// boosted tetrad (uploaded as basis columns, gpu_scene.h), so its escape directions and
// fates are the CPU reference's at the bounds of a static camera; the same scenes seen by
// the static camera differ by many pixels, so the bound tells the two apart.
#include "cpu/cpu_renderer.h"
#include "loader/scene_loader.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <gtest/gtest.h>

#include <cstdio>

namespace bendray {
namespace {

using test::compare;
using test::Comparison;
using test::scenePath;
using test::validated;

struct MovingCameraGpu : ::testing::TestWithParam<const char*> {};

TEST_P(MovingCameraGpu, EscapeDirectionsMatchTheCpuTightly) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(scenePath(GetParam()));
  ASSERT_TRUE(scene.camera.observer.kind != ObserverKind::Static ||
              scene.camera.observer.velocity != dvec3(0.0));
  CpuRenderer cpu(scene);
  RenderOptions ro;
  ro.quiet = true;
  const Film reference = cpu.render(ro);
  const double pixelAngle = cpu.camera().pixelAngle();
  VulkanRenderer gpu(scene, validated());
  const Film g = gpu.render();
  const Comparison c = compare(reference, g, pixelAngle);
  EXPECT_GT(c.escapedBoth, 1000) << GetParam();
  EXPECT_LE(c.fateOrIdMismatch, 0.001) << GetParam();
  EXPECT_LE(c.meanEscapeError, 0.002) << GetParam();
  EXPECT_EQ(gpu.context().validationErrors(), 0);

  // The static camera at the same place sees another image.
  Scene still = scene;
  still.camera.observer = ObserverSettings{};
  CpuRenderer cpuStill(still);
  const Comparison s = compare(cpuStill.render(ro), g, pixelAngle);
  EXPECT_GT(s.meanEscapeError, 1.0) << GetParam();
  std::printf(
      "%s: GPU vs CPU mismatch %.4f, escape error %.5f px over %d pixels; vs the static "
      "camera %.2f px\n",
      GetParam(), c.fateOrIdMismatch, c.meanEscapeError, c.escapedBoth, s.meanEscapeError);
}

INSTANTIATE_TEST_SUITE_P(BoostedAndOrbiting, MovingCameraGpu,
                         ::testing::Values("schwarzschild_boosted.toml",
                                           "kerr_disk_orbiting.toml"));

}  // namespace
}  // namespace bendray
