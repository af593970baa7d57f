// Light from matter on the Vulkan backend against the CPU reference on the emission
// scenes (scenes/emission/, the paper's disk figures with physical emission): the
// redshift channel per pixel where both met the same thing (p99 relative <= 1e-4), the
// disk radius (p99 relative <= 1e-3), and the colour (mean relative difference <= 0.5 %,
// over the image; 1 % over the sky alone).
// The disk radius follows the hit point, whose fp32 march differs from the fp64 reference
// by the GpuVsCpu hit error: 2.4e-4 and 2.8e-4 relative (about 0.02 px) on the paper's
// figures, whose camera is 30 M from a hole in a 40-degree view, 5e-5 on the others, all
// measured on lavapipe at this size. The redshift, a slow function of the radius and the
// photon's direction, stays under 4e-5 on every scene.
#include "cpu/cpu_renderer.h"
#include "loader/scene_loader.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace bendray {
namespace {

using test::validated;

struct EmissionGpuVsCpu : ::testing::TestWithParam<const char*> {};

TEST_P(EmissionGpuVsCpu, RedshiftAndColourMatchTheReference) {
  REQUIRE_DEVICE();
  Scene scene = loadScene(std::string(BENDRAY_SOURCE_DIR) + "/scenes/" + GetParam());
  scene.render.width = 96;
  scene.render.height = 54;
  CpuRenderer cpu(scene);
  RenderOptions ro;
  ro.quiet = true;
  const Film reference = cpu.render(ro);
  VulkanRenderer gpu(scene, validated());
  const Film test = gpu.render();
  ASSERT_EQ(test.width(), reference.width());

  std::vector<double> redshift, radius;
  double colourDiff = 0, colourSum = 0, skyDiff = 0, skySum = 0;
  int same = 0, disk = 0;
  for (int j = 0; j < reference.height(); ++j)
    for (int i = 0; i < reference.width(); ++i) {
      if (reference.at(Aov::Fate, i, j) != test.at(Aov::Fate, i, j) ||
          reference.at(Aov::Id, i, j) != test.at(Aov::Id, i, j))
        continue;
      ++same;
      const double g = reference.at(Aov::Redshift, i, j);
      if (g > 0) redshift.push_back(std::abs(test.at(Aov::Redshift, i, j) / g - 1.0));
      const double r = reference.at(Aov::DiskRadius, i, j);
      if (r > 0) {
        ++disk;
        radius.push_back(std::abs(test.at(Aov::DiskRadius, i, j) / r - 1.0));
      }
      const bool sky = reference.at(Aov::Fate, i, j) == static_cast<float>(Fate::Escaped);
      for (const Aov c : {Aov::R, Aov::G, Aov::B}) {
        const double d = std::abs(test.at(c, i, j) - reference.at(c, i, j));
        colourDiff += d;
        colourSum += std::abs(reference.at(c, i, j));
        if (sky) {
          skyDiff += d;
          skySum += std::abs(reference.at(c, i, j));
        }
      }
    }
  const int pixels = reference.width() * reference.height();
  EXPECT_GE(same, 0.99 * pixels) << GetParam();
  EXPECT_GT(disk, 200) << GetParam();
  ASSERT_FALSE(redshift.empty());
  const auto p99 = [](std::vector<double>& v) {
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(0.99 * static_cast<double>(v.size() - 1))];
  };
  const double redshiftP99 = p99(redshift), radiusP99 = p99(radius);
  EXPECT_LE(redshiftP99, 1e-4) << GetParam();
  EXPECT_LE(radiusP99, 1e-3) << GetParam();
  const double colour = colourDiff / std::max(colourSum, 1e-30);
  EXPECT_LE(colour, 0.005) << GetParam();
  // The sky alone (its Doppler shift, background.doppler), where it carries light: 1 %
  // (measured: 0.43 % on the paper's disk figure, whose stars near the shadow's edge move
  // by a fraction of a pixel; 0.05 % on the Doppler-shifted sky; 68 % with the GPU's
  // shift left out).
  const double skyColour = skyDiff / std::max(skySum, 1e-30);
  if (skySum > 0) {
    EXPECT_LE(skyColour, 0.01) << GetParam();
  }
  EXPECT_EQ(gpu.context().validationErrors(), 0);
  std::printf(
      "%s: redshift p99 %.3g, median %.3g; disk radius p99 %.3g; colour %.4f %%, sky %.4f %%\n",
      GetParam(), redshiftP99, redshift[redshift.size() / 2], radiusP99, 100 * colour,
      100 * skyColour);
}

INSTANTIATE_TEST_SUITE_P(EmissionScenes, EmissionGpuVsCpu,
                         ::testing::Values("emission/luminet_disk.toml",
                                           "emission/interstellar_kerr.toml",
                                           "paper/fig2_disk_gr_page_thorne.toml",
                                           "paper/fig8_schwarzschild_reference_blackbody.toml",
                                           "emission/infall_doppler_sky.toml",
                                           "bench/kerr_disk_page_thorne.toml"));

}  // namespace
}  // namespace bendray
