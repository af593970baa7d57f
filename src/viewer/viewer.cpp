#include "viewer/viewer.h"

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/progress.h"
#include "image/image_io.h"
#include "loader/scene_loader.h"
#include "scene/camera_path.h"
#include "viewer/cpu_reference.h"
#include "viewer/display.h"
#include "viewer/flight.h"
#include "viewer/frame_stats.h"
#include "viewer/hud.h"
#include "viewer/presenter.h"
#include "viewer/resolution.h"
#include "vulkan/vulkan_renderer.h"

#include <fmt/format.h>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>

namespace bendray {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

std::string vec(const dvec3& v) { return fmt::format("[{:.9g}, {:.9g}, {:.9g}]", v.x, v.y, v.z); }

VulkanOptions rendererOptions(const ViewerOptions& o, bool window) {
  VulkanOptions v;
  v.device = o.device;
  v.validation = o.validation;
  if (window) {
    v.instanceExtensions = windowInstanceExtensions();
    v.deviceExtensions = {VK_KHR_SWAPCHAIN_EXTENSION_NAME};
  }
  return v;
}

// Validation messages end the run with status 1 (docs/viewer.md).
int validationStatus(const VulkanRenderer& r, const ViewerOptions& o) {
  if (!o.validation) return kExitSuccess;
  const vk::Context& c = r.context();
  for (const std::string& m : c.validationMessages())
    std::fprintf(stderr, "bendray view: validation: %s\n", m.c_str());
  std::fprintf(stderr, "bendray view: validation layer: %d errors, %d warnings\n",
               c.validationErrors(), c.validationWarnings());
  return c.validationErrors() + c.validationWarnings() > 0 ? kExitRuntimeFailure : kExitSuccess;
}

// --- headless -------------------------------------------------------------------------

int runHeadless(const ViewerOptions& o) {
  if (o.flight.keyframes.empty())
    throw InputError("", 0, "--path", "--headless flies a camera path: give --path FILE");
  Scene scene = loadScene(o.scene, o.overrides);
  const CameraPath& path = o.flight;
  const int w = o.width > 0 ? o.width : scene.render.width;
  const int h = o.height > 0 ? o.height : scene.render.height;
  VulkanRenderer renderer(scene, rendererOptions(o, false));
  DisplayPass display(renderer);
  const int samples = scene.render.samples;
  std::vector<double> frameMs, gpuMs;
  std::vector<int> widths;
  // With a target frame time every frame is a moving one: the governor sets its size.
  ResolutionGovernor governor(o.targetMs);
  // --compare-every: sampled frames against the CPU reference, outside the frame times.
  const int compareH = o.compareHeight, compareW = compareWidth(compareH, w, h);
  int compared = 0, escapeFrames = 0, hitFrames = 0;
  std::int64_t worstFates = 0;
  double worstFateFraction = 0, worstEscape = 0, worstHit = 0;
  const int frames = path.frameCount();
  for (int f = 0; f < frames; ++f) {
    if (interruptFlag()) break;
    const auto start = Clock::now();
    const double scale = governor.scale();
    const int rw = std::max(1, static_cast<int>(std::lround(w * scale)));
    const int rh = std::max(1, static_cast<int>(std::lround(h * scale)));
    renderer.setView(path.at(path.frameTime(f)), rw, rh, samples);
    double ms = 0;
    try {
      ms = renderer.dispatchView(0, samples);
    } catch (const RuntimeError&) {
      if (interruptFlag()) break;  // SIGINT between two dispatches: the frames so far count
      throw;
    }
    gpuMs.push_back(ms);
    display.run(Overlay::Colour, 1.0, samples);
    frameMs.push_back(msSince(start));
    widths.push_back(rw);
    governor.next(frameMs.back(), true);
    if (o.compareEvery > 0 && f % o.compareEvery == 0) {
      const Scene view = viewScene(scene, path.at(path.frameTime(f)), compareW, compareH);
      CompareResult r;
      try {
        const Film vulkan = renderVulkanView(renderer, view);
        r = compareWithReference(renderCpuReference(view), vulkan);
      } catch (const RuntimeError&) {
        if (interruptFlag()) break;  // SIGINT during the CPU reference
        throw;
      }
      std::printf("compare: frame %d (%.3f s) at %s\n", f, path.frameTime(f),
                  compareLine(r).c_str());
      std::fflush(stdout);
      ++compared;
      worstFates = std::max(worstFates, r.fateMismatches);
      worstFateFraction = std::max(worstFateFraction, r.fateDisagreement);
      if (r.escapeErrorPixels.count > 0)
        ++escapeFrames, worstEscape = std::max(worstEscape, r.escapeErrorPixels.p99);
      if (r.hitMeasured && r.hitErrorPixels.count > 0)
        ++hitFrames, worstHit = std::max(worstHit, r.hitErrorPixels.p99);
    }
  }
  if (frameMs.empty()) throw RuntimeError("bendray view: interrupted before the first frame");
  if (compared > 0) {
    // The worst of the sampled frames, before the frame-time line (the last line).
    std::printf(
        "compare: %d frames at %dx%d against the CPU reference: fates differ in at most %lld "
        "pixels (%.4f%%), escape p99 at most %s, hit p99 at most %s\n",
        compared, compareW, compareH, static_cast<long long>(worstFates), 100.0 * worstFateFraction,
        escapeFrames > 0 ? fmt::format("{:.4g} px ({} frames)", worstEscape, escapeFrames).c_str()
                         : "- (no pixel escaped in both)",
        hitFrames > 0 ? fmt::format("{:.4g} px ({} frames)", worstHit, hitFrames).c_str()
                      : "- (no pixel hit the same object in both)");
  }
  std::string line = frameSummaryLine(summarizeFrames(frameMs), w, h, percentile(gpuMs, 50));
  if (o.targetMs > 0) {
    // The resolution held: the median frame's, and the smallest, as a fraction of W x H.
    std::vector<double> sorted(widths.begin(), widths.end());
    const double median = percentile(sorted, 50);
    const double smallest = *std::min_element(sorted.begin(), sorted.end());
    line +=
        fmt::format("; held {:.0f} ms with frames of median {}x{}, smallest {}x{}", o.targetMs,
                    static_cast<int>(median), static_cast<int>(std::lround(median * h / w)),
                    static_cast<int>(smallest), static_cast<int>(std::lround(smallest * h / w)));
  }
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
  return validationStatus(renderer, o);
}

// --- the window -----------------------------------------------------------------------

class Viewer {
 public:
  explicit Viewer(const ViewerOptions& o) : o_(o), governor_(o.targetMs) {}
  ~Viewer() {
    reference_.cancel();
    presenter_.reset();
    displayPass_.reset();
    renderer_.reset();
    hudInput_.reset();
    if (window_) glfwDestroyWindow(window_);
  }
  int run();

