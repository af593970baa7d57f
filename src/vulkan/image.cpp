#include "vulkan/image.h"

#include "core/error.h"
#include "vulkan/buffer.h"

#include <fmt/format.h>

#include <utility>

namespace bendray::vk {

Image::Image(Context& context, std::uint32_t width, std::uint32_t height, const float* rgba,
             std::string purpose)
    : context_(context), purpose_(std::move(purpose)), width_(width), height_(height) {
  try {
    create(rgba);
  } catch (...) {
    release();
    throw;
  }
}

Image::~Image() { release(); }

void Image::release() {
  if (context_.abandoned()) return;  // a hung submission may still use it (Context::abandoned)
  const VkDevice d = context_.device();
  if (sampler_) vkDestroySampler(d, sampler_, nullptr);
  if (view_) vkDestroyImageView(d, view_, nullptr);
  if (image_) vkDestroyImage(d, image_, nullptr);
  if (memory_) vkFreeMemory(d, memory_, nullptr);
  sampler_ = VK_NULL_HANDLE, view_ = VK_NULL_HANDLE, image_ = VK_NULL_HANDLE,
  memory_ = VK_NULL_HANDLE;
}

void Image::create(const float* rgba) {
  const std::uint32_t largest = context_.maxImageDimension2D();
  if (width_ > largest || height_ > largest)
    throw RuntimeError(
        fmt::format("Vulkan: {} is {} x {} texels, larger than {} can sample (maxImageDimension2D "
                    "{}): use a smaller image, or --backend cpu",
                    purpose_, width_, height_, context_.info().name, largest));
  const VkDevice d = context_.device();
  VkImageCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO;
  info.imageType = VK_IMAGE_TYPE_2D;
  info.format = VK_FORMAT_R32G32B32A32_SFLOAT;
  info.extent = {width_, height_, 1};
  info.mipLevels = 1;
  info.arrayLayers = 1;
  info.samples = VK_SAMPLE_COUNT_1_BIT;
  info.tiling = VK_IMAGE_TILING_OPTIMAL;
  info.usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  context_.check(vkCreateImage(d, &info, nullptr, &image_), "vkCreateImage");
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(d, image_, &req);
  int type = context_.findMemoryType(req.memoryTypeBits, kDeviceLocal);
  if (type < 0) type = context_.findMemoryType(req.memoryTypeBits, 0);
  if (type < 0) throw RuntimeError(fmt::format("Vulkan: no memory type can hold {}", purpose_));
  VkMemoryAllocateInfo alloc{};
  alloc.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
  alloc.allocationSize = req.size;
  alloc.memoryTypeIndex = static_cast<std::uint32_t>(type);
  const VkResult r = vkAllocateMemory(d, &alloc, nullptr, &memory_);
  if (r == VK_ERROR_OUT_OF_DEVICE_MEMORY || r == VK_ERROR_OUT_OF_HOST_MEMORY)
    throw RuntimeError(fmt::format(
        "Vulkan: out of {} memory ({}) allocating {} for {} on {}: use a smaller image, "
        "or --backend cpu",
        r == VK_ERROR_OUT_OF_HOST_MEMORY ? "host" : "device", resultName(r), formatBytes(req.size),
        purpose_, context_.info().name));
  context_.check(r, "vkAllocateMemory");
  context_.check(vkBindImageMemory(d, image_, memory_, 0), "vkBindImageMemory");

  // The texels through a staging buffer: undefined -> transfer destination, the copy,
  // then shader-read-only for the kernels.
  const std::size_t bytes = std::size_t{width_} * height_ * 4 * sizeof(float);
  Buffer staging(context_, bytes, purpose_ + " (staging)", Placement::Host);
  staging.upload(rgba, bytes);
  CommandBuffer recording = context_.beginCommands();
  const VkCommandBuffer commands = recording.handle();
  VkImageMemoryBarrier toTransfer{};
  toTransfer.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER;
  toTransfer.srcAccessMask = 0;
  toTransfer.dstAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  toTransfer.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  toTransfer.newLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
  toTransfer.srcQueueFamilyIndex = toTransfer.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  toTransfer.image = image_;
  toTransfer.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_HOST_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0,
                       nullptr, 0, nullptr, 1, &toTransfer);
  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {width_, height_, 1};
  vkCmdCopyBufferToImage(commands, staging.handle(), image_, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                         1, &region);
  VkImageMemoryBarrier toShader = toTransfer;
  toShader.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  toShader.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
  toShader.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
  toShader.newLayout = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
  vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 0, nullptr, 0, nullptr, 1,
                       &toShader);
  context_.submitAndWait(std::move(recording));

  VkImageViewCreateInfo view{};
  view.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO;
  view.image = image_;
  view.viewType = VK_IMAGE_VIEW_TYPE_2D;
  view.format = VK_FORMAT_R32G32B32A32_SFLOAT;
  view.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  context_.check(vkCreateImageView(d, &view, nullptr, &view_), "vkCreateImageView");
  // texelFetch ignores filtering and addressing; nearest and clamp are what every
  // format supports.
  VkSamplerCreateInfo sampler{};
  sampler.sType = VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO;
  sampler.magFilter = sampler.minFilter = VK_FILTER_NEAREST;
  sampler.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
  sampler.addressModeU = sampler.addressModeV = sampler.addressModeW =
      VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  sampler.maxLod = 0.0f;
  context_.check(vkCreateSampler(d, &sampler, nullptr, &sampler_), "vkCreateSampler");
}

}  // namespace bendray::vk
