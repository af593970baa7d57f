// The fp32 kernel against the fp64 one (vulkan.precision).
#include "loader/scene_loader.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <gtest/gtest.h>

namespace bendray {
namespace {

using test::compare;
using test::Comparison;
using test::scenePath;
using test::validated;

TEST(GpuPrecision, Fp32StaysCloseToFp64) {
  REQUIRE_DEVICE();
  // lavapipe takes over a minute to compile and run the fp64 kernel (its fp64 code
  // generation dominates): one scene, the Kerr one, as a 16 x 12 crop of the frame.
  Scene scene = loadScene(scenePath("kerr_disk.toml"));
  scene.render.width = 16;
  scene.render.height = 12;
  scene.vulkan.precision = VulkanPrecision::Fp64;
  VulkanRenderer fp64(scene, validated());
  const Film a = fp64.render();
  scene.vulkan.precision = VulkanPrecision::Fp32;
  VulkanRenderer fp32(scene, validated());
  const Film b = fp32.render();
  const Comparison c = compare(a, b, fp64.camera().pixelAngle());
  EXPECT_LE(c.fateOrIdMismatch, 0.01);
  EXPECT_LE(c.meanEscapeError, 0.1);
  EXPECT_EQ(fp32.context().validationErrors() + fp32.context().validationWarnings(), 0);
}

}  // namespace
}  // namespace bendray
