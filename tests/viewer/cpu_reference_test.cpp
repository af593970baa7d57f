// Comparing the viewer's view with the CPU reference (docs/viewer.md, "Comparing with the
// CPU"): the view's Vulkan film and the CPU film of the same camera and size agree within
// `compare`'s tolerances, a CPU film of a camera turned by two pixels does not, the
// difference map colours each case, and a background reference is cancelled between tiles.
#include "viewer/cpu_reference.h"
#include "core/error.h"
#include "loader/scene_loader.h"
#include "viewer/display.h"
#include "vulkan/vulkan_renderer.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

using namespace bendray;
using namespace std::chrono_literals;

namespace {

Scene demo(int width, int height) {
  return loadScene(
      std::string(BENDRAY_SOURCE_DIR) + "/scenes/demo.toml",
      {"render.width=" + std::to_string(width), "render.height=" + std::to_string(height)});
}

CameraSettings movedCamera(const Scene& scene) {
  CameraSettings c = scene.camera;
  c.position = {6, 4, -25};
  c.fov = 50;
  return c;
}

}  // namespace

TEST(CpuReference, SizesKeepTheFramesAspect) {
  EXPECT_EQ(compareWidth(90, 1920, 1080), 160);
  EXPECT_EQ(compareWidth(27, 96, 54), 48);
  EXPECT_EQ(compareWidth(90, 100, 100), 90);
  const Scene scene = demo(40, 24);
  const Scene view = viewScene(scene, movedCamera(scene), 48, 27);
  EXPECT_EQ(view.render.width, 48);
  EXPECT_EQ(view.render.height, 27);
  EXPECT_EQ(view.camera.position, dvec3(6, 4, -25));
  EXPECT_EQ(view.camera.fov, 50);
  EXPECT_EQ(view.objects.size(), scene.objects.size());
}

// The renderer built for the scene's own camera at 40x24, its view set to another camera
// at 48x27: the CPU reference of that camera and size agrees as `compare` counts it; the
// reference of the camera turned by about two pixels does not, so a comparison of the
// wrong view cannot pass.
TEST(CpuReference, TheViewAgreesWithTheCpuAndATurnedCameraDoesNot) {
  const Scene scene = demo(40, 24);
  VulkanRenderer renderer(scene);
  const Scene view = viewScene(scene, movedCamera(scene), 48, 27);
  const Film vulkan = renderVulkanView(renderer, view);
  ASSERT_EQ(vulkan.width(), 48);
  ASSERT_EQ(vulkan.height(), 27);
  const CompareResult r = compareWithReference(renderCpuReference(view), vulkan);
  EXPECT_EQ(r.pixels, 48 * 27);
  // Measured: 0 to 2 fates differ (silhouettes), escape and hit p99 under 0.05 px.
  EXPECT_LE(r.fateDisagreement, 0.005);
  ASSERT_GT(r.escapeErrorPixels.count, 300);
  EXPECT_LT(r.escapeErrorPixels.p99, 0.25);
  ASSERT_TRUE(r.hitMeasured) << r.hitNote;
  ASSERT_GT(r.hitErrorPixels.count, 20);
  EXPECT_LT(r.hitErrorPixels.p99, 0.25);
  EXPECT_NE(compareLine(r).find("48x27: fates "), std::string::npos) << compareLine(r);

  // Turned: the look_at 1.5 units aside at 26 units, 3.3 degrees, 1.8 pixels of 1.85 degrees.
  CameraSettings turned = view.camera;
  turned.lookAt.x += 1.5;
  const CompareResult wrong =
      compareWithReference(renderCpuReference(viewScene(scene, turned, 48, 27)), vulkan);
  EXPECT_GT(wrong.escapeErrorPixels.p50, 1.0);
  EXPECT_GT(wrong.fateMismatches, r.fateMismatches + 10);
}

