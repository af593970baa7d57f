// Helpers shared by the Vulkan tests, which hold the Vulkan backend to the CPU reference
// renderer and to the CPU physics (docs/vulkan.md). Every test that needs a device skips
// where none exists (REQUIRE_DEVICE).
#pragma once

#include "cpu/cpu_renderer.h"
#include "image/film.h"
#include "scene/scene.h"
#include "vulkan/context.h"
#include "vulkan/vulkan_renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace bendray::test {

inline std::string scenePath(const char* name) {
  return std::string(BENDRAY_SOURCE_DIR) + "/scenes/validation/" + name;
}

inline bool haveDevice() {
  for (const vk::DeviceInfo& d : vk::listDevices())
    if (d.suitable && d.float64) return true;
  return false;
}

#define REQUIRE_DEVICE()              \
  if (!::bendray::test::haveDevice()) \
  GTEST_SKIP() << "no Vulkan 1.2 device with shaderFloat64 and shaderInt64"

// Options with the validation layer on (its errors and warnings are counted).
inline VulkanOptions validated() {
  VulkanOptions o;
  o.validation = true;
  return o;
}

struct Comparison {
  double fateOrIdMismatch = 0;  // fraction of pixels
  double meanEscapeError = 0;   // pixels, over pixels escaped in both
  int escapedBoth = 0;
};

inline Comparison compare(const Film& cpu, const Film& gpu, double pixelAngle) {
  Comparison c;
  int mismatch = 0;
  double sum = 0;
  for (int j = 0; j < cpu.height(); ++j)
    for (int i = 0; i < cpu.width(); ++i) {
      const PixelResult a = cpu.get(i, j), b = gpu.get(i, j);
      if (a.fate != b.fate || a.id != b.id) ++mismatch;
      if (a.fate == Fate::Escaped && b.fate == Fate::Escaped) {
        const double cosAngle =
            std::clamp(glm::dot(glm::normalize(a.escape), glm::normalize(b.escape)), -1.0, 1.0);
        sum += std::acos(cosAngle) / pixelAngle;
        ++c.escapedBoth;
      }
    }
  c.fateOrIdMismatch = static_cast<double>(mismatch) / static_cast<double>(cpu.pixelCount());
  c.meanEscapeError = c.escapedBoth ? sum / c.escapedBoth : 0;
  return c;
}

inline Film cpuReference(const Scene& scene) {
  CpuRenderer cpu(scene);
  RenderOptions ro;
  ro.quiet = true;
  return cpu.render(ro);
}

inline double colorSum(const PixelResult& p) { return p.color.x + p.color.y + p.color.z; }

}  // namespace bendray::test
