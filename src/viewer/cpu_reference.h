// "Compare this view with the CPU reference" (docs/viewer.md, "Comparing with the CPU"):
// the view (its camera, the scene with the live switches) at a small resolution, rendered
// by the CPU reference renderer as `render --backend cpu` renders it and by the Vulkan
// renderer into a film of the same size, and the two compared by `bendray compare`'s own
// code (compareFilms: fates, escape and hit-point error in pixels). In the window the CPU
// side runs on a worker thread (BackgroundReference) while the viewer goes on drawing;
// headless, at sampled frames of the flight.
#pragma once

#include "analysis/compare.h"
#include "image/film.h"
#include "scene/scene.h"

#include <atomic>
#include <chrono>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace bendray {

class VulkanRenderer;

// The scene `render` is given for this view: `scene` with `camera` and width x height.
Scene viewScene(const Scene& scene, const CameraSettings& camera, int width, int height);

// The width of a compared view `height` rows high with the aspect of a width x height
// frame (the field of view is vertical, so the same aspect is the same view).
int compareWidth(int height, int frameWidth, int frameHeight);

// The CPU reference of a view scene (CpuRenderer, every sample of render.samples). Stops
// between tiles when `cancel` (or SIGINT) is set: RuntimeError "interrupted".
Film renderCpuReference(const Scene& view, const std::atomic<bool>* cancel = nullptr);

// The Vulkan renderer's film of the view (setView, dispatchView of render.samples,
// viewFilm): the AOVs `render --backend vulkan` writes. The renderer's view is left at it.
Film renderVulkanView(VulkanRenderer& renderer, const Scene& view);

// compareFilms with the CPU film as the reference and the Vulkan film as the test.
CompareResult compareWithReference(const Film& cpu, const Film& vulkan);

// The numbers on one line: "160x90: fates 2 of 14400 differ (0.0139%), escape p99 0.031
// px (13210 px), hit p99 0.018 px (802 px), PSNR 38.2 dB".
std::string compareLine(const CompareResult& r);

// The CPU side of a comparison on a worker thread: start() renders the reference and
// compares it with the Vulkan film given; take() hands the outcome over once. cancel()
// (also on destruction) stops the render between tiles and joins the thread.
class BackgroundReference {
 public:
  struct Outcome {
    bool ok = false;
    std::string error;  // when not ok
    CompareResult result;
    CameraSettings camera;
    double seconds = 0;  // the CPU render and the comparison
  };

  BackgroundReference() = default;
  ~BackgroundReference() { cancel(); }
  BackgroundReference(const BackgroundReference&) = delete;
  BackgroundReference& operator=(const BackgroundReference&) = delete;

  // Cancels a running comparison and starts one of `view` against `vulkan`.
  void start(Scene view, Film vulkan);
  // True when a comparison was dropped: running (now stopped), or finished and not taken.
  bool cancel();
  bool running() const { return thread_.joinable() && !finished_.load(); }
  double seconds() const;  // since start()
  // The finished comparison, once (nullopt while running or when none finished).
  std::optional<Outcome> take();

 private:
  std::thread thread_;
  std::atomic<bool> cancel_{false}, finished_{false};
  std::chrono::steady_clock::time_point started_{};
  std::mutex mutex_;
  std::optional<Outcome> outcome_;
};

}  // namespace bendray
