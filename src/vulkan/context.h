// The Vulkan objects every kernel needs, one method per Vulkan step (after Sascha
// Willems' examples, computeraytracing): instance (with the validation layer and a debug
// messenger that counts what it reports), physical device choice, logical device and
// compute queue, command pool and the fence that bounds every wait. Buffers, images and
// kernels (buffer.h, image.h, compute_kernel.h) are made on a Context.
#pragma once

#include "vulkan/command_buffer.h"
#include "vulkan/device_info.h"
#include "vulkan/fault_injection.h"
#include "vulkan/vk_check.h"

#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace bendray::vk {

// Ticks from timestamp `begin` to `end` of a queue whose timestamps have `validBits`
// significant bits (VkQueueFamilyProperties::timestampValidBits): the bits above are
// undefined, and the counter wraps modulo 2^validBits.
inline std::uint64_t timestampTicks(std::uint64_t begin, std::uint64_t end,
                                    std::uint32_t validBits) {
  const std::uint64_t mask =
      validBits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << validBits) - 1;
  return (end - begin) & mask;
}

struct ContextOptions {
  int device = -1;           // -1: the first suitable device
  bool validation = false;   // VK_LAYER_KHRONOS_validation and a debug messenger
  bool needFloat64 = false;  // enable shaderFloat64 (RuntimeError if absent)
  bool wantClock = false;    // enable VK_KHR_shader_clock's subgroup clock where the device has it
  bool forceStaging =
      false;  // tests: Upload/Readback buffers go through staging copies even where mappable
  // Longest wait for one submission before the device is declared hung (and treated as
  // lost). 0: BENDRAY_VK_TIMEOUT (seconds) if set, else kGpuSubmitTimeout for a GPU and
  // kCpuSubmitTimeout for a CPU device such as lavapipe (docs/vulkan.md, "Faults").
  double submitTimeoutSeconds = 0;
  // Extensions beyond the compute ones, for a window on the same device (the viewer:
  // the surface extensions GLFW names, VK_KHR_swapchain).
  std::vector<std::string> instanceExtensions, deviceExtensions;
};

constexpr double kGpuSubmitTimeout = 120;   // seconds; GPU drivers' own watchdogs are shorter
constexpr double kCpuSubmitTimeout = 3600;  // seconds; lavapipe runs a tile on the CPU cores

// Parses a BENDRAY_VK_TIMEOUT value in seconds (> 0); RuntimeError if malformed.
double parseTimeoutSeconds(const char* text);

// Devices the loader reports (empty without a loader or ICD; never throws).
std::vector<DeviceInfo> listDevices();

// Memory property sets the buffers and images ask Context::findMemoryType for.
constexpr VkMemoryPropertyFlags kHostVisible =
    VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
constexpr VkMemoryPropertyFlags kHostCached = kHostVisible | VK_MEMORY_PROPERTY_HOST_CACHED_BIT;
constexpr VkMemoryPropertyFlags kDeviceLocal = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;

class Context {
 public:
  explicit Context(const ContextOptions& options);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  VkDevice device() const { return device_; }
  VkInstance instance() const { return instance_; }
  VkPhysicalDevice physicalDevice() const { return physical_; }
  VkQueue queue() const { return queue_; }
  std::uint32_t queueFamily() const { return queueFamily_; }
  const DeviceInfo& info() const { return info_; }
  // Nanoseconds per timestamp tick.
  double timestampPeriod() const { return timestampPeriod_; }
  // Significant bits of the compute queue's timestamps (timestampTicks).
  std::uint32_t timestampValidBits() const { return timestampValidBits_; }
  // Invocations per subgroup (SIMD lanes that run in lock-step): 32 on NVIDIA, 8 on lavapipe with
  // 256-bit vectors.
  std::uint32_t subgroupSize() const { return subgroupSize_; }
  // True when the device was created with VK_KHR_shader_clock's shaderSubgroupClock.
  bool shaderClock() const { return shaderClock_; }
  // The driver reports its compiler's statistics of a kernel (ComputeKernel::statistics).
  bool kernelStatistics() const { return kernelStatistics_; }
  bool forceStaging() const { return forceStaging_; }
  // What the debug messenger counted (validation on).
  int validationErrors() const { return errors_; }
  int validationWarnings() const { return warnings_; }
  const std::vector<std::string>& validationMessages() const { return messages_; }

