#include "vulkan/buffer.h"

#include "core/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <utility>

namespace bendray::vk {

Buffer::Buffer(Context& context, std::size_t bytes, std::string purpose, Placement placement)
    : context_(context), purpose_(std::move(purpose)), placement_(placement),
      size_(std::max<std::size_t>(bytes, 16)) {
  try {
    create();
  } catch (...) {
    release();
    throw;
  }
}

void Buffer::create() {
  // Limits first. The specification allows binding no larger storage buffer than
  // maxStorageBufferRange and promises no larger allocation than maxMemoryAllocationSize,
  // but drivers may do more (lavapipe renders 320 MiB triangle buffers correctly past its
  // 128 MiB range), so going past them is a warning, and a failed allocation the error.
  if (size_ > context_.maxStorageBufferRange())
    std::fprintf(
        stderr, "%s\n",
        fmt::format(
            "bendray: warning: Vulkan: {} needs {}, more than {} promises to bind "
            "(maxStorageBufferRange {}); results may be wrong (a smaller image or scene, or "
            "--backend cpu, avoids it)",
            purpose_, formatBytes(size_), context_.info().name,
            formatBytes(context_.maxStorageBufferRange()))
            .c_str());
  if (size_ > context_.maxAllocationBytes())
    std::fprintf(
        stderr, "%s\n",
        fmt::format("bendray: warning: Vulkan: {} needs {}, more than {} promises to allocate at "
                    "once (maxMemoryAllocationSize {})",
                    purpose_, formatBytes(size_), context_.info().name,
                    formatBytes(context_.maxAllocationBytes()))
            .c_str());
  // The buffer the kernels bind; transfer usage too, so that it can be staged.
  constexpr VkBufferUsageFlags kTransfer =
      VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  buffer_ = makeBuffer(VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | kTransfer);
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(context_.device(), buffer_, &req);
  const std::uint32_t typeBits = req.memoryTypeBits;
  const int host = context_.findMemoryType(typeBits, kHostVisible);
  int direct = -1, device = -1, staging = -1;
  if (placement_ == Placement::Upload) {
    direct = context_.findMemoryType(typeBits, kDeviceLocal | kHostVisible, true);
    device = context_.findMemoryType(typeBits, kDeviceLocal);
    staging = host;
  } else if (placement_ == Placement::Readback) {
    direct = context_.findMemoryType(typeBits, kDeviceLocal | kHostCached, true);
    device = context_.findMemoryType(typeBits, kDeviceLocal);
    staging = context_.findMemoryType(typeBits, kHostCached);
    if (staging < 0) staging = host;
  }
  if (placement_ == Placement::Device) {
    device = context_.findMemoryType(typeBits, kDeviceLocal);
    if (device < 0) device = host;
    if (device < 0) throw RuntimeError("Vulkan: no memory type for " + purpose_);
    bindMemory(buffer_, static_cast<std::uint32_t>(device), memory_, false);
    return;  // the kernels write it before they read it
  }
  if (context_.forceStaging()) direct = -1;
  if (placement_ == Placement::Host || direct >= 0 || device < 0 || staging < 0) {
    // One mapped buffer: host memory, or device memory the host sees directly.
    const int type = direct >= 0 ? direct : host;
    if (type < 0) throw RuntimeError("Vulkan: no host-visible coherent memory type");
    bindMemory(buffer_, static_cast<std::uint32_t>(type), memory_, true);
  } else {
    bindMemory(buffer_, static_cast<std::uint32_t>(device), memory_, false);
    staging_ = makeBuffer(kTransfer);
    bindMemory(staging_, static_cast<std::uint32_t>(staging), stagingMemory_, true);
  }
  std::memset(mapped_, 0, size_);  // a staged device copy holds what upload() puts there
}

VkBuffer Buffer::makeBuffer(VkBufferUsageFlags usage) {
  VkBufferCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  info.size = size_;
  info.usage = usage;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkBuffer buffer = VK_NULL_HANDLE;
  const VkResult r = vkCreateBuffer(context_.device(), &info, nullptr, &buffer);
  if (r != VK_SUCCESS) fail(r, "vkCreateBuffer", size_, -1);
  return buffer;
}

void Buffer::bindMemory(VkBuffer buffer, std::uint32_t type, VkDeviceMemory& memory, bool map) {
  const VkDevice d = context_.device();
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(d, buffer, &req);
  VkMemoryAllocateInfo alloc{};
  alloc.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
  alloc.allocationSize = req.size;
  alloc.memoryTypeIndex = type;
  VkResult r = context_.injectedFault(Context::Site::Allocate);
  if (r == VK_SUCCESS) r = vkAllocateMemory(d, &alloc, nullptr, &memory);
  if (r != VK_SUCCESS) {
    memory = VK_NULL_HANDLE;
    fail(r, "vkAllocateMemory", req.size, static_cast<int>(type));
  }
  context_.noteAllocation(size_);
  ++counted_;
  r = vkBindBufferMemory(d, buffer, memory, 0);
  if (r != VK_SUCCESS) fail(r, "vkBindBufferMemory", req.size, static_cast<int>(type));
  if (!map) return;
  r = context_.injectedFault(Context::Site::Map);
  if (r == VK_SUCCESS) r = vkMapMemory(d, memory, 0, VK_WHOLE_SIZE, 0, &mapped_);
  if (r != VK_SUCCESS) {
    mapped_ = nullptr;
    fail(r, "vkMapMemory", req.size, static_cast<int>(type));
  }
  mappedMemory_ = memory;
}

// One submission: a copy between the staging buffer and the device buffer, with the
// barriers that order it after earlier kernels (download) or before later ones (upload).
void Buffer::copy(VkBuffer from, VkBuffer to, bool toDevice) {
  CommandBuffer recording = context_.beginCommands();
  const VkCommandBuffer commands = recording.handle();
  memoryBarrier(
      commands, toDevice ? VK_PIPELINE_STAGE_HOST_BIT : VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
      toDevice ? VK_ACCESS_HOST_WRITE_BIT : VK_ACCESS_SHADER_WRITE_BIT,
      VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT);
  VkBufferCopy region{0, 0, size_};
  vkCmdCopyBuffer(commands, from, to, 1, &region);
  memoryBarrier(
      commands, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
      toDevice ? VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT : VK_PIPELINE_STAGE_HOST_BIT,
      toDevice ? VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT : VK_ACCESS_HOST_READ_BIT);
  context_.submitAndWait(std::move(recording));
}

void Buffer::fail(VkResult result, const char* call, std::uint64_t bytes, int type) {
  const std::size_t before = context_.allocatedBytes() - static_cast<std::size_t>(counted_) * size_;
  const int buffers = context_.allocations() - counted_;
  if (result == VK_ERROR_OUT_OF_DEVICE_MEMORY || result == VK_ERROR_OUT_OF_HOST_MEMORY) {
    std::string heap;
    if (bytes > context_.maxAllocationBytes())
      heap = fmt::format(", over the device's maxMemoryAllocationSize {}",
                         formatBytes(context_.maxAllocationBytes()));
    if (result == VK_ERROR_OUT_OF_DEVICE_MEMORY && type >= 0) {
      const auto t = static_cast<std::uint32_t>(type);
      heap += fmt::format(", in a {} memory heap of {}",
                          context_.deviceLocal(t) ? "device-local" : "host",
                          formatBytes(context_.heapBytes(t)));
    }
    const std::string earlier =
        buffers == 0 ? std::string("the first buffer")
                     : fmt::format("{} {} of {} already allocated", buffers,
                                   buffers == 1 ? "buffer" : "buffers", formatBytes(before));
    throw RuntimeError(
        fmt::format("Vulkan: out of {} memory ({}) allocating {} for {} on {} ({}; {}{}): use a "
                    "smaller image or scene, or --backend cpu",
                    result == VK_ERROR_OUT_OF_HOST_MEMORY ? "host" : "device", resultName(result),
                    formatBytes(bytes), purpose_, context_.info().name, call, earlier, heap));
  }
  if (result == VK_ERROR_MEMORY_MAP_FAILED)
    throw RuntimeError(fmt::format(
        "Vulkan: cannot map {} of {} into host memory (VK_ERROR_MEMORY_MAP_FAILED) on {}",
        formatBytes(bytes), purpose_, context_.info().name));
  context_.check(result, call);
  throw RuntimeError(fmt::format("Vulkan: {} failed", call));  // unreachable: check throws
}

void Buffer::release() {
  if (context_.abandoned()) return;  // a hung submission may still use it (Context::abandoned)
  const VkDevice d = context_.device();
  if (mapped_) vkUnmapMemory(d, mappedMemory_);
  for (VkBuffer b : {buffer_, staging_})
    if (b) vkDestroyBuffer(d, b, nullptr);
  for (VkDeviceMemory m : {memory_, stagingMemory_})
    if (m) vkFreeMemory(d, m, nullptr);
  for (; counted_ > 0; --counted_) context_.noteRelease(size_);
  mapped_ = nullptr, mappedMemory_ = VK_NULL_HANDLE;
  buffer_ = staging_ = VK_NULL_HANDLE;
  memory_ = stagingMemory_ = VK_NULL_HANDLE;
}

Buffer::~Buffer() { release(); }

void Buffer::upload(const void* source, std::size_t bytes) {
  BENDRAY_CHECK(bytes <= size_, "buffer upload larger than the buffer");
  if (bytes && source) std::memcpy(mapped_, source, bytes);
  if (staged() && bytes && source) copy(staging_, buffer_, true);
}

void Buffer::download() {
  if (staged()) copy(buffer_, staging_, false);
}

}  // namespace bendray::vk
