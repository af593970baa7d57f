// A storage buffer the kernels bind and the host fills or reads, placed by where its
// data goes (Placement); `purpose` names it in error messages ("the pixel buffer").
#pragma once

#include "vulkan/context.h"

#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace bendray::vk {

// Where a buffer lives (docs/vulkan.md, "Memory"). Host: host-visible coherent memory,
// mapped (the kernel reads and writes it across the bus on a discrete GPU). Upload:
// written once by the host, read by the kernels: device-local memory, mapped directly
// where the device-local heap is host-visible (lavapipe and other unified-memory devices,
// or a BAR over the whole VRAM), else filled through a host-visible staging buffer and a
// copy. Readback: written by the kernels, read by the host: device-local, mapped directly
// where that memory is also host-cached, else copied into a host-cached staging buffer by
// download(). Device: written and read by the kernels alone (a suspended ray's state):
// device-local memory, never mapped (host memory where the device has none).
enum class Placement { Host, Upload, Readback, Device };

class Buffer {
 public:
  Buffer(Context& context, std::size_t bytes, std::string purpose = "a storage buffer",
         Placement placement = Placement::Host);
  ~Buffer();
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  VkBuffer handle() const { return buffer_; }
  std::size_t size() const { return size_; }
  // The host's view: the buffer itself, or its staging copy.
  void* data() { return mapped_; }
  // Copies into the host's view and, for a staged buffer, on to the device (one submission).
  void upload(const void* source, std::size_t bytes);
  // A staged Readback buffer: copies the device's contents into the host's view (one
  // submission); nothing to do otherwise.
  void download();
  // True when the host's view is a staging copy (a copy moves the data).
  bool staged() const { return staging_ != VK_NULL_HANDLE; }

 private:
  void create();
  void release();
  VkBuffer makeBuffer(VkBufferUsageFlags usage);
  // Allocates `buffer`'s memory in memory type `type` and binds it (mapping it when `map`).
  void bindMemory(VkBuffer buffer, std::uint32_t type, VkDeviceMemory& memory, bool map);
  void copy(VkBuffer from, VkBuffer to, bool toDevice);
  // `type`: the memory type an allocation failed in, or -1 where none was chosen yet.
  [[noreturn]] void fail(VkResult result, const char* call, std::uint64_t bytes, int type);

  Context& context_;
  std::string purpose_;
  Placement placement_;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkBuffer staging_ = VK_NULL_HANDLE;
  VkDeviceMemory stagingMemory_ = VK_NULL_HANDLE;
  std::size_t size_ = 0;
  void* mapped_ = nullptr;
  VkDeviceMemory mappedMemory_ = VK_NULL_HANDLE;
  int counted_ = 0;  // allocations noted in the context
};

}  // namespace bendray::vk
