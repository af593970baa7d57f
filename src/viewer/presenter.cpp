#include "viewer/presenter.h"

#include "core/error.h"
#include "vulkan/command_buffer.h"

#include <fmt/format.h>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cstring>
#include <limits>

namespace bendray {

namespace {

void glfwErrorMessage(int code, const char* text) {
  std::fprintf(stderr, "bendray view: GLFW error %d: %s\n", code, text ? text : "");
}

// 8-bit formats whose bytes the viewer writes as they are (sRGB-encoded values either
// stored as they are, UNORM, or decoded and encoded again by the blit, SRGB).
bool usableFormat(VkFormat f) {
  return f == VK_FORMAT_B8G8R8A8_UNORM || f == VK_FORMAT_B8G8R8A8_SRGB;
}

}  // namespace

void initWindowSystem() {
  static bool done = false;
  if (done) return;
  glfwSetErrorCallback(glfwErrorMessage);
  if (glfwInit() != GLFW_TRUE)
    throw RuntimeError(
        "bendray view: cannot open the window system (no display? set DISPLAY, or use --headless)");
  if (glfwVulkanSupported() != GLFW_TRUE)
    throw RuntimeError("bendray view: GLFW finds no Vulkan loader for windows");
  done = true;
}

std::vector<std::string> windowInstanceExtensions() {
  std::uint32_t n = 0;
  const char** names = glfwGetRequiredInstanceExtensions(&n);
  if (!names) throw RuntimeError("bendray view: Vulkan cannot draw into windows of this display");
  return std::vector<std::string>(names, names + n);
}

Presenter::Presenter(vk::Context& context, GLFWwindow* window, bool hud)
    : context_(context), window_(window), wantHud_(hud) {
  try {
    context_.check(glfwCreateWindowSurface(context_.instance(), window_, nullptr, &surface_),
                   "glfwCreateWindowSurface");
    VkBool32 supported = VK_FALSE;
    vkGetPhysicalDeviceSurfaceSupportKHR(context_.physicalDevice(), context_.queueFamily(),
                                         surface_, &supported);
    if (!supported)
      throw RuntimeError(
          fmt::format("bendray view: {}'s compute queue family cannot present to this window",
                      context_.info().name));
    VkFenceCreateInfo fence{};
    fence.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
    context_.check(vkCreateFence(context_.device(), &fence, nullptr, &acquired_), "vkCreateFence");
    createSwapchain();
  } catch (...) {
    hud_.reset();
    releaseTransfer();
    releaseSwapchain();
    if (acquired_) vkDestroyFence(context_.device(), acquired_, nullptr);
    if (surface_) vkDestroySurfaceKHR(context_.instance(), surface_, nullptr);
    throw;
  }
}

Presenter::~Presenter() {
  if (!context_.abandoned()) vkDeviceWaitIdle(context_.device());
  hud_.reset();
  releaseTransfer();
  releaseSwapchain();
  if (acquired_) vkDestroyFence(context_.device(), acquired_, nullptr);
  if (surface_) vkDestroySurfaceKHR(context_.instance(), surface_, nullptr);
}

void Presenter::createSwapchain() {
  VkPhysicalDevice gpu = context_.physicalDevice();
  VkSurfaceCapabilitiesKHR caps{};
  context_.check(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(gpu, surface_, &caps),
                 "vkGetPhysicalDeviceSurfaceCapabilitiesKHR");
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  if (caps.currentExtent.width != std::numeric_limits<std::uint32_t>::max()) {
    extent_ = caps.currentExtent;
  } else {
    extent_.width = std::clamp<std::uint32_t>(static_cast<std::uint32_t>(fw),
                                              caps.minImageExtent.width, caps.maxImageExtent.width);
    extent_.height = std::clamp<std::uint32_t>(
        static_cast<std::uint32_t>(fh), caps.minImageExtent.height, caps.maxImageExtent.height);
  }
  if (extent_.width == 0 || extent_.height == 0) return;  // minimised: made when it comes back
  if (!(caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_DST_BIT))
    throw RuntimeError("bendray view: the window's swapchain images cannot be copied into");
  std::uint32_t n = 0;
  vkGetPhysicalDeviceSurfaceFormatsKHR(gpu, surface_, &n, nullptr);
  std::vector<VkSurfaceFormatKHR> formats(n);
  vkGetPhysicalDeviceSurfaceFormatsKHR(gpu, surface_, &n, formats.data());
  // B8G8R8A8_UNORM first: lavapipe lists the sRGB format first, but only UNORM can also be
  // a storage image, and the bytes are sRGB-encoded already.
  const VkSurfaceFormatKHR* chosen = nullptr;
  for (const VkSurfaceFormatKHR& f : formats)
    if (f.format == VK_FORMAT_B8G8R8A8_UNORM) chosen = &f;
  for (const VkSurfaceFormatKHR& f : formats)
    if (!chosen && usableFormat(f.format)) chosen = &f;
  if (!chosen) throw RuntimeError("bendray view: the window offers no 8-bit BGRA swapchain format");
  format_ = chosen->format;
  VkFormatProperties props{};
  vkGetPhysicalDeviceFormatProperties(gpu, format_, &props);
  if (!(props.optimalTilingFeatures & VK_FORMAT_FEATURE_BLIT_DST_BIT) ||
      !(props.optimalTilingFeatures & VK_FORMAT_FEATURE_BLIT_SRC_BIT))
    throw RuntimeError("bendray view: the device cannot blit into the window's images");
  std::uint32_t m = 0;
  vkGetPhysicalDeviceSurfacePresentModesKHR(gpu, surface_, &m, nullptr);
  std::vector<VkPresentModeKHR> modes(m);
  vkGetPhysicalDeviceSurfacePresentModesKHR(gpu, surface_, &m, modes.data());
  // Frames as fast as they come (the frame time is what the viewer measures and holds):
  // mailbox, else immediate, else FIFO (always there).
  VkPresentModeKHR mode = VK_PRESENT_MODE_FIFO_KHR;
  for (VkPresentModeKHR want : {VK_PRESENT_MODE_IMMEDIATE_KHR, VK_PRESENT_MODE_MAILBOX_KHR})
    if (std::find(modes.begin(), modes.end(), want) != modes.end()) mode = want;
  VkSwapchainCreateInfoKHR info{};
  info.sType = VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR;
  info.surface = surface_;
  info.minImageCount = std::max(caps.minImageCount, 2u);
  if (caps.maxImageCount > 0) info.minImageCount = std::min(info.minImageCount, caps.maxImageCount);
  info.imageFormat = format_;
  info.imageColorSpace = chosen->colorSpace;
  info.imageExtent = extent_;
  info.imageArrayLayers = 1;
  const bool hud = wantHud_ && (caps.supportedUsageFlags & VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT);
  info.imageUsage =
      VK_IMAGE_USAGE_TRANSFER_DST_BIT | (hud ? VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT : 0);
  info.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
  info.preTransform = caps.currentTransform;
  info.compositeAlpha =
      (caps.supportedCompositeAlpha & VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR)
          ? VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR
          : static_cast<VkCompositeAlphaFlagBitsKHR>(caps.supportedCompositeAlpha &
                                                     (~caps.supportedCompositeAlpha + 1));
  info.presentMode = mode;
  info.clipped = VK_TRUE;
  context_.check(vkCreateSwapchainKHR(context_.device(), &info, nullptr, &swapchain_),
                 "vkCreateSwapchainKHR");
  std::uint32_t count = 0;
  vkGetSwapchainImagesKHR(context_.device(), swapchain_, &count, nullptr);
  images_.resize(count);
  vkGetSwapchainImagesKHR(context_.device(), swapchain_, &count, images_.data());
  if (hud) {
    if (!hud_) hud_ = std::make_unique<HudRenderer>(context_, format_, count);
    hud_->setImages(images_, extent_);
  }
}

void Presenter::releaseSwapchain() {
  if (swapchain_) vkDestroySwapchainKHR(context_.device(), swapchain_, nullptr);
  swapchain_ = VK_NULL_HANDLE;
  images_.clear();
}

void Presenter::prepareTransfer(int width, int height) {
  if (transfer_ && transferWidth_ == width && transferHeight_ == height) return;
  releaseTransfer();
  VkDevice device = context_.device();
  const VkDeviceSize bytes = static_cast<VkDeviceSize>(width) * height * 4;
  VkBufferCreateInfo b{};
  b.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  b.size = bytes;
  b.usage = VK_BUFFER_USAGE_TRANSFER_SRC_BIT;
  b.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  context_.check(vkCreateBuffer(device, &b, nullptr, &staging_), "vkCreateBuffer");
  VkMemoryRequirements req{};
  vkGetBufferMemoryRequirements(device, staging_, &req);
  VkMemoryAllocateInfo a{};
  a.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
  a.allocationSize = req.size;
  a.memoryTypeIndex = context_.memoryType(req.memoryTypeBits, vk::kHostVisible);
  context_.check(vkAllocateMemory(device, &a, nullptr, &stagingMemory_), "vkAllocateMemory");
  context_.check(vkBindBufferMemory(device, staging_, stagingMemory_, 0), "vkBindBufferMemory");
  context_.check(vkMapMemory(device, stagingMemory_, 0, bytes, 0, &mapped_), "vkMapMemory");

  VkImageCreateInfo i{};
  i.sType = VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO;
  i.imageType = VK_IMAGE_TYPE_2D;
  i.format = format_;
  i.extent = {static_cast<std::uint32_t>(width), static_cast<std::uint32_t>(height), 1};
  i.mipLevels = 1;
  i.arrayLayers = 1;
  i.samples = VK_SAMPLE_COUNT_1_BIT;
  i.tiling = VK_IMAGE_TILING_OPTIMAL;
  i.usage = VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
  i.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  i.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  context_.check(vkCreateImage(device, &i, nullptr, &transfer_), "vkCreateImage");
  vkGetImageMemoryRequirements(device, transfer_, &req);
  a.allocationSize = req.size;
  const int local = context_.findMemoryType(req.memoryTypeBits, vk::kDeviceLocal);
  a.memoryTypeIndex =
      local >= 0 ? static_cast<std::uint32_t>(local) : context_.memoryType(req.memoryTypeBits, 0);
  context_.check(vkAllocateMemory(device, &a, nullptr, &transferMemory_), "vkAllocateMemory");
  context_.check(vkBindImageMemory(device, transfer_, transferMemory_, 0), "vkBindImageMemory");
  transferWidth_ = width;
  transferHeight_ = height;
}

void Presenter::releaseTransfer() {
  VkDevice device = context_.device();
  if (transfer_) vkDestroyImage(device, transfer_, nullptr);
  if (transferMemory_) vkFreeMemory(device, transferMemory_, nullptr);
  if (staging_) vkDestroyBuffer(device, staging_, nullptr);
  if (stagingMemory_) vkFreeMemory(device, stagingMemory_, nullptr);
  transfer_ = VK_NULL_HANDLE, transferMemory_ = VK_NULL_HANDLE;
  staging_ = VK_NULL_HANDLE, stagingMemory_ = VK_NULL_HANDLE, mapped_ = nullptr;
  transferWidth_ = transferHeight_ = 0;
}

namespace {

void barrier(VkCommandBuffer cb, VkImage image, VkImageLayout from, VkImageLayout to,
             VkAccessFlags srcAccess, VkAccessFlags dstAccess) {
  VkImageMemoryBarrier b{};
  b.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcAccessMask = srcAccess;
  b.dstAccessMask = dstAccess;
  b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT,
                       VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, 0, 0,
                       nullptr, 0, nullptr, 1, &b);
}

}  // namespace

