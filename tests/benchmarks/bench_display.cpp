// The viewer's frame to display bytes: the display pass on the device (vulkan/display_pass.h)
// against what the viewer did before it, the pixel records read back and converted on the
// host (viewPixels + toDisplay). One traced 1280x720 view of the sky benchmark (straight
// rays: the pixels are what is measured, not the rays); wall clock a conversion.
// Run from the source root (or set BENDRAY_SOURCE_DIR); docs/benchmarks.md has the command.
#include "loader/scene_loader.h"
#include "viewer/display.h"
#include "vulkan/display_pass.h"
#include "vulkan/vulkan_renderer.h"

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

using namespace bendray;

namespace {

VulkanRenderer& tracedView() {
  static std::unique_ptr<VulkanRenderer> renderer = [] {
    const char* root = std::getenv("BENDRAY_SOURCE_DIR");
    const std::filesystem::path file =
        std::filesystem::path(root ? root : ".") / "scenes/bench/schwarzschild_sky.toml";
    Scene scene =
        loadScene(file, {"spacetime.model=flat", "render.width=1280", "render.height=720"});
    auto r = std::make_unique<VulkanRenderer>(scene);
    r->setView(scene.camera, 1280, 720, 1);
    r->dispatchView(0, 1);
    return r;
  }();
  return *renderer;
}

// Arg: the overlay (0 colour, 1 fates, 2 steps).
void BM_DisplayPass(benchmark::State& state) {
  VulkanRenderer& renderer = tracedView();
  DisplayPass pass(renderer);
  const auto overlay = static_cast<Overlay>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(pass.run(overlay, 1.0, 1));
  state.SetItemsProcessed(state.iterations() * 1280 * 720);
}
BENCHMARK(BM_DisplayPass)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DisplayOnTheHost(benchmark::State& state) {
  VulkanRenderer& renderer = tracedView();
  DisplayFrame frame;
  const auto overlay = static_cast<Overlay>(state.range(0));
  for (auto _ : state) {
    toDisplay(renderer.viewPixels(), 1280, 720, overlay, 1.0, 1, frame);
    benchmark::DoNotOptimize(frame.bgra.data());
  }
  state.SetItemsProcessed(state.iterations() * 1280 * 720);
}
BENCHMARK(BM_DisplayOnTheHost)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
