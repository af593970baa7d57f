#include "vulkan/display_pass.h"

#include "core/error.h"
#include "vulkan/vulkan_renderer.h"

#include <shared/display.h>
#include <shared/gpu_scene.h>

#include <algorithm>
#include <cstring>

#include "display.spv.h"

namespace bendray {

static_assert(static_cast<int>(Overlay::Colour) == BR_OVERLAY_COLOUR &&
              static_cast<int>(Overlay::Fates) == BR_OVERLAY_FATES &&
              static_cast<int>(Overlay::Steps) == BR_OVERLAY_STEPS);
static_assert(sizeof(shared::GpuDisplayPush) == 20);
static_assert(kFateCount == BR_FATE_COUNT);

const char* toString(Overlay overlay) {
  switch (overlay) {
    case Overlay::Colour: return "colour";
    case Overlay::Fates: return "fates";
    case Overlay::Steps: return "steps";
  }
  return "colour";
}

namespace {

std::uint32_t groupsOver(std::size_t pixels) {
  return static_cast<std::uint32_t>(
      (std::max<std::size_t>(pixels, 1) + BR_DISPLAY_GROUP_PIXELS - 1) / BR_DISPLAY_GROUP_PIXELS);
}

}  // namespace

DisplayPass::DisplayPass(VulkanRenderer& renderer, bool readable)
    : renderer_(renderer), readable_(readable) {
  kernel_ = std::make_unique<vk::ComputeKernel>(
      renderer.context(), kDisplaySpv, sizeof(kDisplaySpv),
      std::vector<std::uint32_t>{BR_DISPLAY_BINDING_PIXELS, BR_DISPLAY_BINDING_BGRA,
                                 BR_DISPLAY_BINDING_STATS, BR_DISPLAY_BINDING_PIXELS_1,
                                 BR_DISPLAY_BINDING_PIXELS_1 + 1, BR_DISPLAY_BINDING_PIXELS_1 + 2},
      static_cast<std::uint32_t>(sizeof(shared::GpuDisplayPush)));
}

DisplayPass::~DisplayPass() = default;

DisplayCounts DisplayPass::run(Overlay overlay, double colourScale, int samplesTraced) {
  const int w = renderer_.viewWidth(), h = renderer_.viewHeight();
  const std::size_t pixels = static_cast<std::size_t>(w) * h;
  vk::Context& context = renderer_.context();
  if (!bgra_ || bgra_->size() < pixels * 4)
    bgra_ =
        std::make_unique<vk::Buffer>(context, pixels * 4, "the display pass's pixels",
                                     readable_ ? vk::Placement::Readback : vk::Placement::Device);
  const std::uint32_t groups = groupsOver(pixels);
  const std::size_t words = BR_DISPLAY_STATS_SUMS + static_cast<std::size_t>(groups);
  if (!stats_ || stats_->size() < words * 4)
    stats_ = std::make_unique<vk::Buffer>(context, words * 4, "the display pass's counts",
                                          vk::Placement::Host);
  std::memset(stats_->data(), 0, BR_DISPLAY_STATS_SUMS * 4);
  // The pixel buffers may have grown (setView): bound again every run.
  for (int c = 0; c < BR_CHUNKS; ++c)
    kernel_->bind(static_cast<std::uint32_t>(c == 0 ? BR_DISPLAY_BINDING_PIXELS
                                                    : BR_DISPLAY_BINDING_PIXELS_1 + c - 1),
                  renderer_.pixelChunk(c));
  kernel_->bind(BR_DISPLAY_BINDING_BGRA, *bgra_);
  kernel_->bind(BR_DISPLAY_BINDING_STATS, *stats_);
  shared::GpuDisplayPush push{static_cast<int>(pixels), static_cast<int>(overlay), 0,
                              static_cast<float>(colourScale), renderer_.pixelChunkShift()};
  DisplayCounts out;
  out.width = w, out.height = h;
  kernel_->dispatch(groups, 1, &push);
  if (overlay == Overlay::Steps) {
    push.stage = 1;
    kernel_->dispatch(groups, 1, &push);
  }
  const auto* s = static_cast<const std::uint32_t*>(stats_->data());
  for (int f = 0; f < kFateCount; ++f)
    out.fates[static_cast<std::size_t>(f)] = s[BR_DISPLAY_STATS_FATES + f];
  double steps = 0;
  for (std::size_t g = 0; g < groups; ++g) {
    float sum = 0;
    std::memcpy(&sum, &s[BR_DISPLAY_STATS_SUMS + g], sizeof(float));
    steps += sum;
  }
  out.stepsPerPixel =
      pixels > 0 ? steps / (static_cast<double>(pixels) * std::max(samplesTraced, 1)) : 0;
  return out;
}

const std::uint32_t* DisplayPass::downloadBgra() {
  if (!bgra_ || !readable_)
    throw RuntimeError("the display pass has not run, or was not made readable");
  bgra_->download();
  return static_cast<const std::uint32_t*>(bgra_->data());
}

}  // namespace bendray
