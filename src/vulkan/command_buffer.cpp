#include "vulkan/command_buffer.h"

#include <utility>

namespace bendray::vk {

CommandBuffer::CommandBuffer(CommandBuffer&& other) noexcept
    : device_(other.device_), pool_(other.pool_),
      handle_(std::exchange(other.handle_, VK_NULL_HANDLE)) {}

CommandBuffer& CommandBuffer::operator=(CommandBuffer&& other) noexcept {
  if (this != &other) {
    free();
    device_ = other.device_;
    pool_ = other.pool_;
    handle_ = std::exchange(other.handle_, VK_NULL_HANDLE);
  }
  return *this;
}

void CommandBuffer::free() {
  if (handle_) vkFreeCommandBuffers(device_, pool_, 1, &handle_);
  handle_ = VK_NULL_HANDLE;
}

void memoryBarrier(VkCommandBuffer commands, VkPipelineStageFlags srcStages,
                   VkAccessFlags srcAccess, VkPipelineStageFlags dstStages,
                   VkAccessFlags dstAccess) {
  VkMemoryBarrier barrier{};
  barrier.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  barrier.srcAccessMask = srcAccess;
  barrier.dstAccessMask = dstAccess;
  vkCmdPipelineBarrier(commands, srcStages, dstStages, 0, 1, &barrier, 0, nullptr, 0, nullptr);
}

}  // namespace bendray::vk
