// Rays that resume across dispatches (docs/vulkan.md, "Rays that resume"): a ray's whole
// state is saved where a dispatch's pass budget ends it and restored by the next, so the
// image does not depend on the budget, and no device limit (lavapipe's loop cap) bounds
// how many steps a ray takes: only integrator.max_steps does.
#include "loader/scene_loader.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

namespace bendray {
namespace {

using test::colorSum;
using test::compare;
using test::Comparison;
using test::validated;

std::string scene(const char* rel) { return test::sourceDir() + "/scenes/" + rel; }

Film renderWith(const Scene& s, int passes, VulkanStats& stats, int capacity = 0) {
  VulkanOptions o = validated();
  o.passesPerDispatch = passes;
  o.rayCapacity = capacity;
  VulkanRenderer gpu(s, o);
  Film film = gpu.render(&stats);
  EXPECT_EQ(stats.validationErrors + stats.validationWarnings, 0);
  for (const auto& m : gpu.context().validationMessages()) ADD_FAILURE() << m;
  return film;
}

// Every walk suspended and resumed every 3 passes, over bands of 8 rows (12 x 8 slots),
// with 2 samples a pixel and a path of mirrors, diffuse walls, shadow
// geodesics and a hole: the image of rays that each ran to their end in one dispatch, bit
// for bit in fates, ids, steps, hit points and escape directions, and the colour to float
// rounding. A field that saveRay and loadRay disagree on breaks it.
TEST(GpuResume, SuspendingEveryPassGivesTheImageOfOneDispatch) {
  REQUIRE_DEVICE();
  const Scene s = loadScene(scene("paper/fig3_cornell_hole_gr.toml"),
                            {"render.width=12", "render.height=10", "render.samples=2"});
  VulkanStats whole, each;
  const Film a = renderWith(s, -1, whole), b = renderWith(s, 3, each, 12 * 8);
  EXPECT_EQ(whole.resumes, 0);
  EXPECT_EQ(whole.passBudget, 0);
  EXPECT_EQ(each.passBudget, 3);
  EXPECT_GT(each.resumes, 30);  // a third of the longest path's passes, in each of two bands
  std::printf("every 3 passes: %d resuming dispatches, %lld rays resumed\n", each.resumes,
              static_cast<long long>(each.resumedRays));
  EXPECT_EQ(each.steps, whole.steps);
  EXPECT_EQ(each.queries, whole.queries);
  EXPECT_EQ(each.rejected, whole.rejected);
  EXPECT_EQ(each.stepsInside, whole.stepsInside);
  double worst = 0, lit = 0;
  for (int j = 0; j < a.height(); ++j)
    for (int i = 0; i < a.width(); ++i) {
      const PixelResult p = a.get(i, j), q = b.get(i, j);
      ASSERT_EQ(p.fate, q.fate) << i << "," << j;
      ASSERT_EQ(p.id, q.id) << i << "," << j;
      ASSERT_EQ(p.steps, q.steps) << i << "," << j;
      ASSERT_EQ(p.hit, q.hit) << i << "," << j;
      ASSERT_EQ(p.escape, q.escape) << i << "," << j;
      ASSERT_EQ(p.constraint, q.constraint) << i << "," << j;
      worst = std::max(worst, std::abs(colorSum(p) - colorSum(q)) / (colorSum(p) + 1e-3));
      lit += colorSum(p);
    }
  EXPECT_GT(lit, 0.0);
  EXPECT_LT(worst, 1e-6);
}

// Light from matter across suspensions: a blackbody Page-Thorne disk round a spinning
// hole, seen by a camera falling in, suspended every 3 passes. The redshift and
// disk radius a ray carries from its camera to its hit (and the observer's ratio Path
// keeps) are saved and restored with it: both channels and the colour are those of one
// dispatch, bit for bit. A field of the light left out of saveRay or loadRay breaks it.
TEST(GpuResume, TheLightFromMatterSurvivesSuspension) {
  REQUIRE_DEVICE();
  const Scene s = loadScene(scene("emission/interstellar_kerr.toml"),
                            {"render.width=16", "render.height=9", "camera.observer=\"infall\""});
  VulkanStats whole, each;
  const Film a = renderWith(s, -1, whole), b = renderWith(s, 3, each, 16 * 4);
  EXPECT_GT(each.resumes, 10);
  int disk = 0;
  for (int j = 0; j < a.height(); ++j)
    for (int i = 0; i < a.width(); ++i) {
      for (const Aov c : {Aov::Fate, Aov::Redshift, Aov::DiskRadius, Aov::R, Aov::G, Aov::B})
        ASSERT_EQ(a.at(c, i, j), b.at(c, i, j)) << i << "," << j;
      if (a.at(Aov::DiskRadius, i, j) > 0) ++disk;
    }
  EXPECT_GT(disk, 10);
}

struct Resumed {
  Comparison c;
  VulkanStats stats;
  double mostSteps = 0;  // the CPU's longest ray
};

Resumed againstTheCpu(const Scene& s) {
  CpuRenderer cpu(s);
  RenderOptions ro;
  ro.quiet = true;
  const Film reference = cpu.render(ro);
  Resumed r;
  const Film film = renderWith(s, 0, r.stats);
  r.c = compare(reference, film, cpu.camera().pixelAngle(), s.camera.position);
  for (int j = 0; j < reference.height(); ++j)
    for (int i = 0; i < reference.width(); ++i)
      r.mostSteps = std::max(r.mostSteps, reference.get(i, j).steps);
  return r;
}

// A near-extremal Kerr hole edge-on from 1000 M through a 1 degree field (the rays near
// the shadow's edge take thousands of steps; rendered in one invocation each, lavapipe's
// loop cap cut 43,664 of 512 x 512 pixels and 14.3 % had another fate than the CPU's):
// with the default pass budget the fates are the CPU's, in fp32 and in fp64, and no pixel
// is cut short. fp64 at 16 x 16 (lavapipe's fp64 at 1e-9 is slow: 32 x 32 took 260 s),
// the same field of view.
TEST(GpuResume, NearExtremalKerrMatchesTheCpu) {
  REQUIRE_DEVICE();
  for (const char* precision : {"fp32", "fp64"}) {
    std::vector<std::string> set = {std::string("vulkan.precision=") + precision};
    const bool fp64 = std::string(precision) == "fp64";
    if (fp64) set.insert(set.end(), {"render.width=16", "render.height=16"});
    const Scene s = loadScene(scene("stress/kerr_near_extremal.toml"), set);
    const Resumed r = againstTheCpu(s);
    std::printf(
        "near-extremal Kerr, %s: %d of %d pixels differ in fate, escape p99 %.4f px, CPU's "
        "longest ray %.0f steps, %d resuming dispatches (%lld rays), %.1f ms\n",
        precision, r.c.mismatchedPixels, s.render.width * s.render.height, r.c.p99EscapeError,
        r.mostSteps, r.stats.resumes, static_cast<long long>(r.stats.resumedRays), r.stats.gpuMs);
    EXPECT_GT(r.mostSteps, fp64 ? 1000 : 2000) << "the scene has long rays";
    EXPECT_LE(r.c.fateOrIdMismatch, 0.001) << precision;
    EXPECT_EQ(r.stats.loopCapPixels, 0) << precision;
    EXPECT_EQ(r.stats.fates[static_cast<int>(Fate::BudgetExhausted)], 0) << precision;
    EXPECT_GT(r.stats.resumes, 0) << precision;
  }
}

// Uniform marching of a Kerr hole and its disk from 40 M (every ray about a thousand
// fixed steps; in one invocation each lavapipe cut them and 95 % of the pixels were off
// the CPU's): the fates are the CPU's.
TEST(GpuResume, UniformMarchingFrom40MMatchesTheCpu) {
  REQUIRE_DEVICE();
  for (const char* precision : {"fp32", "fp64"}) {
    std::vector<std::string> set = {std::string("vulkan.precision=") + precision};
    if (std::string(precision) == "fp64")
      set.insert(set.end(), {"render.width=32", "render.height=24"});
    const Scene s = loadScene(scene("stress/kerr_uniform_r40.toml"), set);
    const Resumed r = againstTheCpu(s);
    std::printf(
        "uniform Kerr from 40 M, %s: %d of %d pixels differ in fate or id, %lld steps, %d "
        "resuming dispatches, %.1f ms\n",
        precision, r.c.mismatchedPixels, s.render.width * s.render.height,
        static_cast<long long>(r.stats.steps), r.stats.resumes, r.stats.gpuMs);
    EXPECT_LE(r.c.fateOrIdMismatch, 0.001) << precision;
    EXPECT_EQ(r.stats.loopCapPixels, 0) << precision;
    EXPECT_EQ(r.stats.fates[static_cast<int>(Fate::BudgetExhausted)], 0) << precision;
    EXPECT_GT(r.stats.steps, 500 * s.render.width * s.render.height) << "long uniform rays";
  }
}

}  // namespace
}  // namespace bendray