bool Presenter::present(const std::uint8_t* bgra, int width, int height, bool drawHud) {
  if (!bgra) return false;
  return presentFrom(VK_NULL_HANDLE, bgra, width, height, drawHud);
}

bool Presenter::present(const vk::Buffer& bgra, int width, int height, bool drawHud) {
  if (bgra.size() < static_cast<std::size_t>(width) * height * 4)
    throw RuntimeError("bendray view: the display buffer is smaller than the frame");
  return presentFrom(bgra.handle(), nullptr, width, height, drawHud);
}

bool Presenter::presentFrom(VkBuffer source, const std::uint8_t* host, int width, int height,
                            bool drawHud) {
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  if (fw == 0 || fh == 0) return false;         // minimised
  if (width <= 0 || height <= 0) return false;  // nothing traced yet
  if (!swapchain_ || static_cast<std::uint32_t>(fw) != extent_.width ||
      static_cast<std::uint32_t>(fh) != extent_.height) {
    if (!context_.abandoned()) vkDeviceWaitIdle(context_.device());
    releaseSwapchain();
    createSwapchain();
    if (!swapchain_) return false;
  }
  VkDevice device = context_.device();
  std::uint32_t index = 0;
  VkResult r =
      vkAcquireNextImageKHR(device, swapchain_, 1000000000ull, VK_NULL_HANDLE, acquired_, &index);
  if (r == VK_ERROR_OUT_OF_DATE_KHR) {
    vkDeviceWaitIdle(device);
    releaseSwapchain();
    createSwapchain();
    return false;
  }
  if (r != VK_SUBOPTIMAL_KHR) context_.check(r, "vkAcquireNextImageKHR");
  context_.check(vkWaitForFences(device, 1, &acquired_, VK_TRUE, 1000000000ull), "vkWaitForFences");
  context_.check(vkResetFences(device, 1, &acquired_), "vkResetFences");

  prepareTransfer(width, height);
  if (host) std::memcpy(mapped_, host, static_cast<std::size_t>(width) * height * 4);
  vk::CommandBuffer commands = context_.beginCommands();
  VkCommandBuffer cb = commands.handle();
  if (source) {
    // The display pass's writes (an earlier submission) visible to the copy.
    vk::memoryBarrier(cb, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT,
                      VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
  }
  barrier(cb, transfer_, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0,
          VK_ACCESS_TRANSFER_WRITE_BIT);
  VkBufferImageCopy copy{};
  copy.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  copy.imageExtent = {static_cast<std::uint32_t>(width), static_cast<std::uint32_t>(height), 1};
  vkCmdCopyBufferToImage(cb, source ? source : staging_, transfer_,
                         VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &copy);
  barrier(cb, transfer_, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
          VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_TRANSFER_READ_BIT);
  VkImage target = images_[index];
  barrier(cb, target, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0,
          VK_ACCESS_TRANSFER_WRITE_BIT);
  VkImageBlit blit{};
  blit.srcSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  blit.srcOffsets[1] = {width, height, 1};
  blit.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  blit.dstOffsets[1] = {static_cast<std::int32_t>(extent_.width),
                        static_cast<std::int32_t>(extent_.height), 1};
  const bool same = static_cast<std::uint32_t>(width) == extent_.width &&
                    static_cast<std::uint32_t>(height) == extent_.height;
  vkCmdBlitImage(cb, transfer_, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, target,
                 VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &blit,
                 same ? VK_FILTER_NEAREST : VK_FILTER_LINEAR);
  if (drawHud && hud_) hud_->record(cb, index);  // ends in PRESENT_SRC_KHR
  else
    barrier(cb, target, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR,
            VK_ACCESS_TRANSFER_WRITE_BIT, 0);
  context_.submitAndWait(std::move(commands));

  VkPresentInfoKHR info{};
  info.sType = VK_STRUCTURE_TYPE_PRESENT_INFO_KHR;
  info.swapchainCount = 1;
  info.pSwapchains = &swapchain_;
  info.pImageIndices = &index;
  VkQueue queue = context_.queue();
  r = vkQueuePresentKHR(queue, &info);
  if (r == VK_ERROR_OUT_OF_DATE_KHR || r == VK_SUBOPTIMAL_KHR) {
    vkDeviceWaitIdle(device);
    releaseSwapchain();
    createSwapchain();
    return r == VK_SUBOPTIMAL_KHR;
  }
  context_.check(r, "vkQueuePresentKHR");
  return true;
}

}  // namespace bendray
