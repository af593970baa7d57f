// The viewer's window under Xvfb on lavapipe (docs/viewer.md, "Tests"): it opens, shows
// the scene as `render` draws the same camera, keys move the camera and switch the
// overlay, a broken scene edit keeps the last image and names the file, line and key,
// the validation layer stays silent, and Esc or SIGINT exit 0. A display that cannot
// start fails the test with its log.
#include "image/image_io.h"
#include "viewer_test_support.h"

#include <GLFW/glfw3.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;
using namespace viewer_test;
using namespace std::chrono_literals;

namespace {

std::string readText(const fs::path& f) {
  std::ifstream in(f);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void writeText(const fs::path& f, const std::string& text) {
  const fs::path tmp = f.string() + ".new";
  std::ofstream(tmp) << text;
  fs::rename(tmp, f);  // one event for the viewer's poll: the whole new file
}

// A film as the viewer and `render`'s PNGs show it: tone mapped, 8-bit sRGB.
Screenshot toneMapped(const bendray::Film& film) {
  Screenshot s;
  s.width = film.width(), s.height = film.height();
  for (int j = 0; j < film.height(); ++j)
    for (int i = 0; i < film.width(); ++i) {
      const bendray::dvec3 c = bendray::toneMap(bendray::dvec3(film.at(bendray::Aov::R, i, j),
                                                               film.at(bendray::Aov::G, i, j),
                                                               film.at(bendray::Aov::B, i, j)));
      for (int k = 0; k < 3; ++k)
        s.rgb.push_back(static_cast<std::uint8_t>(std::lround(std::clamp(c[k], 0.0, 1.0) * 255.0)));
    }
  return s;
}

class ViewerWindow : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("bendray_viewer_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    xvfb_ = std::make_unique<Xvfb>(dir_);
    ASSERT_TRUE(xvfb_->ok()) << xvfb_->error();
    // The demo scene, small: a hole, its disk, two spheres and the checkered sky.
    std::string text = readText(fs::path(BENDRAY_SOURCE_DIR) / "scenes/demo.toml");
    scene_ = dir_ / "demo.toml";
    std::ofstream(scene_) << text;
  }
  void TearDown() override {
    viewer_.reset();
    xvfb_.reset();
    if (!HasFailure()) fs::remove_all(dir_);
  }

  std::string x(const std::string& args) {
    return shell("DISPLAY=" + xvfb_->display() + " xdotool " + args).output;
  }
  // Starts the viewer and waits for its window; its X id.
  std::string start(const std::string& extra = "--no-hud", const std::string& env = "") {
    viewer_ = std::make_unique<Background>("env -C " + dir_.string() +
                                               " DISPLAY=" + xvfb_->display() + " " + env + " " +
                                               BENDRAY_BINARY + " view " + scene_.string() + " " +
                                               size_ + " --accumulate 4 --validation " + extra,
                                           dir_ / "viewer.log");
    for (int i = 0; i < 600; ++i) {
      const RunResult r =
          shell("DISPLAY=" + xvfb_->display() + " xdotool search --name '^bendray'");
      if (r.status == 0 && !r.output.empty()) {
        std::string id = r.output.substr(0, r.output.find('\n'));
        x("windowfocus --sync " + id);
        return id;
      }
      if (!viewer_->running()) break;
      std::this_thread::sleep_for(50ms);
    }
    // With the X server's own state, so that a display lost under the viewer shows.
    ADD_FAILURE() << "the viewer's window did not open:\n"
                  << viewer_->log() << "X server " << xvfb_->display()
                  << (xvfb_->running() ? " still running" : " no longer running")
                  << "; xdpyinfo now: "
                  << shell("xdpyinfo -display " + xvfb_->display() + " 2>&1 | head -3").output
                  << "its log:\n"
                  << xvfb_->log();
    return "";
  }
  std::string title(const std::string& id) { return x("getwindowname " + id); }
  // Waits until the title says the view has all its samples (and matches `also`).
  bool settle(const std::string& id, const std::string& also = "") {
    for (int i = 0; i < 600; ++i) {
      const std::string t = title(id);
      if (t.find(" 4/4 samples") != std::string::npos && t.find(also) != std::string::npos) {
        std::this_thread::sleep_for(200ms);  // the frame on screen
        return true;
      }
      std::this_thread::sleep_for(50ms);
    }
    ADD_FAILURE() << "the view did not settle; title: " << title(id) << "\n" << viewer_->log();
    return false;
  }

  // The screenshot against the image `render` makes on Vulkan of the same camera and
  // samples at width x height, tone mapped as the viewer shows it.
  void expectRendersImage(const Screenshot& shot, int width, int height) {
    const fs::path ref = dir_ / "ref.exr";
    const RunResult r = runBendray("render " + scene_.string() + " --backend vulkan --width " +
                                   std::to_string(width) + " --height " + std::to_string(height) +
                                   " --set render.samples=4 --quiet -o " + ref.string());
    ASSERT_EQ(r.status, 0) << r.output;
    const Screenshot expected = toneMapped(bendray::readFilm(ref));
    EXPECT_LT(shot.meanAbsDifference(expected), 1.5);
    EXPECT_LT(shot.fractionDifferent(expected, 12), 0.02);
  }
  // Esc closes the window: the viewer exits 0 and the validation layer was silent.
  void expectEscQuitsCleanly(const std::string& id) {
    x("key --window " + id + " Escape");
    EXPECT_EQ(viewer_->wait(30s), 0) << viewer_->log();
    EXPECT_NE(viewer_->log().find("validation layer: 0 errors, 0 warnings"), std::string::npos)
        << viewer_->log();
  }

  fs::path dir_, scene_;
  std::string size_ = "--width 96 --height 54";  // the window's
  std::unique_ptr<Xvfb> xvfb_;
  std::unique_ptr<Background> viewer_;
};

// The window's pixels against the film `render` writes for the same camera and samples.
TEST_F(ViewerWindow, ShowsTheSceneAsRenderDrawsIt) {
  const std::string id = start("");
  ASSERT_FALSE(id.empty());
  EXPECT_EQ(title(id).rfind("bendray", 0), 0u) << title(id);
  ASSERT_TRUE(settle(id));
  const Screenshot withHud = screenshot(xvfb_->display(), id);
  x("key --window " + id + " h");  // the HUD hidden: the frame alone
  std::this_thread::sleep_for(400ms);
  ASSERT_TRUE(settle(id));
  const Screenshot shot = screenshot(xvfb_->display(), id);
  EXPECT_GT(withHud.fractionDifferent(shot, 12), 0.05) << "the HUD was drawn over the frame";
  ASSERT_EQ(shot.width, 96);
  ASSERT_EQ(shot.height, 54);
  EXPECT_FALSE(shot.blank());
  expectRendersImage(shot, 96, 54);
  expectEscQuitsCleanly(id);
}

// W held moves the camera toward the hole: the picture changes; key 2 switches to the
// fate colours, whose pixels all take one of the five palette colours.
TEST_F(ViewerWindow, KeysMoveTheCameraSwitchTheOverlayAndWriteOutputs) {
  const std::string id = start();
  ASSERT_FALSE(id.empty());
  ASSERT_TRUE(settle(id));
  const Screenshot before = screenshot(xvfb_->display(), id);
  x("keydown --window " + id + " w");
  std::this_thread::sleep_for(700ms);
  x("keyup --window " + id + " w");
  ASSERT_TRUE(settle(id));
  const Screenshot after = screenshot(xvfb_->display(), id);
  EXPECT_GT(after.meanAbsDifference(before), 2.0) << "the camera did not move";
  EXPECT_GT(after.fractionDifferent(before, 12), 0.05);

  x("key --window " + id + " 2");
  ASSERT_TRUE(settle(id, " fates"));
  const Screenshot fates = screenshot(xvfb_->display(), id);
  const std::uint8_t palette[5][3] = {
      {70, 130, 220}, {0, 0, 0}, {60, 200, 80}, {250, 160, 20}, {240, 0, 220}};
  std::size_t inPalette = 0, escaped = 0, captured = 0, hit = 0;
  for (std::size_t k = 0; k < fates.rgb.size(); k += 3)
    for (int f = 0; f < 5; ++f)
      if (fates.rgb[k] == palette[f][0] && fates.rgb[k + 1] == palette[f][1] &&
          fates.rgb[k + 2] == palette[f][2]) {
        ++inPalette;
        escaped += f == 0, captured += f == 1, hit += f == 2;
      }
  EXPECT_EQ(inPalette, fates.rgb.size() / 3);
  EXPECT_GT(escaped, 0u);
  EXPECT_GT(captured, 0u);
  EXPECT_GT(hit, 0u);

  // C prints the camera, P writes the view through the film (EXR with every AOV, PNG), R
  // twice records a flight that `render --path` takes.
  x("key --window " + id + " 1");
  x("key --window " + id + " c");
  x("key --window " + id + " p");
  x("key --window " + id + " r");
  x("keydown --window " + id + " d");
  std::this_thread::sleep_for(900ms);
  x("keyup --window " + id + " d");
  x("key --window " + id + " r");
  for (int i = 0; i < 200 && !fs::exists(dir_ / "demo-flight-00.toml"); ++i)
    std::this_thread::sleep_for(50ms);
  const std::string log = viewer_->log();
  EXPECT_NE(log.find("[camera]\nposition = ["), std::string::npos) << log;
  EXPECT_NE(log.find("look_at = ["), std::string::npos) << log;
  ASSERT_TRUE(fs::exists(dir_ / "demo-view-000.exr")) << log;
  EXPECT_TRUE(fs::exists(dir_ / "demo-view-000.png")) << log;
  const bendray::Film shotFilm = bendray::readFilm(dir_ / "demo-view-000.exr");
  EXPECT_EQ(shotFilm.width(), 96);
  EXPECT_GT(shotFilm.at(bendray::Aov::Steps, 48, 27), 0.0f);
  ASSERT_TRUE(fs::exists(dir_ / "demo-flight-00.toml")) << log;
  const RunResult played = runBendray(
      "render " + scene_.string() + " --path " + (dir_ / "demo-flight-00.toml").string() +
      " --frames 0:1 --backend vulkan --width 16 --height 9 --quiet -o " +
      (dir_ / "played%03d.exr").string());
  EXPECT_EQ(played.status, 0) << played.output << readText(dir_ / "demo-flight-00.toml");
  EXPECT_TRUE(fs::exists(dir_ / "played001.exr")) << played.output;
  expectEscQuitsCleanly(id);
}

// Saving a broken scene keeps the last image on screen and names the file, line and key
// in the title and on stderr; fixing it renders the edit.
TEST_F(ViewerWindow, ABrokenEditKeepsTheLastImageAndShowsTheError) {
  const std::string id = start();
  ASSERT_FALSE(id.empty());
  ASSERT_TRUE(settle(id));
  const Screenshot before = screenshot(xvfb_->display(), id);
  const std::string good = readText(scene_);
  std::string bad = good;
  const std::size_t at = bad.find("fov = 40");
  ASSERT_NE(at, std::string::npos);
  bad.replace(at, 8, "fov = 400");
  const int line =
      1 + static_cast<int>(std::count(good.begin(), good.begin() + static_cast<long>(at), '\n'));
  writeText(scene_, bad);
  std::string t;
  for (int i = 0; i < 200 && t.find("error") == std::string::npos; ++i) {
    std::this_thread::sleep_for(50ms);
    t = title(id);
  }
  EXPECT_NE(t.find("error"), std::string::npos) << t;
  EXPECT_NE(t.find("demo.toml:" + std::to_string(line)), std::string::npos) << t;
  EXPECT_NE(t.find("camera.fov"), std::string::npos) << t;
  EXPECT_NE(viewer_->log().find("camera.fov"), std::string::npos) << viewer_->log();
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(screenshot(xvfb_->display(), id).meanAbsDifference(before), 0.0)
      << "the last good image stays";
  // A good edit: a wider field of view.
  std::string wide = good;
  wide.replace(at, 8, "fov = 60");
  writeText(scene_, wide);
  for (int i = 0; i < 200 && title(id).find("error") != std::string::npos; ++i)
    std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(settle(id));
  EXPECT_GT(screenshot(xvfb_->display(), id).meanAbsDifference(before), 2.0);
  x("key --window " + id + " Escape");
  EXPECT_EQ(viewer_->wait(30s), 0) << viewer_->log();
}

// V compares the view on screen with the CPU reference at --compare-height rows: after a
// flight forward, the numbers printed are those of the moved camera and within compare's
// tolerances (a wrong view gives pixels of error: CpuReference.*), the difference map
// replaces the frame until key 1, and the view on screen afterwards is the one before.
TEST_F(ViewerWindow, ComparesTheViewWithTheCpuReference) {
  const std::string id = start("--no-hud --compare-height 27");
  ASSERT_FALSE(id.empty());
  ASSERT_TRUE(settle(id));
  x("keydown --window " + id + " w");
  std::this_thread::sleep_for(700ms);
  x("keyup --window " + id + " w");
  ASSERT_TRUE(settle(id));
  const Screenshot moved = screenshot(xvfb_->display(), id);
  x("key --window " + id + " v");
  const std::regex line(
      R"(compare: camera \[([-0-9.e+]+), ([-0-9.e+]+), ([-0-9.e+]+)\] at 48x27: fates (\d+) of )"
      R"(1296 differ \([0-9.]+%\), escape p99 ([0-9.e+-]+) px \((\d+) px\), hit p99 )"
      R"(([0-9.e+-]+) px \((\d+) px\))");
  std::smatch m;
  std::string log;
  for (int i = 0; i < 1200; ++i) {
    log = viewer_->log();
    if (std::regex_search(log, m, line)) break;
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_FALSE(m.empty()) << "no comparison was printed:\n" << log;
  // The camera flew from z = -30 toward the hole.
  EXPECT_GT(std::stod(m[3]), -29.0) << m.str();
  EXPECT_LE(std::stoi(m[4]), 6) << m.str();
  EXPECT_LT(std::stod(m[5]), 0.25) << m.str();
  EXPECT_GT(std::stoi(m[6]), 200) << m.str();
  EXPECT_LT(std::stod(m[7]), 0.25) << m.str();
  EXPECT_GT(std::stoi(m[8]), 50) << m.str();
  ASSERT_TRUE(settle(id, " difference"));
  EXPECT_NE(title(id).find("CPU 48x27: fates "), std::string::npos) << title(id);
  const Screenshot map = screenshot(xvfb_->display(), id);
  EXPECT_GT(map.meanAbsDifference(moved), 10.0) << "the difference map is on screen";
  x("key --window " + id + " 1");
  ASSERT_TRUE(settle(id, " colour"));
  EXPECT_LT(screenshot(xvfb_->display(), id).meanAbsDifference(moved), 0.5)
      << "the view is traced again as it was";
  expectEscQuitsCleanly(id);
}

// Closing the window (Esc) while the compared view is traced on Vulkan, or SIGINT while
// the CPU reference renders, exits 0 at once; the comparison is cancelled.
TEST_F(ViewerWindow, ClosingOrSigintDuringAComparisonExitsZero) {
  for (const bool sigint : {false, true}) {
    SCOPED_TRACE(sigint ? "SIGINT" : "Esc");
    const std::string id = start("--compare-height 180");  // with the HUD: its compare section
    ASSERT_FALSE(id.empty());
    x("key --window " + id + " v");
    const std::string phase = sigint ? "the CPU reference renders in the background"
                                     : "comparing the view with the CPU reference at 320x180";
    bool seen = false;
    for (int i = 0; i < 3000 && !seen; ++i) {
      seen = viewer_->log().find(phase) != std::string::npos;
      if (!seen) std::this_thread::sleep_for(20ms);
    }
    ASSERT_TRUE(seen) << viewer_->log();
    const auto t0 = std::chrono::steady_clock::now();
    if (sigint) kill(viewer_->pid(), SIGINT);
    else x("key --window " + id + " Escape");
    EXPECT_EQ(viewer_->wait(30s), 0) << viewer_->log();
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 15.0);
    // Cancelled: on lavapipe the Vulkan pass of 320x180 takes seconds, so Esc lands in it;
    // the CPU reference may finish before the signal on a fast machine.
    const std::string log = viewer_->log();
    const std::string why = sigint ? "(interrupted)" : "(the window closed)";
    EXPECT_TRUE(log.find("is cancelled " + why) != std::string::npos ||
                log.find("compare: camera") != std::string::npos)
        << log;
    viewer_.reset();
  }
}

// A resized window gets a swapchain of its new size and the view traced at that size: the
// screenshot is the image `render` makes at 128 x 72, and the validation layer stays
// silent through the swapchain's rebuild.
TEST_F(ViewerWindow, AResizedWindowShowsTheSceneAtItsNewSize) {
  const std::string id = start();
  ASSERT_FALSE(id.empty());
  ASSERT_TRUE(settle(id, " 96x54 "));
  x("windowsize --sync " + id + " 128 72");
  ASSERT_TRUE(settle(id, " 128x72 "));
  const Screenshot shot = screenshot(xvfb_->display(), id);
  ASSERT_EQ(shot.width, 128);
  ASSERT_EQ(shot.height, 72);
  expectRendersImage(shot, 128, 72);
  expectEscQuitsCleanly(id);
}

// A click on the HUD's "adaptive/uniform (U)" switch changes the mode as the key does:
// the title says uniform, then adaptive again after a second click. The button's place
// comes from the viewer itself (BENDRAY_VIEW_HUD_BUTTONS); the model is flat so that a
// window tall enough for the switches renders quickly on lavapipe.
TEST_F(ViewerWindow, AHudSwitchChangesTheMode) {
  size_ = "--width 320 --height 360";
  const std::string id = start("--set spacetime.model=flat", "BENDRAY_VIEW_HUD_BUTTONS=1");
  ASSERT_FALSE(id.empty());
  ASSERT_TRUE(settle(id, " adaptive "));
  const std::string log = viewer_->log();
  const std::regex button("HUD button for key " + std::to_string(GLFW_KEY_U) +
                          " at (-?\\d+),(-?\\d+)-(-?\\d+),(-?\\d+)");
  std::smatch m, last;
  for (auto it = log.cbegin(); std::regex_search(it, log.cend(), m, button); it = m.suffix().first)
    last = m;
  ASSERT_FALSE(last.empty()) << "no U button in the HUD:\n" << log;
  const int cx = (std::stoi(last[1]) + std::stoi(last[3])) / 2;
  const int cy = (std::stoi(last[2]) + std::stoi(last[4])) / 2;
  ASSERT_LT(cy, 360) << log;
  for (const char* mode : {" uniform ", " adaptive "}) {
    x("mousemove --window " + id + " " + std::to_string(cx) + " " + std::to_string(cy));
    std::this_thread::sleep_for(300ms);  // ImGui sees the cursor over the button
    x("click --window " + id + " 1");
    ASSERT_TRUE(settle(id, mode)) << mode;
  }
  expectEscQuitsCleanly(id);
}

// SIGINT ends the viewer with status 0.
TEST_F(ViewerWindow, SigintExitsZero) {
  const std::string id = start();
  ASSERT_FALSE(id.empty());
  ASSERT_TRUE(settle(id));
  kill(viewer_->pid(), SIGINT);
  EXPECT_EQ(viewer_->wait(30s), 0) << viewer_->log();
}

// SIGINT while the view is traced (the renderer stops between two dispatches of a band)
// ends the viewer with status 0 too: uniform marching takes many dispatches a band, and
// on lavapipe a 320 x 180 pass takes seconds, so the signal lands in one.
TEST_F(ViewerWindow, SigintWhileTheViewIsTracedExitsZero) {
  size_ = "--width 320 --height 180";
  const std::string id = start("--no-hud --set vulkan.mode=uniform");
  ASSERT_FALSE(id.empty());
  // The render loop has begun (its key line is printed just before it): the first frame's
  // dispatches are running.
  for (int i = 0; i < 600 && viewer_->log().find(" on llvmpipe") == std::string::npos &&
                  viewer_->log().find(" Esc quit)") == std::string::npos;
       ++i)
    std::this_thread::sleep_for(20ms);
  std::this_thread::sleep_for(500ms);
  ASSERT_EQ(title(id).find(" 4/4 samples"), std::string::npos) << "the view is traced already";
  kill(viewer_->pid(), SIGINT);
  EXPECT_EQ(viewer_->wait(30s), 0) << viewer_->log();
}

// A lost device (BENDRAY_VK_FAULT=lost:N, docs/vulkan.md "Faults": the N-th submission of
// each new context reports VK_ERROR_DEVICE_LOST) makes a new device and renderer, and the
// viewer goes on drawing until Esc, which exits 0.
TEST_F(ViewerWindow, ALostDeviceIsStartedAgain) {
  const std::string id = start("--no-hud", "BENDRAY_VK_FAULT=lost:12");
  ASSERT_FALSE(id.empty());
  bool restarted = false;
  for (int i = 0; i < 600 && !restarted; ++i) {
    restarted = viewer_->log().find("starting the device again") != std::string::npos;
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_TRUE(restarted) << viewer_->log();
  EXPECT_NE(viewer_->log().find("VK_ERROR_DEVICE_LOST"), std::string::npos) << viewer_->log();
  std::this_thread::sleep_for(1s);
  EXPECT_TRUE(viewer_->running()) << viewer_->log();
  EXPECT_EQ(title(id).rfind("bendray", 0), 0u);
  x("key --window " + id + " Escape");
  EXPECT_EQ(viewer_->wait(30s), 0) << viewer_->log();
}

}  // namespace
