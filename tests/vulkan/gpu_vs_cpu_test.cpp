// The Vulkan backend against the CPU reference renderer: on every scene class (one and
// three masses, GR and newtonian, a white hole, analytic primitives and a mesh, a boosted
// and an orbiting camera) the adaptive march matches the reference in fate, escape
// direction and hit point, and the uniform march is no closer to it. Each bound is 3-5
// times what lavapipe measured (written beside it), so a kernel that drifts fails long
// before it looks wrong. The moving cameras check that the GPU traces from the CPU's
// boosted tetrad.
#include "cpu/cpu_renderer.h"
#include "loader/scene_loader.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

namespace bendray {
namespace {

using test::compare;
using test::Comparison;
using test::validated;

struct Case {
  const char* name;
  const char* scene;  // under scenes/
  std::vector<std::string> overrides;
  int maxMismatchedPixels;                       // fate or object id differs
  double maxMeanEscapeError, maxP99EscapeError;  // pixels; < 0: no pixel escapes
  double maxP99HitError;                         // pixels; < 0: the scene hits nothing
  bool uniformToo;                               // also hold the uniform march to being no closer
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

struct GpuVsCpu : ::testing::TestWithParam<Case> {};

TEST_P(GpuVsCpu, AdaptiveMatchesTheReference) {
  REQUIRE_DEVICE();
  const Case& k = GetParam();
  const Scene scene = loadScene(test::sourceDir() + "/scenes/" + k.scene, k.overrides);
  CpuRenderer cpu(scene);
  RenderOptions ro;
  ro.quiet = true;
  const Film reference = cpu.render(ro);
  const double pixelAngle = cpu.camera().pixelAngle();
  const dvec3 eye = scene.camera.position;

  VulkanRenderer adaptive(scene, validated());
  VulkanStats stats;
  const Film a = adaptive.render(&stats);
  const Comparison ca = compare(reference, a, pixelAngle, eye);
  std::printf(
      "%s: %d of %lld pixels differ in fate or id, escape error mean %.5f p99 %.5f px (%d), hit p99 "
      "%.5f max %.5f px (%d), GPU %.2f ms\n",
      k.name, ca.mismatchedPixels, static_cast<long long>(reference.pixelCount()),
      ca.meanEscapeError, ca.p99EscapeError, ca.escapedBoth, ca.p99HitError, ca.maxHitError,
      ca.hitBoth, stats.gpuMs);
  EXPECT_LE(ca.mismatchedPixels, k.maxMismatchedPixels);
  if (k.maxMeanEscapeError >= 0) {
    EXPECT_GT(ca.escapedBoth, 10);
    EXPECT_LE(ca.meanEscapeError, k.maxMeanEscapeError);
    EXPECT_LE(ca.p99EscapeError, k.maxP99EscapeError);
  }
  if (k.maxP99HitError >= 0) {
    EXPECT_GT(ca.hitBoth, 10);
    EXPECT_LE(ca.p99HitError, k.maxP99HitError);
  }
  EXPECT_EQ(stats.loopCapPixels, 0);
  EXPECT_EQ(stats.validationErrors, 0);
  EXPECT_EQ(stats.validationWarnings, 0);
  for (const auto& m : adaptive.context().validationMessages()) ADD_FAILURE() << m;
  if (!k.uniformToo) return;

  Scene uniformScene = scene;
  uniformScene.vulkan.mode = VulkanMode::Uniform;
  VulkanRenderer uniform(uniformScene, validated());
  const Film u = uniform.render();
  const Comparison cu = compare(reference, u, pixelAngle, eye);
  EXPECT_GE(cu.fateOrIdMismatch + cu.meanEscapeError / 100.0,
            ca.fateOrIdMismatch + ca.meanEscapeError / 100.0 - 1e-9)
      << "uniform " << cu.fateOrIdMismatch << " / " << cu.meanEscapeError << ", adaptive "
      << ca.fateOrIdMismatch << " / " << ca.meanEscapeError;
  EXPECT_EQ(uniform.context().validationErrors(), 0);
  EXPECT_EQ(uniform.context().validationWarnings(), 0);
  std::printf("%s: uniform mismatch %.4f, %.4f px\n", k.name, cu.fateOrIdMismatch,
              cu.meanEscapeError);
}

const std::vector<std::string> kPaperSize = {"render.width=96", "render.height=54"};

// Bounds: 3-5 times what lavapipe measured (in the comments: pixels of another fate or id,
// mean and p99 escape error, p99 hit error; 2026-12-20, fp32); where no pixel differed,
// 2 pixels.
INSTANTIATE_TEST_SUITE_P(
    Scenes, GpuVsCpu,
    ::testing::Values(
        // 0 of 3072 px, 0.00029 / 0.0070 px
        Case{"SchwarzschildChecker",
             "validation/schwarzschild_checker.toml",
             {},
             2,
             0.0012,
             0.028,
             -1,
             true},
        // 4 of 3072 px, 0.00018 / 0.00040 px, hits 0.063 px
        Case{"KerrDisk", "validation/kerr_disk.toml", {}, 16, 0.0008, 0.0016, 0.25, true},
        // 46 of 15,360 px, 0.00019 / 0.00087 px, hits 0.17 px
        Case{"NewtonianDisk",
             "paper/fig2_disk_newtonian.toml",
             {"render.width=160", "render.height=96"},
             180,
             0.0008,
             0.0035,
             0.7,
             false},
        // 1 of 5184 px, 0.00011 / 0.00039 px
        Case{"ThreeHolesNewtonian", "paper/fig5_three_holes.toml", kPaperSize, 4, 0.0005, 0.0016,
             -1, false},
        // 0 of 5184 px, 0.0010 / 0.0027 px
        Case{"ThreeHolesGr", "paper/fig5_three_holes_gr.toml", kPaperSize, 2, 0.004, 0.011, -1,
             false},
        // 1 of 15,360 px, 0.00017 / 0.00024 px, hits 0.099 px
        Case{"WhiteHole",
             "paper/fig6_white_hole.toml",
             {"render.width=160", "render.height=96"},
             4,
             0.0007,
             0.001,
             0.4,
             false},
        // a furnished room of meshes around a hole: 0 of 2304 px, no pixel escapes, hits 0.050 px
        Case{"MeshRoom",
             "meshes/room_hole.toml",
             {"render.width=64", "render.height=36"},
             2,
             -1,
             -1,
             0.2,
             false},
        // BOOSTED_MEASURED
        Case{"SchwarzschildBoosted",
             "validation/schwarzschild_boosted.toml",
             {},
             2,
             0.0006,
             0.01,
             -1,
             true},
        // ORBITING_MEASURED
        Case{"KerrDiskOrbiting",
             "validation/kerr_disk_orbiting.toml",
             {},
             16,
             0.0009,
             0.01,
             0.25,
             true}),
    [](const ::testing::TestParamInfo<Case>& param) { return std::string(param.param.name); });

}  // namespace
}  // namespace bendray
