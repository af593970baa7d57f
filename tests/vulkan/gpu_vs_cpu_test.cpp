// The Vulkan backend against the CPU reference renderer on the validation scenes: the
// adaptive march matches the reference, and the uniform march is no closer to it. The
// boosted and the orbiting camera check that the GPU traces from the CPU's boosted tetrad.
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

struct GpuVsCpu : ::testing::TestWithParam<const char*> {};

TEST_P(GpuVsCpu, AdaptiveMatchesTheReferenceAndUniformIsNoBetter) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(scenePath(GetParam()));
  CpuRenderer cpu(scene);
  RenderOptions ro;
  ro.quiet = true;
  const Film reference = cpu.render(ro);
  const double pixelAngle = cpu.camera().pixelAngle();

  VulkanRenderer adaptive(scene, validated());
  VulkanStats stats;
  const Film a = adaptive.render(&stats);
  const Comparison ca = compare(reference, a, pixelAngle);
  EXPECT_LE(ca.fateOrIdMismatch, 0.005) << GetParam();
  EXPECT_GT(ca.escapedBoth, 100);
  EXPECT_LE(ca.meanEscapeError, 0.25) << GetParam();
  EXPECT_EQ(stats.validationErrors, 0);
  EXPECT_EQ(stats.validationWarnings, 0);
  for (const auto& m : adaptive.context().validationMessages()) ADD_FAILURE() << m;

  Scene uniformScene = scene;
  uniformScene.vulkan.mode = VulkanMode::Uniform;
  VulkanRenderer uniform(uniformScene, validated());
  const Film u = uniform.render();
  const Comparison cu = compare(reference, u, pixelAngle);
  EXPECT_GE(cu.fateOrIdMismatch + cu.meanEscapeError / 100.0,
            ca.fateOrIdMismatch + ca.meanEscapeError / 100.0 - 1e-9)
      << "uniform " << cu.fateOrIdMismatch << " / " << cu.meanEscapeError << ", adaptive "
      << ca.fateOrIdMismatch << " / " << ca.meanEscapeError;
  EXPECT_EQ(uniform.context().validationErrors(), 0);
  EXPECT_EQ(uniform.context().validationWarnings(), 0);
  std::printf(
      "%s: adaptive mismatch %.4f, escape error %.4f px, GPU %.2f ms; uniform mismatch %.4f, %.4f px\n",
      GetParam(), ca.fateOrIdMismatch, ca.meanEscapeError, stats.gpuMs, cu.fateOrIdMismatch,
      cu.meanEscapeError);
}

INSTANTIATE_TEST_SUITE_P(ValidationScenes, GpuVsCpu,
                         ::testing::Values("schwarzschild_checker.toml", "kerr_disk.toml",
                                           "schwarzschild_boosted.toml",
                                           "kerr_disk_orbiting.toml"));

}  // namespace
}  // namespace bendray
