// The viewer's parts without a window: frame-time percentiles, the flight camera, the
// resolution governor, the display conversion, and the renderer's per-frame API against
// a renderer built for the new camera, and the display pass against the host's conversion.
#include "core/error.h"
#include "image/image_io.h"
#include "loader/scene_loader.h"
#include "viewer/display.h"
#include "viewer/flight.h"
#include "viewer/frame_stats.h"
#include "viewer/resolution.h"
#include "viewer/viewer.h"
#include "vulkan/display_pass.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan/vulkan_test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

using namespace bendray;

TEST(FrameStats, NearestRankPercentiles) {
  std::vector<double> ms;
  for (int k = 1; k <= 200; ++k) ms.push_back(k);
  const FrameSummary s = summarizeFrames(ms);
  EXPECT_EQ(s.frames, 200);
  EXPECT_DOUBLE_EQ(s.p50, 100);
  EXPECT_DOUBLE_EQ(s.p99, 198);
  EXPECT_DOUBLE_EQ(s.max, 200);
  EXPECT_DOUBLE_EQ(percentile({5, 1, 3}, 50), 3);
  EXPECT_DOUBLE_EQ(percentile({5, 1, 3}, 100), 5);
  const std::string line = frameSummaryLine(s, 320, 180, 4.5);
  EXPECT_NE(line.find("200 frames at 320x180: p50 100.000 ms, p99 198.000 ms, max 200.000 ms"),
            std::string::npos)
      << line;
}

TEST(Flight, SpeedFollowsTheNearestMassAndTheWheel) {
  CameraSettings c;
  c.position = {0, 0, -40};
  c.lookAt = {0, 0, 0};
  MassSpec m;
  m.mass = 1;
  Flight f(c, {m});
  EXPECT_NEAR(f.nearestDistance(), 40, 1e-12);
  EXPECT_NEAR(f.speed(), 20, 1e-12);  // half the distance per second
  f.scroll(2);
  EXPECT_NEAR(f.speed(), 20 * 1.5625, 1e-12);
  f.scroll(-2);
  // One second forward: 20 units toward the mass, still looking at it.
  FlightInput in;
  in.forward = true;
  in.dt = 0.5;
  EXPECT_TRUE(f.update(in));
  EXPECT_NEAR(f.camera().position.z, -30, 1e-9);
  EXPECT_NEAR(f.camera().position.x, 0, 1e-9);
  // Nearer, slower: the next half second covers 7.5.
  EXPECT_TRUE(f.update(in));
  EXPECT_NEAR(f.camera().position.z, -22.5, 1e-9);
  // Sideways to the right: image right, -x for a camera looking along +z with y up
  // (docs/conventions.md, "Camera").
  FlightInput side;
  side.right = true;
  side.dt = 0.1;
  f.update(side);
  EXPECT_LT(f.camera().position.x, 0);
  // No input, no motion.
  EXPECT_FALSE(f.update(FlightInput{}));
}

TEST(Flight, OrbitKeepsTheDistanceAndLooksAtTheMass) {
  CameraSettings c;
  c.position = {0, 3, -30};
  c.lookAt = {5, 0, 0};
  MassSpec m;
  m.position = {1, 0, 0};
  Flight f(c, {m});
  f.orbit(0);
  const double r0 = glm::length(f.camera().position - m.position);
  FlightInput in;
  in.right = true;
  in.dt = 0.3;
  EXPECT_TRUE(f.update(in));
  const CameraSettings after = f.camera();
  EXPECT_NEAR(glm::length(after.position - m.position), r0, 1e-9);
  EXPECT_GT(glm::length(after.position - c.position), 1.0);
  EXPECT_EQ(after.lookAt, m.position);
  f.orbit(-1);
  EXPECT_EQ(f.orbiting(), -1);
}