TEST(CpuReference, DifferenceMapColoursEachCase) {
  CompareResult r;
  r.width = 6;
  r.height = 1;
  r.pixels = 6;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.disagreement = {1, 2, 0, 0, 0, 0};
  r.escapeErrorMap = {nan, nan, 0.0, 0.125, 0.5, nan};
  r.hitErrorMap = {nan, nan, nan, nan, nan, nan};
  DisplayFrame d;
  differenceDisplay(r, d);
  ASSERT_EQ(d.width, 6);
  ASSERT_EQ(d.bgra.size(), 24u);
  const auto rgb = [&](int k) {
    return std::array<std::uint8_t, 3>{d.bgra[k * 4 + 2], d.bgra[k * 4 + 1], d.bgra[k * 4]};
  };
  EXPECT_EQ(rgb(0), kFateDiffersColour);
  EXPECT_EQ(rgb(1), kIdDiffersColour);
  EXPECT_EQ(rgb(2), (std::array<std::uint8_t, 3>{0, 0, 0}));
  EXPECT_EQ(rgb(3), (std::array<std::uint8_t, 3>{128, 128, 128}));  // half the scale
  EXPECT_EQ(rgb(4), kAboveScaleColour);
  EXPECT_EQ(rgb(5), kNoErrorColour);
  // A hit error where no escape error is measured.
  r.hitErrorMap[5] = 0.25;
  differenceDisplay(r, d);
  EXPECT_EQ(rgb(5), (std::array<std::uint8_t, 3>{255, 255, 255}));
  EXPECT_EQ(d.bgra[23], 255);
}

// A background reference gives its outcome once; one cancelled soon after its start
// stops between tiles (the whole render takes tens of seconds), and gives none.
TEST(CpuReference, ABackgroundReferenceFinishesOrIsCancelledBetweenTiles) {
  const Scene scene = demo(40, 24);
  VulkanRenderer renderer(scene);
  const Scene small = viewScene(scene, movedCamera(scene), 32, 18);
  BackgroundReference job;
  job.start(small, renderVulkanView(renderer, small));
  std::optional<BackgroundReference::Outcome> out;
  for (int i = 0; i < 1200 && !out; ++i) {
    std::this_thread::sleep_for(50ms);
    out = job.take();
  }
  ASSERT_TRUE(out.has_value());
  ASSERT_TRUE(out->ok) << out->error;
  EXPECT_EQ(out->result.width, 32);
  EXPECT_EQ(out->camera.position, dvec3(6, 4, -25));
  EXPECT_LT(out->result.escapeErrorPixels.p99, 0.25);
  EXPECT_FALSE(job.take().has_value()) << "an outcome is handed over once";
  EXPECT_FALSE(job.running());

  // 640x360 at 16 samples: far longer than the wait below.
  Scene big = viewScene(scene, movedCamera(scene), 640, 360);
  big.render.samples = 16;
  Film blank(640, 360);
  job.start(big, blank);
  std::this_thread::sleep_for(300ms);
  EXPECT_TRUE(job.running());
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(job.cancel());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 5.0);
  EXPECT_FALSE(job.running());
  EXPECT_FALSE(job.take().has_value());
  EXPECT_FALSE(job.cancel()) << "nothing left to cancel";
}

// The renderer's view after a comparison took its pixels is the view before, pixel for
// pixel (the viewer traces it again once the compared view is read back).
TEST(CpuReference, TheViewAfterAComparisonIsTheViewBefore) {
  const Scene scene = demo(40, 24);
  VulkanRenderer renderer(scene);
  const CameraSettings camera = movedCamera(scene);
  const auto trace = [&]() {
    renderer.setView(camera, 64, 36, 2);
    for (int s = 0; s < 2; ++s) renderer.dispatchView(s, s + 1);
    return renderer.viewFilm(1.0);
  };
  const Film before = trace();
  CameraSettings other = camera;
  other.position = {0, 3, -30};
  renderVulkanView(renderer, viewScene(scene, other, 32, 18));
  const Film after = trace();
  double worst = 0;
  for (int j = 0; j < 36; ++j)
    for (int i = 0; i < 64; ++i)
      for (Aov a : {Aov::R, Aov::G, Aov::B, Aov::Fate, Aov::Steps})
        worst = std::max<double>(worst, std::abs(before.at(a, i, j) - after.at(a, i, j)));
  EXPECT_EQ(worst, 0.0);
}
