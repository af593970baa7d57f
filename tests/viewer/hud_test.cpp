// The HUD's panel laid out by Dear ImGui without a window or a device (docs/viewer.md,
// "The HUD"): never larger than its window, scrolling past that.
#include "viewer/hud.h"

#include <gtest/gtest.h>
#include <imgui.h>

#include <string>
#include <vector>

namespace bendray {
namespace {

// Everything the HUD can show at once: the fates, a loader error, a comparison's numbers
// and the difference map's legend.
HudStatus fullStatus() {
  HudStatus s;
  s.frameMs = 16.4;
  s.gpuMs = 12.1;
  s.renderWidth = 320;
  s.renderHeight = 180;
  s.windowWidth = 640;
  s.windowHeight = 480;
  s.traced = s.target = 4;
  s.accumulate = 16;
  s.fates = {1000, 200, 300, 4, 5};
  s.device = "llvmpipe (LLVM 15.0.6, 256 bits)";
  s.model = "kerr";
  s.integrator = "dopri5 1e-08";
  s.mode = "adaptive";
  s.precision = "fp32";
  s.overlay = "difference map";
  s.error = "scenes/demo.toml:12: key 'camera.fov': expected a number in (0, 180), got -5";
  s.camera = "camera at [0, 2, -30], 1.2 M/s";
  s.compareWidth = 320;
  s.compareHeight = 180;
  s.compareState = "compared in 2.1 s";
  for (int k = 0; k < 8; ++k)
    s.compareLines.push_back("line " + std::to_string(k) +
                             ": escape p99 0.0031 px, hit p99 0.02 px");
  s.differenceShown = s.differenceAvailable = true;
  return s;
}

// The panel after a few frames (auto-resize settles on the second) in a window of
// width x height.
HudLayout layOut(const HudStatus& s, float width, float height) {
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;
  io.DisplaySize = ImVec2(width, height);
  io.DeltaTime = 1.f / 60;
  unsigned char* pixels = nullptr;
  int w = 0, h = 0;
  io.Fonts->GetTexDataAsRGBA32(&pixels, &w, &h);
  HudLayout layout;
  std::vector<int> actions;
  int compareHeight = 180;
  for (int frame = 0; frame < 4; ++frame) {
    ImGui::NewFrame();
    layout = buildHud(s, actions, compareHeight);
    ImGui::Render();
  }
  ImGui::DestroyContext();
  EXPECT_TRUE(actions.empty());
  EXPECT_EQ(compareHeight, 180);
  return layout;
}

TEST(Hud, NeverTallerThanItsWindowAndScrollsPastIt) {
  const HudStatus s = fullStatus();
  const HudLayout big = layOut(s, 1920, 1080);
  // All of it fits a 1080-row window: no scrolling, and taller than a 480-row window.
  EXPECT_GT(big.height, 480.f);
  EXPECT_LT(big.height, 1080.f - 16);
  EXPECT_EQ(big.scrollMaxY, 0.f);
  const HudLayout small = layOut(s, 640, 480);
  EXPECT_LE(small.height, 480.f - 16);
  EXPECT_LE(small.width, 640.f - 16);
  // What does not fit scrolls: the hidden part is the rest of the panel's content.
  EXPECT_NEAR(small.scrollMaxY, big.height - small.height, 24.f);
}

}  // namespace
}  // namespace bendray
