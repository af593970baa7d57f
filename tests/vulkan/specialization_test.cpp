// The render kernel's specialization constants (kernels/scene_constants.glsl, docs/vulkan.md
// "Specialization"): the values the host fixes for a scene, and the specialized kernel
// drawing the image of the kernel that reads the same switches from its parameters.
#include "loader/scene_loader.h"
#include "vulkan/gpu_scene_builder.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <shared/gpu_scene.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace bendray {
namespace {

using test::sourceDir;
using test::validated;

Scene sceneOf(const std::string& file, std::vector<std::string> overrides) {
  overrides.push_back("render.width=32");
  overrides.push_back("render.height=18");
  return loadScene(sourceDir() + "/scenes/" + file, overrides);
}

std::vector<std::int32_t> constantsOf(const std::string& file,
                                      const std::vector<std::string>& overrides = {}) {
  return kernelSpecialization(buildGpuScene(makeRenderSetup(sceneOf(file, overrides))).params);
}

// BR_SPEC_* in order: model, mode, adaptive (dopri5 inside regions), mass count, background.
TEST(GpuSpecialization, FixesTheModelModeIntegratorMassCountAndBackground) {
  ASSERT_EQ(BR_SPEC_COUNT, 5);
  EXPECT_EQ(constantsOf("validation/kerr_disk.toml"),
            (std::vector<std::int32_t>{BR_MODEL_KERR_SCHILD, BR_MODE_ADAPTIVE, 1, 1,
                                       BR_BACKGROUND_CHECKER}));
  EXPECT_EQ(constantsOf("validation/kerr_disk.toml", {"vulkan.mode=uniform"}),
            (std::vector<std::int32_t>{BR_MODEL_KERR_SCHILD, BR_MODE_UNIFORM, 0, 1,
                                       BR_BACKGROUND_CHECKER}));
  EXPECT_EQ(constantsOf("validation/kerr_disk.toml", {"integrator.method=rk4"}),
            (std::vector<std::int32_t>{BR_MODEL_KERR_SCHILD, BR_MODE_ADAPTIVE, 0, 1,
                                       BR_BACKGROUND_CHECKER}));
  EXPECT_EQ(
      constantsOf("paper/fig5_three_holes.toml"),
      (std::vector<std::int32_t>{BR_MODEL_NEWTONIAN, BR_MODE_ADAPTIVE, 1, 3, BR_BACKGROUND_IMAGE}));
  EXPECT_EQ(
      constantsOf("paper/fig2_disk_newtonian.toml"),
      (std::vector<std::int32_t>{BR_MODEL_NEWTONIAN, BR_MODE_ADAPTIVE, 1, 1, BR_BACKGROUND_STARS}));
  EXPECT_EQ(
      constantsOf("validation/flat_hits.toml"),
      (std::vector<std::int32_t>{BR_MODEL_FLAT, BR_MODE_ADAPTIVE, 1, 0, BR_BACKGROUND_COLOR}));
}

struct Case {
  const char* file;
  std::vector<std::string> overrides;
};

// Every switch the constants fix, on and off: each scene's image from the specialized
// kernel is the generic kernel's, the same fates and steps in every pixel and the same
// values to float rounding (the driver's compiler may fuse a multiply and an add
// differently once the branches around them are gone). A constant the host got wrong (a
// mass count, a mode, the integrator) draws another image and fails this.
TEST(GpuSpecialization, TheSpecializedKernelDrawsTheGenericKernelsImage) {
  REQUIRE_DEVICE();
  const std::vector<Case> cases = {
      {"validation/kerr_disk.toml", {}},
      {"validation/kerr_disk.toml", {"vulkan.mode=uniform", "vulkan.uniform_step=0.05"}},
      {"validation/kerr_disk.toml", {"integrator.method=rk4", "integrator.step=0.05"}},
      {"paper/fig5_three_holes.toml", {}},
      {"validation/flat_hits.toml", {}},
  };
  for (const Case& c : cases) {
    std::string label = c.file;
    for (const std::string& o : c.overrides) label += " " + o;
    SCOPED_TRACE(label);
    const Scene scene = sceneOf(c.file, c.overrides);
    VulkanOptions generic = validated();
    generic.specialize = false;
    VulkanStats gs, ss;
    const Film g = VulkanRenderer(scene, generic).render(&gs);
    const Film s = VulkanRenderer(scene, validated()).render(&ss);
    EXPECT_EQ(ss.validationErrors, 0);
    EXPECT_EQ(ss.validationWarnings, 0);
    EXPECT_GT(gs.steps + gs.queries, 0);
    int fates = 0, steps = 0;
    double color = 0, direction = 0;
    for (int j = 0; j < g.height(); ++j)
      for (int i = 0; i < g.width(); ++i) {
        fates += g.at(Aov::Fate, i, j) != s.at(Aov::Fate, i, j);
        steps += g.at(Aov::Steps, i, j) != s.at(Aov::Steps, i, j);
        for (Aov a : {Aov::R, Aov::G, Aov::B})
          color = std::max(color, static_cast<double>(std::abs(g.at(a, i, j) - s.at(a, i, j))));
        for (Aov a : {Aov::EscapeX, Aov::EscapeY, Aov::EscapeZ})
          direction =
              std::max(direction, static_cast<double>(std::abs(g.at(a, i, j) - s.at(a, i, j))));
      }
    EXPECT_EQ(fates, 0);
    EXPECT_EQ(steps, 0);
    EXPECT_LE(color, 1e-4);
    EXPECT_LE(direction, 1e-5);
  }
}

}  // namespace
}  // namespace bendray
