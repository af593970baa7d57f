// The device (vk::Context): kernel statistics, and clear errors without a driver or
// for a device that does not exist.
#include "vulkan/context.h"
#include "core/error.h"
#include "loader/scene_loader.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

namespace bendray {
namespace {

using test::scenePath;
using test::validated;

// The driver's compiler statistics of the render kernel (VK_KHR_pipeline_executable_properties):
// reported, each with a name and a value, exactly where the device offers them (NVIDIA;
// lavapipe does not, so there the list is empty).
TEST(Device, KernelStatisticsWhereTheDriverReportsThem) {
  REQUIRE_DEVICE();
  const Scene scene =
      loadScene(scenePath("kerr_disk.toml"), {"render.width=16", "render.height=8"});
  VulkanRenderer gpu(scene, validated());
  const auto& statistics = gpu.kernelStatistics();
  EXPECT_EQ(statistics.empty(), !gpu.context().kernelStatistics());
  for (const auto& [name, value] : statistics) {
    EXPECT_FALSE(name.empty());
    EXPECT_FALSE(value.empty()) << name;
  }
  EXPECT_EQ(gpu.context().validationErrors() + gpu.context().validationWarnings(), 0);
}

TEST(Device, AbsentDeviceIsAClearRuntimeError) {
  // Point the loader at no driver: creating the context must fail with a message that
  // suggests the CPU backend, never crash.
  // Both variables are restored afterwards: a later test of this process (test_vulkan run
  // as one process, as on a machine whose loader is pointed at its driver) needs them.
  const test::SavedEnvironment icd("VK_ICD_FILENAMES"), driver("VK_DRIVER_FILES");
  setenv("VK_ICD_FILENAMES", "/nonexistent-icd.json", 1);
  setenv("VK_DRIVER_FILES", "/nonexistent-icd.json", 1);
  bool threw = false;
  try {
    const Scene scene = loadScene(scenePath("schwarzschild_checker.toml"));
    VulkanRenderer renderer(scene);
  } catch (const RuntimeError& e) {
    threw = true;
    EXPECT_NE(std::string(e.what()).find("--backend cpu"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(threw);
  EXPECT_TRUE(vk::listDevices().empty());
}

TEST(Device, MissingDeviceIndexIsARuntimeError) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(scenePath("schwarzschild_checker.toml"));
  VulkanOptions o;
  o.device = 99;
  EXPECT_THROW(VulkanRenderer(scene, o), RuntimeError);
}

}  // namespace
}  // namespace bendray
