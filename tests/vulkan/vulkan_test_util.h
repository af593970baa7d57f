// Helpers shared by the Vulkan tests, which hold the Vulkan backend to the CPU reference
// renderer and to the CPU physics (docs/vulkan.md). A test that needs a device skips only
// where none exists at all, as `bendray info` reports (REQUIRE_DEVICE); on a device that
// lacks a feature the test needs, or fails in any other way, the test fails.
#pragma once

#include "cpu/cpu_renderer.h"
#include "image/film.h"
#include "scene/scene.h"
#include "vulkan/context.h"
#include "vulkan/vulkan_renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

namespace bendray::test {

// The source tree and the bendray binary: where the build put them, unless the
// environment's BENDRAY_SOURCE_DIR and BENDRAY_BINARY say otherwise (test_vulkan carried to
// another machine, tools/gpu_bench.sh).
inline std::string sourceDir() {
  const char* dir = std::getenv("BENDRAY_SOURCE_DIR");
  return dir && *dir ? dir : BENDRAY_SOURCE_DIR;
}
inline std::string bendrayBinary() {
  const char* binary = std::getenv("BENDRAY_BINARY");
  return binary && *binary ? binary : BENDRAY_BINARY;
}

// An environment variable as it was, put back when this goes out of scope.
class SavedEnvironment {
 public:
  explicit SavedEnvironment(const char* name) : name_(name) {
    const char* value = std::getenv(name);
    had_ = value != nullptr;
    if (had_) value_ = value;
  }
  ~SavedEnvironment() {
    if (had_) setenv(name_, value_.c_str(), 1);
    else unsetenv(name_);
  }
  SavedEnvironment(const SavedEnvironment&) = delete;
  SavedEnvironment& operator=(const SavedEnvironment&) = delete;

 private:
  const char* name_;
  bool had_ = false;
  std::string value_;
};

inline std::string scenePath(const char* name) {
  return sourceDir() + "/scenes/validation/" + name;
}

// Whether any Vulkan device exists (what `bendray info` lists), suitable or not.
inline bool haveDevice() { return !vk::listDevices().empty(); }

#define REQUIRE_DEVICE() \
  if (!::bendray::test::haveDevice()) GTEST_SKIP() << "bendray info lists no Vulkan device"

// Options with the validation layer on (its errors and warnings are counted).
inline VulkanOptions validated() {
  VulkanOptions o;
  o.validation = true;
  return o;
}

struct Comparison {
  double fateOrIdMismatch = 0;  // fraction of pixels
  int mismatchedPixels = 0;     // their number
  double meanEscapeError = 0;   // pixels, over pixels escaped in both
  double p99EscapeError = 0;    // pixels, the 99th percentile over the same
  int escapedBoth = 0;
  // The distance between the two hit points over the pixel's footprint there (the
  // distance from the camera times the pixel angle), over pixels that hit the same object.
  double p99HitError = 0;  // pixels
  double maxHitError = 0;  // pixels
  int hitBoth = 0;
};

// The q-quantile of v for q in (0, 1] (nearest rank: the ceil(q n)-th smallest; 0 when empty).
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const double rank = std::ceil(q * static_cast<double>(v.size()));
  const std::size_t k = std::clamp<std::size_t>(static_cast<std::size_t>(rank), 1, v.size()) - 1;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// The GPU's film against the CPU's. camera: the camera's position, for hit points in pixels.
inline Comparison compare(const Film& cpu, const Film& gpu, double pixelAngle,
                          dvec3 camera = dvec3(0)) {
  Comparison c;
  std::vector<double> escape, hit;
  for (int j = 0; j < cpu.height(); ++j)
    for (int i = 0; i < cpu.width(); ++i) {
      const PixelResult a = cpu.get(i, j), b = gpu.get(i, j);
      if (a.fate != b.fate || a.id != b.id) ++c.mismatchedPixels;
      if (a.fate == Fate::Escaped && b.fate == Fate::Escaped) {
        const double cosAngle =
            std::clamp(glm::dot(glm::normalize(a.escape), glm::normalize(b.escape)), -1.0, 1.0);
        escape.push_back(std::acos(cosAngle) / pixelAngle);
      }
      if (a.fate == Fate::Hit && b.fate == Fate::Hit && a.id == b.id) {
        const double footprint = glm::length(a.hit - camera) * pixelAngle;
        hit.push_back(glm::length(a.hit - b.hit) / footprint);
      }
    }
  c.fateOrIdMismatch =
      static_cast<double>(c.mismatchedPixels) / static_cast<double>(cpu.pixelCount());
  c.escapedBoth = static_cast<int>(escape.size());
  double sum = 0;
  for (double e : escape) sum += e;
  c.meanEscapeError = c.escapedBoth ? sum / c.escapedBoth : 0;
  c.p99EscapeError = quantile(escape, 0.99);
  c.hitBoth = static_cast<int>(hit.size());
  c.p99HitError = quantile(hit, 0.99);
  for (double h : hit) c.maxHitError = std::max(c.maxHitError, h);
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
