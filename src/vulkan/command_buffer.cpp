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

}  // namespace bendray::vk