  std::uint32_t memoryType(std::uint32_t typeBits, VkMemoryPropertyFlags flags) const;
  // The first memory type in `typeBits` with `flags`, -1 if none; with `onDeviceHeap`, only
  // types in the largest device-local heap (UMA devices, or a BAR that spans the VRAM).
  int findMemoryType(std::uint32_t typeBits, VkMemoryPropertyFlags flags,
                     bool onDeviceHeap = false) const;
  // A command buffer begun for one submission; it is freed when it goes out of scope.
  CommandBuffer beginCommands();
  // Submits, waits at most submitTimeout() seconds, frees the command buffer. A lost
  // device (VK_ERROR_DEVICE_LOST) or a timeout throws RuntimeError and marks the context
  // lost: every later submission throws at once.
  void submitAndWait(CommandBuffer commands);
  double submitTimeout() const { return timeoutSeconds_; }
  bool lost() const { return lost_; }
  // True once a hung submission did not finish even after a grace period: the device
  // still uses its resources, so they are left to the process exit instead of being
  // destroyed (destroying them, or waiting for the device, could crash or hang).
  bool abandoned() const { return abandoned_; }

  // Throws RuntimeError for a failed call on a device: VK_ERROR_DEVICE_LOST marks the
  // context lost; the message names the call, the device and the submission count.
  void check(VkResult result, const char* call);
  // Buffer bookkeeping for out-of-memory messages.
  void noteAllocation(std::size_t bytes) { allocatedBytes_ += bytes, ++allocations_; }
  void noteRelease(std::size_t bytes) { allocatedBytes_ -= bytes, --allocations_; }
  std::size_t allocatedBytes() const { return allocatedBytes_; }
  int allocations() const { return allocations_; }
  // Size of the heap memory type `type` lives in, and whether that type is device-local.
  std::uint64_t heapBytes(std::uint32_t type) const;
  bool deviceLocal(std::uint32_t type) const;

  // Device limits for a storage buffer (maxStorageBufferRange, maxMemoryAllocationSize):
  // a Buffer past them warns on stderr (docs/vulkan.md, "Faults").
  std::uint64_t maxStorageBufferRange() const { return maxStorageRange_; }
  std::uint64_t maxAllocationBytes() const { return maxAllocation_; }
  // Largest width or height of a 2D image (maxImageDimension2D, at least 4096).
  std::uint32_t maxImageDimension2D() const { return maxImage2D_; }

  // Fault injection (BENDRAY_VK_FAULT, fault_injection.h): at a call site of the given
  // kind, the VkResult to report instead of calling the driver, or VK_SUCCESS to call it.
  using Site = FaultSite;
  VkResult injectedFault(Site site) { return faults_.at(site); }

  // Debug messenger target.
  void report(VkDebugUtilsMessageSeverityFlagBitsEXT severity, const char* message);

 private:
  void release();
  void createInstance(bool validation, const std::vector<std::string>& extensions);
  void createDebugMessenger();
  void pickPhysicalDevice(int requested, bool needFloat64);
  void createDevice(bool needFloat64, bool wantClock, const std::vector<std::string>& extra);
  void createCommandPool();

  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  std::uint32_t queueFamily_ = 0;
  VkCommandPool commandPool_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkPhysicalDeviceMemoryProperties memory_{};
  DeviceInfo info_;
  double timestampPeriod_ = 1;
  std::uint32_t timestampValidBits_ = 64;
  std::uint32_t subgroupSize_ = 1;
  bool shaderClock_ = false;
  bool kernelStatistics_ = false;
  bool forceStaging_ = false;
  int errors_ = 0, warnings_ = 0;
  std::vector<std::string> messages_;
  std::uint64_t maxStorageRange_ = UINT32_MAX, maxAllocation_ = UINT64_MAX;
  std::uint32_t maxImage2D_ = 4096;
  double timeoutSeconds_ = kGpuSubmitTimeout;
  bool lost_ = false, abandoned_ = false;
  long long submissions_ = 0;
  std::size_t allocatedBytes_ = 0;
  int allocations_ = 0;
  FaultInjector faults_;
};

}  // namespace bendray::vk
