// One primary command buffer from the context's pool, recorded once and submitted once
// (Context::beginCommands, Context::submitAndWait). It owns the Vulkan handle and frees
// it when it goes out of scope, also when an exception leaves that scope, except where a
// hung submission may still be running it (abandon).
#pragma once

#include <vulkan/vulkan.h>

namespace bendray::vk {

class CommandBuffer {
 public:
  CommandBuffer() = default;
  // Takes ownership of `handle`, allocated from `pool` on `device`.
  CommandBuffer(VkDevice device, VkCommandPool pool, VkCommandBuffer handle)
      : device_(device), pool_(pool), handle_(handle) {}
  ~CommandBuffer() { free(); }
  CommandBuffer(CommandBuffer&& other) noexcept;
  CommandBuffer& operator=(CommandBuffer&& other) noexcept;
  CommandBuffer(const CommandBuffer&) = delete;
  CommandBuffer& operator=(const CommandBuffer&) = delete;

  // The handle to record into (VK_NULL_HANDLE once freed, abandoned or moved from).
  VkCommandBuffer handle() const { return handle_; }
  // Returns the buffer to its pool now; nothing to do once freed.
  void free();
  // Gives up the handle without freeing it: the device may still be running it
  // (Context::abandoned), and freeing a pending command buffer is not allowed.
  void abandon() { handle_ = VK_NULL_HANDLE; }

 private:
  VkDevice device_ = VK_NULL_HANDLE;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer handle_ = VK_NULL_HANDLE;
};

// Records a global memory barrier: the writes `srcAccess` of stages `srcStages` earlier in
// submission order (this command buffer and the submissions before it) made available
// and visible to the accesses `dstAccess` of stages `dstStages` after it.
void memoryBarrier(VkCommandBuffer commands, VkPipelineStageFlags srcStages,
                   VkAccessFlags srcAccess, VkPipelineStageFlags dstStages,
                   VkAccessFlags dstAccess);

}  // namespace bendray::vk
