// A 2D image of float RGBA texels (VK_FORMAT_R32G32B32A32_SFLOAT, a format every Vulkan
// device can sample) in device-local memory, filled once through a host-visible staging
// buffer and then read by kernels through the texture path (`sampler2D` and texelFetch,
// with a nearest-texel sampler: the kernel filters itself, in full float precision).
#pragma once

#include "vulkan/context.h"

#include <vulkan/vulkan.h>

#include <cstdint>
#include <string>

namespace bendray::vk {

class Image {
 public:
  // `rgba`: width x height texels, row by row, four floats each.
  Image(Context& context, std::uint32_t width, std::uint32_t height, const float* rgba,
        std::string purpose = "an image");
  ~Image();
  Image(const Image&) = delete;
  Image& operator=(const Image&) = delete;

  VkImageView view() const { return view_; }
  VkSampler sampler() const { return sampler_; }

 private:
  void create(const float* rgba);
  void release();

  Context& context_;
  std::string purpose_;
  std::uint32_t width_, height_;
  VkImage image_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkImageView view_ = VK_NULL_HANDLE;
  VkSampler sampler_ = VK_NULL_HANDLE;
};

}  // namespace bendray::vk
