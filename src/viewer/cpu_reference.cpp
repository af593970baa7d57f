#include "viewer/cpu_reference.h"

#include "core/error.h"
#include "cpu/cpu_renderer.h"
#include "vulkan/vulkan_renderer.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace bendray {

Scene viewScene(const Scene& scene, const CameraSettings& camera, int width, int height) {
  Scene view = scene;
  view.camera = camera;
  view.render.width = width;
  view.render.height = height;
  return view;
}

int compareWidth(int height, int frameWidth, int frameHeight) {
  if (frameWidth <= 0 || frameHeight <= 0) return std::max(height, 1);
  return std::max(
      1, static_cast<int>(std::lround(static_cast<double>(height) * frameWidth / frameHeight)));
}

Film renderCpuReference(const Scene& view, const std::atomic<bool>* cancel) {
  CpuRenderer cpu(view);
  RenderOptions options;
  options.quiet = true;
  options.cancel = cancel;
  return cpu.render(options);
}

Film renderVulkanView(VulkanRenderer& renderer, const Scene& view) {
  const int samples = view.render.samples;
  renderer.setView(view.camera, view.render.width, view.render.height, samples);
  renderer.dispatchView(0, samples);
  return renderer.viewFilm();
}

CompareResult compareWithReference(const Film& cpu, const Film& vulkan) {
  CompareOptions options;
  options.referenceName = "cpu";
  options.testName = "vulkan";
  return compareFilms(cpu, vulkan, options);
}

std::string compareLine(const CompareResult& r) {
  std::string s = fmt::format("{}x{}: fates {} of {} differ ({:.4f}%)", r.width, r.height,
                              r.fateMismatches, r.pixels, 100.0 * r.fateDisagreement);
  const Distribution& e = r.escapeErrorPixels;
  if (e.count > 0) s += fmt::format(", escape p99 {:.4g} px ({} px)", e.p99, e.count);
  else s += ", escape: no pixel escaped in both";
  const Distribution& h = r.hitErrorPixels;
  if (r.hitMeasured && h.count > 0) s += fmt::format(", hit p99 {:.4g} px ({} px)", h.p99, h.count);
  else s += ", hit: no pixel hit the same object in both";
  s += std::isfinite(r.psnr) ? fmt::format(", PSNR {:.1f} dB", r.psnr) : ", PSNR inf dB";
  return s;
}

void BackgroundReference::start(Scene view, Film vulkan) {
  cancel();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    outcome_.reset();
  }
  cancel_ = false;
  finished_ = false;
  started_ = std::chrono::steady_clock::now();
  thread_ = std::thread([this, view = std::move(view), vulkan = std::move(vulkan)]() {
    Outcome out;
    out.camera = view.camera;
    try {
      const Film cpu = renderCpuReference(view, &cancel_);
      out.result = compareWithReference(cpu, vulkan);
      out.ok = true;
    } catch (const std::exception& e) {
      out.error = e.what();
    }
    out.seconds = seconds();
    if (!cancel_) {
      std::lock_guard<std::mutex> lock(mutex_);
      outcome_ = std::move(out);
    }
    finished_ = true;
  });
}

bool BackgroundReference::cancel() {
  if (!thread_.joinable()) return false;
  // Running, or finished (SIGINT stops it too) with an outcome nobody took: dropped.
  const bool dropped = !finished_.load();
  cancel_ = true;
  thread_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  const bool untaken = outcome_.has_value();
  outcome_.reset();
  return dropped || untaken;
}

double BackgroundReference::seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
}

std::optional<BackgroundReference::Outcome> BackgroundReference::take() {
  if (!thread_.joinable() || !finished_.load()) return std::nullopt;
  thread_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  std::optional<Outcome> out = std::move(outcome_);
  outcome_.reset();
  return out;
}

}  // namespace bendray
