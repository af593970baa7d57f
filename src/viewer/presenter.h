// The viewer's window on the screen (docs/viewer.md, "How a frame reaches the screen"): a
// GLFW window, its Vulkan surface and a swapchain on the compute renderer's own device
// and queue family (vk::Context), and a transfer image the frame's 8-bit pixels are
// copied into (from the display pass's buffer on the device, or from the host for a
// difference map) and blitted from (scaled up, filtered) into the acquired swapchain
// image. Every step is one submission the host waits for.
#pragma once

#include "viewer/hud.h"
#include "vulkan/buffer.h"
#include "vulkan/context.h"

#include <vulkan/vulkan.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

struct GLFWwindow;

namespace bendray {

// GLFW set up for Vulkan windows (glfwInit once); RuntimeError without a display.
void initWindowSystem();
// The instance extensions a window surface needs (GLFW's list).
std::vector<std::string> windowInstanceExtensions();

class Presenter {
 public:
  // With `hud`, the swapchain images are also colour attachments and the HUD's draw data
  // (ImGui::Render of the frame) is drawn over the frame when present() is asked to.
  Presenter(vk::Context& context, GLFWwindow* window, bool hud);
  ~Presenter();
  Presenter(const Presenter&) = delete;
  Presenter& operator=(const Presenter&) = delete;

  // Shows `bgra` (width x height, rows from the top) stretched over the window. False when
  // nothing was shown (the window is minimised, or the swapchain was out of date and has
  // been made again for the next frame).
  bool present(const std::uint8_t* bgra, int width, int height, bool drawHud = false);
  // The same from a buffer on the device (vulkan/display_pass.h): nothing is copied
  // through the host.
  bool present(const vk::Buffer& bgra, int width, int height, bool drawHud = false);
  VkFormat format() const { return format_; }
  int width() const { return static_cast<int>(extent_.width); }
  int height() const { return static_cast<int>(extent_.height); }

 private:
  // `source` the buffer on the device to copy from, or VK_NULL_HANDLE for `host`'s bytes.
  bool presentFrom(VkBuffer source, const std::uint8_t* host, int width, int height, bool drawHud);
  void createSwapchain();
  void releaseSwapchain();
  void prepareTransfer(int width, int height);
  void releaseTransfer();

  vk::Context& context_;
  GLFWwindow* window_;
  VkSurfaceKHR surface_ = VK_NULL_HANDLE;
  VkSwapchainKHR swapchain_ = VK_NULL_HANDLE;
  VkFormat format_ = VK_FORMAT_UNDEFINED;
  VkExtent2D extent_{0, 0};
  std::vector<VkImage> images_;
  VkFence acquired_ = VK_NULL_HANDLE;
  // The frame's pixels: a host-visible buffer and the image the blit reads.
  VkBuffer staging_ = VK_NULL_HANDLE;
  VkDeviceMemory stagingMemory_ = VK_NULL_HANDLE;
  void* mapped_ = nullptr;
  VkImage transfer_ = VK_NULL_HANDLE;
  VkDeviceMemory transferMemory_ = VK_NULL_HANDLE;
  int transferWidth_ = 0, transferHeight_ = 0;
  bool wantHud_ = false;
  std::unique_ptr<HudRenderer> hud_;
};

}  // namespace bendray
