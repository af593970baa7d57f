// The viewer's display pass (kernels/display.comp, docs/viewer.md "How a frame reaches the
// screen"): a renderer's view pixels to 8-bit sRGB blue-green-red-alpha words in a buffer
// on the device, which the presenter copies into the swapchain image, and the frame's
// counts for the HUD, read back as a few words. A frame so never travels to the host to be
// shown; the pixels' whole records (96 bytes each) stay where the render kernel wrote them.
#pragma once

#include "geodesic/fate.h"
#include "vulkan/buffer.h"
#include "vulkan/compute_kernel.h"

#include <array>
#include <cstdint>
#include <memory>

namespace bendray {

class VulkanRenderer;

// What the viewer shows of a view's pixels (BR_OVERLAY_* in shared/display.h).
enum class Overlay { Colour, Fates, Steps };
const char* toString(Overlay overlay);

// The counts of a converted frame.
struct DisplayCounts {
  int width = 0, height = 0;
  double stepsPerPixel = 0;                      // primary steps per pixel per sample traced
  std::array<std::int64_t, kFateCount> fates{};  // pixels per Fate
};

class DisplayPass {
 public:
  // On the renderer's device; the renderer must outlive the pass. `readable`: the words
  // can be read on the host (downloadBgra; a staging buffer where the device's memory is
  // not host-visible); else they live in device memory alone, for the presenter.
  explicit DisplayPass(VulkanRenderer& renderer, bool readable = false);
  ~DisplayPass();
  DisplayPass(const DisplayPass&) = delete;
  DisplayPass& operator=(const DisplayPass&) = delete;

  // Converts the renderer's view pixels (viewWidth() x viewHeight(), as the last
  // dispatchView left them) into bgra(): the colour times `colourScale` (samples the colour
  // is averaged over / samples traced so far), tone mapped as `render` writes a PNG with
  // exposure 0, or an overlay; the steps per pixel are divided by `samplesTraced`.
  DisplayCounts run(Overlay overlay, double colourScale, int samplesTraced);
  // The last run's words, width x height, rows from the top; bytes blue, green, red,
  // alpha 255 in memory. Device-local; the presenter copies from it.
  vk::Buffer& bgra() { return *bgra_; }
  // The last run's words on the host (copied where the buffer is not mapped), for a pass
  // made readable (tests); RuntimeError otherwise.
  const std::uint32_t* downloadBgra();

 private:
  VulkanRenderer& renderer_;
  bool readable_;
  std::unique_ptr<vk::ComputeKernel> kernel_;
  std::unique_ptr<vk::Buffer> bgra_;
  std::unique_ptr<vk::Buffer> stats_;
};

}  // namespace bendray
