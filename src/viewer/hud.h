// The viewer's heads-up display (docs/viewer.md, "The HUD"), drawn with Dear ImGui
// (Debian's libimgui-dev: its GLFW and Vulkan backends) over the frame in the swapchain
// image: frame and GPU time, resolution, samples, steps per pixel, fates, the live
// switches and the outputs. Its controls do what the keys do: a click queues the key's
// action, which the viewer runs after the frame is on screen.
#pragma once

#include "vulkan/context.h"

#include <vulkan/vulkan.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

struct GLFWwindow;

namespace bendray {

// What the HUD shows (filled by the viewer each frame).
struct HudStatus {
  double frameMs = 0, gpuMs = 0, stepsPerPixel = 0;
  int renderWidth = 0, renderHeight = 0, windowWidth = 0, windowHeight = 0;
  int traced = 0, target = 0, accumulate = 0;
  std::array<std::int64_t, 5> fates{};
  std::string device, model, integrator, mode, precision, overlay, error, camera;
  double accuracy = 0;
  int orbit = -1, masses = 0;
  bool recording = false;
  // Comparing with the CPU reference: the size a comparison would take, what is running
  // (or why the last failed), the last comparison's numbers, its difference map.
  int compareWidth = 0, compareHeight = 0;
  std::string compareState;
  std::vector<std::string> compareLines;
  bool differenceShown = false, differenceAvailable = false;
};

// A button of the HUD that does what a key does: the key (a GLFW key code) and the
// button's rectangle in the window's pixels, corners (x0, y0) and (x1, y1).
struct HudButton {
  int key = 0;
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool operator==(const HudButton&) const = default;
};

// The HUD panel as buildHud laid it out in this frame: its size in pixels, how far its
// content scrolls (0 when all of it shows) and its key buttons (those scrolled or folded
// out of sight left out).
struct HudLayout {
  float width = 0, height = 0, scrollMaxY = 0;
  std::vector<HudButton> buttons;
};

// ImGui for a window: its context and GLFW backend (which chains the window's own input
// callbacks, so install those first). One per window.
class HudInput {
 public:
  explicit HudInput(GLFWwindow* window);
  ~HudInput();
  HudInput(const HudInput&) = delete;
  HudInput& operator=(const HudInput&) = delete;
};

// ImGui's Vulkan backend on a presenter's device: its render pass over the swapchain
// images (drawn after the frame's blit, the frame kept: load op LOAD).
class HudRenderer {
 public:
  HudRenderer(vk::Context& context, VkFormat format, std::uint32_t imageCount);
  ~HudRenderer();
  HudRenderer(const HudRenderer&) = delete;
  HudRenderer& operator=(const HudRenderer&) = delete;

  // The framebuffers for a (new) swapchain's images.
  void setImages(const std::vector<VkImage>& images, VkExtent2D extent);
  // Records the HUD's draw data into `cb` over image `index`, which is in
  // TRANSFER_DST_OPTIMAL and ends in PRESENT_SRC_KHR.
  void record(VkCommandBuffer cb, std::uint32_t index);

 private:
  void releaseImages();
  vk::Context& context_;
  VkFormat format_;
  std::vector<VkImage> images_;
  VkRenderPass pass_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  std::vector<VkImageView> views_;
  std::vector<VkFramebuffer> framebuffers_;
  VkExtent2D extent_{0, 0};
  bool initialised_ = false;
};

// Builds this frame's HUD (between the viewer's input and the present); the keys of the
// actions its controls asked for are appended to `actions` (GLFW key codes), and its size
// control sets `compareHeight` (the rows of the next comparison with the CPU). The panel is
// never larger than the window (ImGui's display size) less 8 px on each side: past that it
// scrolls, and its sections (switches, overlay, camera, CPU reference) fold.
HudLayout buildHud(const HudStatus& status, std::vector<int>& actions, int& compareHeight);

}  // namespace bendray