TEST(ResolutionGovernor, DropsWhileMovingSlowAndComesBackWhenStill) {
  ResolutionGovernor g(16.7);
  EXPECT_DOUBLE_EQ(g.next(10, true), 1.0);
  const double s = g.next(66.8, true);  // four times the target: half the width
  EXPECT_NEAR(s, 0.5, 1e-12);
  EXPECT_NEAR(g.next(66.8, true), 0.25, 1e-12);
  EXPECT_GT(g.next(4, true), 0.25);  // fast frames: up again, at most 25 % a frame
  EXPECT_LE(g.scale(), 0.25 * 1.25 + 1e-12);
  EXPECT_DOUBLE_EQ(g.next(100, false), 1.0);  // still: full resolution
  ResolutionGovernor fixed(0);
  EXPECT_DOUBLE_EQ(fixed.next(1000, true), 1.0);
}

TEST(Display, OverlaysColourFatesAndSteps) {
  gpu::GpuPixel p[2]{};
  p[0].color = {0, 0, 0};
  p[0].fate = 1;  // captured
  p[0].steps = 10;
  p[1].color = {0.5f, 0.5f, 0.5f};
  p[1].fate = 0;  // escaped
  p[1].steps = 1000;
  DisplayFrame d;
  toDisplay(p, 2, 1, Overlay::Fates, 1, 1, d);
  EXPECT_EQ(d.fates[1], 1);
  EXPECT_EQ(d.fates[0], 1);
  EXPECT_NEAR(d.stepsPerPixel, 505, 1e-9);
  EXPECT_EQ(d.bgra[0], 0);
  EXPECT_EQ(d.bgra[4], fateColour(0)[2]);
  EXPECT_EQ(d.bgra[6], fateColour(0)[0]);
  toDisplay(p, 2, 1, Overlay::Steps, 1, 1, d);
  EXPECT_LT(d.bgra[2], d.bgra[6]);  // fewer steps, darker
  EXPECT_EQ(d.bgra[4], 255);        // the most steps: white
  toDisplay(p, 2, 1, Overlay::Colour, 1, 1, d);
  const dvec3 c = toneMap(dvec3(0.5));
  EXPECT_EQ(d.bgra[6], static_cast<std::uint8_t>(std::lround(c.x * 255)));
  EXPECT_EQ(d.bgra[3], 255);
  // Half the samples traced: the colour scaled by 2.
  toDisplay(p, 2, 1, Overlay::Colour, 2, 1, d);
  EXPECT_EQ(d.bgra[6], static_cast<std::uint8_t>(std::lround(toneMap(dvec3(1.0)).x * 255)));
}

TEST(CameraToml, PrintsTheCameraSection) {
  CameraSettings c;
  c.position = {1, 2.5, -3};
  c.lookAt = {0, 0, 0};
  c.fov = 35;
  const std::string t = cameraToml(c);
  EXPECT_EQ(t,
            "[camera]\nposition = [1, 2.5, -3]\nlook_at = [0, 0, 0]\nup = [0, 1, 0]\nfov = 35\n");
}

