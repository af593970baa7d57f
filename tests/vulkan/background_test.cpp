// The GPU's backgrounds (star field, equirectangular sky) against the CPU's.
#include "../scene/scene_test_util.h"
#include "loader/scene_loader.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

namespace bendray {
namespace {

using test::colorSum;
using test::cpuReference;
using test::scenePath;
using test::validated;

// The star field on the GPU sums the CPU's stars (uploaded) with the same kernels: escaped
// pixels carry the same radiance up to float rounding and the escape-direction error.
TEST(GpuBackground, StarsMatchTheCpu) {
  REQUIRE_DEVICE();
  Scene scene = loadScene(scenePath("schwarzschild_checker.toml"));
  scene.background.type = BackgroundKind::Stars;
  scene.background.starDensity = 40;
  scene.background.intensity = 1;
  scene.render.width = 96;
  scene.render.height = 72;
  const Film reference = cpuReference(scene);
  VulkanRenderer gpu(scene, validated());
  const Film test = gpu.render();
  double sumRef = 0, sumDiff = 0;
  int lit = 0;
  for (int j = 0; j < reference.height(); ++j)
    for (int i = 0; i < reference.width(); ++i) {
      const PixelResult a = reference.get(i, j), b = test.get(i, j);
      if (a.fate != Fate::Escaped || b.fate != Fate::Escaped) continue;
      const double ya = colorSum(a), yb = colorSum(b);
      sumRef += ya;
      sumDiff += std::abs(ya - yb);
      if (ya > 1e-3 * (sumRef + 1e-30)) ++lit;
    }
  std::printf("stars: %d lit pixels, relative radiance difference %.2e\n", lit, sumDiff / sumRef);
  ASSERT_GT(sumRef, 0.0);
  EXPECT_GT(lit, 20);                                                     // many pixels see a star
  EXPECT_LE(sumDiff / sumRef, 1.6e-3) << "relative radiance difference";  // 4.1e-4 on lavapipe
  EXPECT_EQ(gpu.context().validationErrors() + gpu.context().validationWarnings(), 0);
}

// An equirectangular sky (a sampled image on the GPU, OpenImageIO's filtered texture on the
// CPU) seen past a hole, turned by background.rotation: escaped pixels carry the CPU's
// radiance. The map's colours change with longitude and latitude on every axis, so a
// swapped, mirrored or unrotated lookup, or a texel off by a row, is far outside the bound.
TEST(GpuBackground, ImageSkyMatchesTheCpu) {
  REQUIRE_DEVICE();
  test::TempDir dir;
  const auto file = dir.path() / "sky.exr";
  constexpr int kW = 256, kH = 128;
  std::vector<float> texels(static_cast<std::size_t>(kW) * kH * 3);
  for (int j = 0; j < kH; ++j)
    for (int i = 0; i < kW; ++i) {
      const double phi = 2 * kPi * (i + 0.5) / kW, theta = kPi * (j + 0.5) / kH;
      float* t = &texels[(static_cast<std::size_t>(j) * kW + i) * 3];
      t[0] = static_cast<float>(1.0 + 0.8 * std::cos(phi));
      t[1] = static_cast<float>(1.0 + 0.8 * std::sin(phi) * std::sin(theta));
      t[2] = static_cast<float>(0.2 + theta);
    }
  auto out = OIIO::ImageOutput::create(file.string());
  ASSERT_TRUE(out);
  ASSERT_TRUE(out->open(file.string(), OIIO::ImageSpec(kW, kH, 3, OIIO::TypeDesc::FLOAT)) &&
              out->write_image(OIIO::TypeDesc::FLOAT, texels.data()) && out->close())
      << out->geterror();
  Scene scene = loadScene(scenePath("schwarzschild_checker.toml"));
  scene.background = BackgroundSettings{};
  scene.background.type = BackgroundKind::Image;
  scene.background.path = file;
  scene.background.rotation = 40;
  scene.background.intensity = 2;
  scene.render.width = 96;
  scene.render.height = 72;
  const Film reference = cpuReference(scene);
  VulkanRenderer gpu(scene, validated());
  const Film test = gpu.render();
  double sumRef = 0, sumDiff = 0, worst = 0;
  int escaped = 0;
  for (int j = 0; j < reference.height(); ++j)
    for (int i = 0; i < reference.width(); ++i) {
      const PixelResult a = reference.get(i, j), b = test.get(i, j);
      if (a.fate != Fate::Escaped || b.fate != Fate::Escaped) continue;
      ++escaped;
      for (int k = 0; k < 3; ++k) {
        sumRef += a.color[k];
        sumDiff += std::abs(a.color[k] - b.color[k]);
        worst = std::max(worst, std::abs(a.color[k] - b.color[k]) / a.color[k]);
      }
    }
  std::printf("image sky: %d escaped pixels, relative radiance difference mean %.2e, worst %.2e\n",
              escaped, sumDiff / sumRef, worst);
  ASSERT_GT(escaped, reference.width() * reference.height() / 2);
  EXPECT_LE(sumDiff / sumRef, 5e-5);  // 1.4e-5 on lavapipe
  EXPECT_LE(worst, 6e-3);             // 1.6e-3
  EXPECT_EQ(gpu.context().validationErrors() + gpu.context().validationWarnings(), 0);
}

}  // namespace
}  // namespace bendray