 private:
  std::vector<std::string> overrides() const {
    std::vector<std::string> all = o_.overrides;
    all.insert(all.end(), switches_.begin(), switches_.end());
    return all;
  }
  void rebuild(const Scene& scene);
  void pollReload();
  // Sets the live switch `key` to the value after `current` (the scene's) in `values`.
  void toggle(const std::string& key, const std::vector<std::string>& values,
              const std::string& current);
  void onKey(int key);
  void screenshot();
  void copyCamera();
  void record();
  void setTitle();
  // Comparing with the CPU reference: V starts it (the view now at the compare size), the
  // Vulkan side is traced in bands between frames, then the CPU side on a worker thread.
  void startCompare();
  void compareBand();
  void pollCompare();
  void cancelCompare(const char* why);
  void frame();
  // Builds the HUD (when shown) and presents the display frame; then runs the actions its
  // controls asked for.
  void show();

  ViewerOptions o_;
  GLFWwindow* window_ = nullptr;
  std::unique_ptr<VulkanRenderer> renderer_;
  std::unique_ptr<HudInput> hudInput_;  // before presenter_: destroyed after it
  std::unique_ptr<Presenter> presenter_;
  bool hudShown_ = true;
  std::vector<int> actions_;
  // The testing hook BENDRAY_VIEW_HUD_BUTTONS (docs/viewer.md, "Tests"): the HUD's key
  // buttons printed on stderr whenever they move, so that a test can click one.
  bool printHudButtons_ = std::getenv("BENDRAY_VIEW_HUD_BUTTONS") != nullptr;
  std::vector<HudButton> hudButtons_;
  std::optional<Flight> flight_;
  Scene scene_;  // the last scene that loaded and rendered
  std::filesystem::file_time_type sceneTime_{};
  Clock::time_point lastPoll_ = Clock::now(), lastTitle_ = Clock::now();
  Clock::time_point lastMove_ = Clock::now() - std::chrono::seconds(1), lastFrame_ = Clock::now();
  std::vector<std::string> switches_;  // live switches, as overrides after --set's
  std::string error_;                  // the last reload's error ("" once a reload succeeds)
  ResolutionGovernor governor_;
  Overlay overlay_ = Overlay::Colour;
  std::unique_ptr<DisplayPass> displayPass_;  // the frame's bytes on the device
  DisplayCounts display_;                     // and its counts (the HUD's, the title's)
  bool restart_ = true;                       // the view changed: trace from sample 0
  bool reconvert_ = false;                    // the overlay changed: convert the pixels again
  bool moving_ = false;
  int traced_ = 0, target_ = 1, renderW_ = 0, renderH_ = 0;
  double lastFrameMs_ = 0, lastGpuMs_ = 0;
  int bandRow_ = 0;        // the still pass's next row
  double msPerPixel_ = 0;  // wall time per pixel of the last band
  double passGpuMs_ = 0;   // GPU time of the still pass so far
  double cursorX_ = 0, cursorY_ = 0;
  int shots_ = 0, losses_ = 0;
  // Recording a flight: keyframes every kRecordSeconds while R is on.
  bool recording_ = false;
  Clock::time_point recordStart_{}, lastKey_{};
  std::vector<CameraKeyframe> recorded_;
  int flights_ = 0;
  static constexpr double kRecordSeconds = 0.25;
  // The comparison with the CPU reference.
  int compareHeight_ = o_.compareHeight;
  bool comparing_ = false;  // its Vulkan pass is being traced
  Scene compareView_;       // the view compared (the scene, camera and size)
  int compareRow_ = 0;
  double compareMsPerPixel_ = 0;
  BackgroundReference reference_;
  std::optional<BackgroundReference::Outcome> compared_;  // the last finished comparison
  std::string compareError_;
  DisplayFrame difference_;
  bool showDifference_ = false;  // the difference map on screen instead of the frame
};

void Viewer::rebuild(const Scene& scene) {
  // The new renderer first: if it fails the old one goes on showing the last good scene.
  auto next = std::make_unique<VulkanRenderer>(scene, rendererOptions(o_, true));
  auto nextDisplay = std::make_unique<DisplayPass>(*next);
  cancelCompare("the scene changed");
  compared_.reset();  // of a scene no longer shown
  showDifference_ = false;
  presenter_.reset();
  displayPass_.reset();
  display_ = DisplayCounts{};
  renderer_ = std::move(next);
  displayPass_ = std::move(nextDisplay);
  presenter_ = std::make_unique<Presenter>(renderer_->context(), window_, o_.hud);
  const bool newCamera = !flight_ || scene.camera.position != scene_.camera.position ||
                         scene.camera.lookAt != scene_.camera.lookAt ||
                         scene.camera.fov != scene_.camera.fov;
  if (newCamera) {
    flight_.emplace(scene.camera, scene.spacetime.masses);
    if (o_.startOrbit >= 0) flight_->orbit(o_.startOrbit);
  }
  scene_ = scene;
  restart_ = true;
  traced_ = 0;  // the title and HUD say the new scene is being traced from now
  bandRow_ = 0;
}

void Viewer::pollReload() {
  if (msSince(lastPoll_) < 250) return;
  lastPoll_ = Clock::now();
  std::error_code ec;
  const auto t = std::filesystem::last_write_time(o_.scene, ec);
  if (ec || t == sceneTime_) return;
  sceneTime_ = t;
  try {
    rebuild(loadScene(o_.scene, overrides()));
    if (!error_.empty())
      std::fprintf(stderr, "bendray view: %s reloaded\n", o_.scene.string().c_str());
    error_.clear();
  } catch (const InputError& e) {
    error_ = e.what();
  } catch (const RuntimeError& e) {
    error_ = e.what();
  }
  if (!error_.empty()) {
    std::fprintf(stderr, "bendray view: %s (the last good scene stays on screen)\n",
                 error_.c_str());
    std::fflush(stderr);
  }
  setTitle();
}

void Viewer::toggle(const std::string& key, const std::vector<std::string>& values,
                    const std::string& current) {
  // The value after the scene's current one (the first where the current one is not
  // listed), in place of the live switch of `key` the scene was loaded with, if any.
  const auto found = std::find(values.begin(), values.end(), current);
  const std::size_t at =
      found == values.end() ? values.size() - 1 : static_cast<std::size_t>(found - values.begin());
  const std::string value = values[(at + 1) % values.size()];
  const std::vector<std::string> before = switches_;
  switches_.erase(std::remove_if(switches_.begin(), switches_.end(),
                                 [&](const std::string& s) { return s.rfind(key + "=", 0) == 0; }),
                  switches_.end());
  switches_.push_back(key + "=" + value);
  try {
    rebuild(loadScene(o_.scene, overrides()));
    error_.clear();
    std::fprintf(stderr, "bendray view: %s = %s\n", key.c_str(), value.c_str());
  } catch (const std::exception& e) {
    switches_ = before;
    error_ = e.what();
    std::fprintf(stderr, "bendray view: %s = %s: %s\n", key.c_str(), value.c_str(), e.what());
  }
  setTitle();
}

std::string fileStem(const std::filesystem::path& p) { return p.stem().string(); }

void Viewer::screenshot() {
  if (comparing_) {
    std::fprintf(stderr, "bendray view: the view is being compared; P again once it is done\n");
    return;
  }
  const std::string base = fmt::format("{}-view-{:03d}", fileStem(o_.scene), shots_++);
  Film film = renderer_->viewFilm(traced_ > 0 ? static_cast<double>(target_) / traced_ : 1.0);
  writeFilm(film, base + ".exr");
  writeFilm(film, base + ".png");
  std::fprintf(stderr, "bendray view: wrote %s.exr and %s.png (%dx%d, %d samples)\n", base.c_str(),
               base.c_str(), film.width(), film.height(), traced_);
}

void Viewer::copyCamera() {
  const std::string toml = cameraToml(flight_->camera());
  std::printf("%s", toml.c_str());
  std::fflush(stdout);
  glfwSetClipboardString(window_, toml.c_str());
}

void Viewer::record() {
  if (!recording_) {
    recording_ = true;
    recorded_.clear();
    recordStart_ = Clock::now();
    lastKey_ = recordStart_ - std::chrono::seconds(1);
    std::fprintf(stderr, "bendray view: recording the flight (R again to save it)\n");
    return;
  }
  recording_ = false;
  if (recorded_.size() < 2) {
    std::fprintf(stderr, "bendray view: a flight needs two keyframes; nothing saved\n");
    return;
  }
  std::string text = fmt::format(
      "# A flight recorded by bendray view through {} (docs/viewer.md).\nfps = 30\ninterpolation = "
      "\"catmull-rom\"\n",
      o_.scene.filename().string());
  for (const CameraKeyframe& k : recorded_)
    text += fmt::format(
        "\n[[keyframes]]\ntime = {:.4f}\nposition = {}\nlook_at = {}\nup = {}\nfov = {:.9g}\n",
        k.time, vec(k.position), vec(k.lookAt), vec(k.up), k.fov);
  const std::string file = fmt::format("{}-flight-{:02d}.toml", fileStem(o_.scene), flights_++);
  writeFileAtomic(file, text);
  std::fprintf(stderr, "bendray view: wrote %s (%zu keyframes)\n", file.c_str(), recorded_.size());
}

void Viewer::onKey(int key) {
  switch (key) {
    case GLFW_KEY_ESCAPE: glfwSetWindowShouldClose(window_, GLFW_TRUE); break;
    case GLFW_KEY_H: hudShown_ = !hudShown_; break;
    case GLFW_KEY_1:
    case GLFW_KEY_2:
    case GLFW_KEY_3:
      overlay_ = key == GLFW_KEY_1   ? Overlay::Colour
                 : key == GLFW_KEY_2 ? Overlay::Fates
                                     : Overlay::Steps;
      showDifference_ = false;
      reconvert_ = true;  // by the next frame, where a lost device is handled
      break;
    case GLFW_KEY_TAB: {
      const int n = static_cast<int>(scene_.spacetime.masses.size());
      const int next = flight_->orbiting() + 1;
      flight_->orbit(next < n ? next : -1);
      restart_ = true;
      break;
    }
    case GLFW_KEY_4:
      if (compared_) showDifference_ = true;
      else std::fprintf(stderr, "bendray view: no comparison yet (V compares the view)\n");
      break;
    case GLFW_KEY_V: startCompare(); break;
    case GLFW_KEY_C: copyCamera(); break;
    case GLFW_KEY_P: screenshot(); break;
    case GLFW_KEY_R: record(); break;
    case GLFW_KEY_F:
      toggle("vulkan.precision", {"fp32", "fp64"},
             scene_.vulkan.precision == VulkanPrecision::Fp64 ? "fp64" : "fp32");
      break;
    case GLFW_KEY_U:
      toggle("vulkan.mode", {"adaptive", "uniform"},
             scene_.vulkan.mode == VulkanMode::Uniform ? "uniform" : "adaptive");
      break;
    case GLFW_KEY_M:
      toggle("spacetime.model", {"auto", "flat", "newtonian", "schwarzschild", "kerr"},
             toString(scene_.spacetime.model));
      break;
    case GLFW_KEY_I:
      toggle("integrator.method", {"dopri5", "rk4"}, toString(scene_.integrator.method));
      break;
    case GLFW_KEY_LEFT_BRACKET:
    case GLFW_KEY_RIGHT_BRACKET: {
      const double a = scene_.render.accuracy * (key == GLFW_KEY_LEFT_BRACKET ? 0.5 : 2.0);
      toggle("render.accuracy", {fmt::format("{:g}", a)}, "");
      break;
    }
    case GLFW_KEY_EQUAL: o_.accumulate = std::min(o_.accumulate * 2, 1024), restart_ = true; break;
    case GLFW_KEY_MINUS: o_.accumulate = std::max(o_.accumulate / 2, 1), restart_ = true; break;
    default: break;
  }
  setTitle();
}

void Viewer::setTitle() {
  std::string t = fmt::format("bendray view - {}", o_.scene.filename().string());
  if (!error_.empty()) {
    t += " - error: " + error_;
  } else if (renderer_) {
    const int fates = static_cast<int>(display_.fates.size());
    std::string f;
    for (int k = 0; k < fates; ++k)
      if (display_.fates[static_cast<std::size_t>(k)] > 0)
        f += fmt::format(" {}:{}", toString(static_cast<Fate>(k)),
                         display_.fates[static_cast<std::size_t>(k)]);
    t += fmt::format(
        " - {}x{} - {:.1f} ms, GPU {:.1f} ms - {:.0f} steps/px - {}/{} samples - {} {} {} {} - {}{}{}",
        renderW_, renderH_, lastFrameMs_, lastGpuMs_, display_.stepsPerPixel, traced_, target_,
        toString(renderer_->model()), toString(scene_.integrator.method),
        scene_.vulkan.mode == VulkanMode::Uniform ? "uniform" : "adaptive",
        scene_.vulkan.precision == VulkanPrecision::Fp64 ? "fp64" : "fp32",
        showDifference_ ? "difference" : toString(overlay_),
        flight_->orbiting() >= 0 ? " orbit" : "", recording_ ? " REC" : "");
    t += " -" + f;
    if (comparing_ || reference_.running()) {
      t += fmt::format(" - comparing with the CPU at {}x{}", compareView_.render.width,
                       compareView_.render.height);
    } else if (compared_) {
      const CompareResult& r = compared_->result;
      t += fmt::format(" - CPU {}x{}: fates {} differ, escape p99 {:.3g} px, hit p99 {:.3g} px",
                       r.width, r.height, r.fateMismatches, r.escapeErrorPixels.p99,
                       r.hitErrorPixels.p99);
    }
  }
  glfwSetWindowTitle(window_, t.c_str());
}

void Viewer::frame() {
  const auto start = Clock::now();
  const double dt = std::min(std::chrono::duration<double>(start - lastFrame_).count(), 0.25);
  lastFrame_ = start;
  if (reconvert_) {
    reconvert_ = false;
    // The frame on screen again in a new overlay, unless a pass is half traced (its end
    // converts it) or the pixels hold the compared view.
    if (traced_ > 0 && bandRow_ == 0 && !comparing_)
      display_ = displayPass_->run(overlay_, static_cast<double>(target_) / traced_, traced_);
  }
  FlightInput in;
  in.dt = dt;
  const auto down = [&](int k) { return glfwGetKey(window_, k) == GLFW_PRESS; };
  in.forward = down(GLFW_KEY_W), in.back = down(GLFW_KEY_S);
  in.left = down(GLFW_KEY_A), in.right = down(GLFW_KEY_D);
  in.down = down(GLFW_KEY_Q), in.up = down(GLFW_KEY_E);
  double x = 0, y = 0;
  glfwGetCursorPos(window_, &x, &y);
  const bool hudMouse = o_.hud && hudShown_ && ImGui::GetIO().WantCaptureMouse;
  if (glfwGetMouseButton(window_, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS && !hudMouse)
    in.turnX = x - cursorX_, in.turnY = y - cursorY_;
  cursorX_ = x, cursorY_ = y;
  const CameraSettings before = flight_->camera();
  if (flight_->update(in)) {
    lastMove_ = start;
    restart_ = true;
    showDifference_ = false;  // the map is of the view compared, not of this one
  }
  const bool moving = msSince(lastMove_) < 150;
  if (moving != moving_) restart_ = true;  // stopped: full resolution, samples accumulate
  moving_ = moving;
  if (recording_ && std::chrono::duration<double>(start - lastKey_).count() >= kRecordSeconds) {
    lastKey_ = start;
    const CameraSettings c = flight_->camera();
    recorded_.push_back({std::chrono::duration<double>(start - recordStart_).count(), c.position,
                         c.lookAt, c.up, c.fov});
  }
  pollCompare();
  if (comparing_) {
    // The compared view's Vulkan pass takes the pixels for now: the screen keeps the last
    // frame (or the difference map) and the view is traced again once the pass is done.
    compareBand();
    show();
    lastFrameMs_ = msSince(start);
    return;
  }
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  const double scale = moving ? governor_.scale() : 1.0;
  const int rw = std::max(1, static_cast<int>(std::lround(fw * scale)));
  const int rh = std::max(1, static_cast<int>(std::lround(fh * scale)));
  if (rw != renderW_ || rh != renderH_) restart_ = true;
  const int samples = scene_.render.samples;
  if (restart_) {
    target_ = moving ? samples : std::max(o_.accumulate, samples);
    try {
      renderer_->setView(flight_->camera(), rw, rh, target_);
    } catch (const RuntimeError& e) {
      // Inside a horizon: the camera goes back to where it was.
      std::fprintf(stderr, "bendray view: %s\n", e.what());
      flight_->setCamera(before);
      renderer_->setView(before, rw, rh, target_);
    }
    renderW_ = rw, renderH_ = rh;
    traced_ = 0;
    bandRow_ = 0;
    passGpuMs_ = 0;
    restart_ = false;
  } else if (traced_ >= target_) {
    // Converged: nothing to trace; show the same frame again now and then.
    glfwWaitEventsTimeout(0.05);
    show();
    return;
  }
  if (moving) {
    // A moving frame: all its samples at the governed resolution in one dispatch.
    lastGpuMs_ = renderer_->dispatchView(0, target_);
    traced_ = target_;
  } else {
    // A still view: one jittered sample per pass, each pass in bands of rows that fit the
    // target frame time, so input and the HUD stay live while a slow device traces it;
    // the screen shows the last whole pass until the next one is complete.
    const double budget = o_.targetMs > 0 ? 0.8 * o_.targetMs : 1e9;
    int rows = msPerPixel_ > 0 ? static_cast<int>(budget / (msPerPixel_ * rw)) : 8;
    rows = std::clamp((rows + 7) / 8 * 8, 8, rh);
    const auto bandStart = Clock::now();
    const double ms = renderer_->dispatchView(traced_, traced_ + 1, bandRow_, rows);
    const int done = std::min(rows, rh - bandRow_);
    // Sized by the band's wall time per pixel (what the loop waits), not the timestamps.
    msPerPixel_ = msSince(bandStart) / std::max(done * rw, 1);
    bandRow_ += done;
    passGpuMs_ += ms;
    if (bandRow_ < rh) {
      show();
      lastFrameMs_ = msSince(start);
      return;
    }
    lastGpuMs_ = passGpuMs_;
    passGpuMs_ = 0;
    bandRow_ = 0;
    ++traced_;
  }
  display_ = displayPass_->run(overlay_, static_cast<double>(target_) / traced_, traced_);
  show();
  lastFrameMs_ = msSince(start);
  governor_.next(lastFrameMs_, moving);
  if (traced_ == target_ || msSince(lastTitle_) > 500) {  // a finished view, or twice a second
    lastTitle_ = Clock::now();
    setTitle();
  }
}

void Viewer::show() {
  const bool hud = o_.hud && hudShown_;
  if (hud) {
    HudStatus st;
    st.frameMs = lastFrameMs_, st.gpuMs = lastGpuMs_, st.stepsPerPixel = display_.stepsPerPixel;
    st.renderWidth = renderW_, st.renderHeight = renderH_;
    glfwGetFramebufferSize(window_, &st.windowWidth, &st.windowHeight);
    st.traced = traced_, st.target = target_, st.accumulate = o_.accumulate;
    for (std::size_t k = 0; k < st.fates.size() && k < display_.fates.size(); ++k)
      st.fates[k] = display_.fates[k];
    st.device = renderer_->context().info().name;
    st.model = toString(renderer_->model());
    st.integrator = toString(scene_.integrator.method);
    st.mode = scene_.vulkan.mode == VulkanMode::Uniform ? "uniform" : "adaptive";
    st.precision = scene_.vulkan.precision == VulkanPrecision::Fp64 ? "fp64" : "fp32";
    st.overlay = showDifference_ && compared_ ? "difference map" : toString(overlay_);
    st.error = error_;
    st.accuracy = scene_.render.accuracy;
    st.orbit = flight_->orbiting();
    st.masses = static_cast<int>(scene_.spacetime.masses.size());
    st.recording = recording_;
    st.compareHeight = compareHeight_;
    st.compareWidth = compareWidth(compareHeight_, st.windowWidth, st.windowHeight);
    if (comparing_) {
      st.compareState =
          fmt::format("tracing the view on Vulkan at {}x{}: {:.0f} %", compareView_.render.width,
                      compareView_.render.height, 100.0 * compareRow_ / compareView_.render.height);
    } else if (reference_.running()) {
      st.compareState =
          fmt::format("the CPU reference at {}x{}: {:.1f} s", compareView_.render.width,
                      compareView_.render.height, reference_.seconds());
    } else if (!compareError_.empty()) {
      st.compareState = compareError_;
    }
    if (compared_) {
      const CompareResult& r = compared_->result;
      const CameraSettings& at = compared_->camera;
      st.compareLines.push_back(fmt::format("{}x{} at {} in {:.2f} s", r.width, r.height,
                                            vec(at.position), compared_->seconds));
      st.compareLines.push_back(fmt::format("fates: {} of {} differ ({:.3f} %)", r.fateMismatches,
                                            r.pixels, 100.0 * r.fateDisagreement));
      const auto dist = [](const char* what, const Distribution& d) {
        return d.count > 0 ? fmt::format("{}: p99 {:.3g} px, max {:.3g} px ({} px)", what, d.p99,
                                         d.max, d.count)
                           : fmt::format("{}: no pixel in both", what);
      };
      st.compareLines.push_back(dist("escape", r.escapeErrorPixels));
      st.compareLines.push_back(r.hitMeasured ? dist("hit", r.hitErrorPixels)
                                              : "hit: not measured (" + r.hitNote + ")");
      st.compareLines.push_back(fmt::format("colour: PSNR {:.1f} dB, SSIM {:.4f}", r.psnr, r.ssim));
    }
    st.differenceShown = showDifference_;
    st.differenceAvailable = compared_.has_value();
    const CameraSettings c = flight_->camera();
    st.camera = fmt::format("camera {} speed {:.3g}/s", vec(c.position), flight_->speed());
    ImGui_ImplVulkan_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    const HudLayout layout = buildHud(st, actions_, compareHeight_);
    if (printHudButtons_ && layout.buttons != hudButtons_) {
      hudButtons_ = layout.buttons;
      for (const HudButton& b : hudButtons_)
        std::fprintf(stderr, "bendray view: HUD button for key %d at %.0f,%.0f-%.0f,%.0f\n", b.key,
                     b.x0, b.y0, b.x1, b.y1);
      std::fflush(stderr);
    }
    ImGui::Render();
  }
  if (showDifference_ && compared_)
    presenter_->present(difference_.bgra.data(), difference_.width, difference_.height, hud);
  else if (display_.width > 0)
    presenter_->present(displayPass_->bgra(), display_.width, display_.height, hud);
  const std::vector<int> actions = std::move(actions_);
  actions_.clear();
  for (int key : actions) onKey(key);
}

int Viewer::run() {
  initWindowSystem();
  Scene scene = loadScene(o_.scene, o_.overrides);
  std::error_code ec;
  sceneTime_ = std::filesystem::last_write_time(o_.scene, ec);
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
  const int w = o_.width > 0 ? o_.width : scene.render.width;
  const int h = o_.height > 0 ? o_.height : scene.render.height;
  window_ = glfwCreateWindow(w, h, "bendray view", nullptr, nullptr);
  if (!window_) throw RuntimeError("bendray view: cannot open a window");
  glfwSetWindowUserPointer(window_, this);
  glfwSetKeyCallback(window_, [](GLFWwindow* win, int key, int, int action, int) {
    if (action == GLFW_PRESS) static_cast<Viewer*>(glfwGetWindowUserPointer(win))->onKey(key);
  });
  glfwSetScrollCallback(window_, [](GLFWwindow* win, double, double dy) {
    static_cast<Viewer*>(glfwGetWindowUserPointer(win))->flight_->scroll(dy);
  });
  if (o_.hud) hudInput_ = std::make_unique<HudInput>(window_);  // chains the callbacks above
  rebuild(scene);
  setTitle();
  std::fprintf(
      stderr,
      "bendray view: %s on %s (W/A/S/D/Q/E fly, left mouse turns, wheel speed, Tab orbit, 1/2/3 "
      "colour/fates/steps, F fp32/fp64, U adaptive/uniform, M model, I integrator, [ ] accuracy, "
      "+/- samples, V compare with the CPU, 4 difference map, C copy camera, P screenshot, R "
      "record, H HUD, Esc quit)\n",
      o_.scene.string().c_str(), renderer_->context().info().name.c_str());
  std::fflush(stderr);
  while (!glfwWindowShouldClose(window_) && !interruptFlag()) {
    glfwPollEvents();
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(window_, &fw, &fh);
    if (fw == 0 || fh == 0) {  // minimised
      glfwWaitEventsTimeout(0.1);
      continue;
    }
    pollReload();
    try {
      frame();
      losses_ = 0;
    } catch (const RuntimeError& e) {
      // SIGINT in the middle of a dispatch (the renderer stops between passes): the loop
      // ends and the viewer exits 0, as between frames.
      if (interruptFlag()) break;
      if (!renderer_->context().lost() || ++losses_ > 3) throw;
      // Device lost: a new device and renderer for the last good scene.
      std::fprintf(stderr, "bendray view: %s; starting the device again\n", e.what());
      const Scene last = scene_;
      rebuild(last);
    }
  }
  cancelCompare(interruptFlag() ? "interrupted" : "the window closed");
  const int status = validationStatus(*renderer_, o_);
  return status;
}

void Viewer::startCompare() {
  reference_.cancel();
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  const int h = compareHeight_, w = compareWidth(h, fw, fh);
  compareView_ = viewScene(scene_, flight_->camera(), w, h);
  comparing_ = true;
  compareRow_ = 0;
  // The pixels are the compared view's until its pass is read back: none of the live view
  // is traced (the overlay keys and the title say so), and it is traced again after.
  traced_ = 0;
  bandRow_ = 0;
  restart_ = true;
  compareError_.clear();
  compared_.reset();
  showDifference_ = false;
  std::fprintf(stderr, "bendray view: comparing the view with the CPU reference at %dx%d\n", w, h);
  std::fflush(stderr);
  setTitle();
}

void Viewer::compareBand() {
  const int w = compareView_.render.width, h = compareView_.render.height;
  const int samples = compareView_.render.samples;
  if (compareRow_ == 0) {
    try {
      renderer_->setView(compareView_.camera, w, h, samples);
    } catch (const RuntimeError& e) {
      comparing_ = false;
      restart_ = true;
      compareError_ = e.what();
      std::fprintf(stderr, "bendray view: cannot compare: %s\n", e.what());
      return;
    }
  }
  // Bands of rows that fit the target frame time, as a still pass (every sample at once).
  const double budget = o_.targetMs > 0 ? 0.8 * o_.targetMs : 1e9;
  const int rows = compareMsPerPixel_ > 0
                       ? std::clamp(static_cast<int>(budget / (compareMsPerPixel_ * w)), 1, h)
                       : 4;
  const auto start = Clock::now();
  renderer_->dispatchView(0, samples, compareRow_, rows);
  const int done = std::min(rows, h - compareRow_);
  compareMsPerPixel_ = msSince(start) / std::max(done * w, 1);
  compareRow_ += done;
  if (compareRow_ < h) return;
  comparing_ = false;
  restart_ = true;  // the live view from sample 0 again
  reference_.start(compareView_, renderer_->viewFilm());
  std::fprintf(stderr,
               "bendray view: the view is traced on Vulkan; the CPU reference renders in "
               "the background\n");
  std::fflush(stderr);
  setTitle();
}

void Viewer::pollCompare() {
  std::optional<BackgroundReference::Outcome> out = reference_.take();
  if (!out) return;
  if (!out->ok) {
    compareError_ = "the CPU reference failed: " + out->error;
    std::fprintf(stderr, "bendray view: %s\n", compareError_.c_str());
    std::fflush(stderr);
    setTitle();
    return;
  }
  compared_ = std::move(out);
  differenceDisplay(compared_->result, difference_);
  showDifference_ = true;
  std::printf("compare: camera %s at %s (CPU %.2f s)\n", vec(compared_->camera.position).c_str(),
              compareLine(compared_->result).c_str(), compared_->seconds);
  std::fflush(stdout);
  setTitle();
}

void Viewer::cancelCompare(const char* why) {
  const bool pending = comparing_;
  comparing_ = false;
  if (reference_.cancel() || pending) {
    std::fprintf(stderr, "bendray view: the comparison with the CPU reference is cancelled (%s)\n",
                 why);
    std::fflush(stderr);
  }
  if (pending) restart_ = true;
}

}  // namespace

std::string cameraToml(const CameraSettings& c) {
  return fmt::format("[camera]\nposition = {}\nlook_at = {}\nup = {}\nfov = {:.9g}\n",
                     vec(c.position), vec(c.lookAt), vec(c.up), c.fov);
}

int runViewer(const ViewerOptions& options) {
  if (options.headless) return runHeadless(options);
  Viewer viewer(options);
  return viewer.run();
}

}  // namespace bendray