// The renderer's per-frame API: a view set to another camera and resolution gives the
// pixels a renderer built for that camera renders, and a view accumulated one jittered
// sample per dispatch gives what render() gives with render.samples at once.
TEST(ViewApi, SetViewMatchesARendererBuiltForTheCamera) {
  Scene scene =
      loadScene(test::sourceDir() + "/scenes/demo.toml", {"render.width=40", "render.height=24"});
  VulkanRenderer viewer(scene);
  CameraSettings moved = scene.camera;
  moved.position = {6, 4, -25};
  moved.fov = 50;
  viewer.setView(moved, 48, 27, 1);
  viewer.dispatchView(0, 1);
  const Film seen = viewer.viewFilm();
  Scene target = scene;
  target.camera = moved;
  target.render.width = 48;
  target.render.height = 27;
  const Film expected = VulkanRenderer(target).render();
  ASSERT_EQ(seen.width(), 48);
  ASSERT_EQ(seen.height(), 27);
  double worst = 0;
  int fates = 0;
  for (int j = 0; j < 27; ++j)
    for (int i = 0; i < 48; ++i) {
      worst = std::max<double>(worst, std::abs(seen.at(Aov::R, i, j) - expected.at(Aov::R, i, j)));
      fates += seen.at(Aov::Fate, i, j) != expected.at(Aov::Fate, i, j);
    }
  EXPECT_LT(worst, 1e-4);
  EXPECT_EQ(fates, 0);

  // Four samples, one dispatch each, against render.samples = 4.
  viewer.setView(moved, 48, 27, 4);
  for (int s = 0; s < 4; ++s) viewer.dispatchView(s, s + 1);
  const Film accumulated = viewer.viewFilm();
  target.render.samples = 4;
  const Film four = VulkanRenderer(target).render();
  worst = 0;
  double moved4 = 0;
  for (int j = 0; j < 27; ++j)
    for (int i = 0; i < 48; ++i) {
      worst =
          std::max<double>(worst, std::abs(accumulated.at(Aov::G, i, j) - four.at(Aov::G, i, j)));
      moved4 =
          std::max<double>(moved4, std::abs(accumulated.at(Aov::G, i, j) - seen.at(Aov::G, i, j)));
    }
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(moved4, 1e-3) << "jittered samples differ from pixel centres at edges";
  // A camera inside the horizon is refused and the view stays as it was.
  CameraSettings inside = moved;
  inside.position = {0.5, 0, 0};
  EXPECT_THROW(viewer.setView(inside, 48, 27, 1), RuntimeError);
  EXPECT_EQ(viewer.viewWidth(), 48);
}

// The display pass converts a frame on the device as toDisplay does on the host: the same
// bytes (within one code of the float evaluation of the tone curve), in every overlay, on
// a frame of two workgroups' pixels (4,096 a workgroup), the second partial, and the same
// counts for the HUD.
TEST(DisplayPass, TheDeviceConvertsAFrameAsTheHostDoes) {
  Scene scene =
      loadScene(test::sourceDir() + "/scenes/demo.toml", {"render.width=97", "render.height=61"});
  VulkanRenderer renderer(scene);
  renderer.setView(scene.camera, 97, 61, 2);
  renderer.dispatchView(0, 1);  // one of two samples: the colour is scaled by 2
  DisplayPass pass(renderer, true);
  DisplayFrame host;
  for (const Overlay overlay : {Overlay::Colour, Overlay::Fates, Overlay::Steps}) {
    SCOPED_TRACE(toString(overlay));
    const DisplayCounts counts = pass.run(overlay, 2.0, 1);
    toDisplay(renderer.viewPixels(), 97, 61, overlay, 2.0, 1, host);
    EXPECT_EQ(counts.width, 97);
    EXPECT_EQ(counts.height, 61);
    EXPECT_EQ(counts.fates, host.fates);
    EXPECT_NEAR(counts.stepsPerPixel, host.stepsPerPixel, 1e-6 * host.stepsPerPixel);
    const std::uint32_t* words = pass.downloadBgra();
    int worst = 0, off = 0;
    std::set<std::uint32_t> distinct;
    for (std::size_t k = 0; k < 97 * 61; ++k) {
      distinct.insert(words[k]);
      int most = 0;
      for (int c = 0; c < 4; ++c)
        most = std::max(most, std::abs(static_cast<int>((words[k] >> (8 * c)) & 0xffu) -
                                       static_cast<int>(host.bgra[k * 4 + c])));
      worst = std::max(worst, most);
      off += most > 0;
    }
    EXPECT_LE(worst, 1);
    EXPECT_LT(off, 97 * 61 / 50) << "codes one off from the host's";
    EXPECT_GE(distinct.size(), overlay == Overlay::Fates ? 2u : 20u) << "a frame, not a fill";
  }
  // The demo frame has escaped and captured pixels at least.
  const DisplayCounts counts = pass.run(Overlay::Fates, 1.0, 1);
  EXPECT_GT(counts.fates[static_cast<std::size_t>(Fate::Escaped)], 0);
  EXPECT_GT(counts.fates[static_cast<std::size_t>(Fate::Captured)], 0);
}
