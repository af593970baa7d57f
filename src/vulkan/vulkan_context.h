// The Vulkan objects every kernel needs, one method per Vulkan step (after Sascha
// Willems' examples, computeraytracing): instance (with the validation layer and a debug
// messenger that counts what it reports), physical device choice, logical device and
// compute queue, command pool; host-visible buffers; compute kernels (descriptor set,
// pipeline, push constants); dispatches timed by timestamp queries.
#pragma once

#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace bendray::vk {

// Throws RuntimeError naming the VkResult, the call, the file and the line.
void checkResult(VkResult result, const char* call, const char* file, int line);
const char* resultName(VkResult result);

#define BENDRAY_VK_CHECK(call) ::bendray::vk::checkResult((call), #call, __FILE__, __LINE__)

struct DeviceInfo {
  int index = 0;
  std::string name;
  std::string type;            // "discrete GPU", "CPU", ...
  std::uint32_t apiVersion = 0;
  bool float64 = false;        // shaderFloat64
  bool int64 = false;          // shaderInt64
  bool computeQueue = false;
  bool suitable = false;       // Vulkan 1.2, a compute queue, shaderInt64
};

struct ContextOptions {
  int device = -1;           // -1: the first suitable device
  bool validation = false;   // VK_LAYER_KHRONOS_validation and a debug messenger
  bool needFloat64 = false;  // enable shaderFloat64 (RuntimeError if absent)
  bool wantClock = false;    // enable VK_KHR_shader_clock's subgroup clock where the device has it
  bool forceStaging = false; // tests: Upload/Readback buffers go through staging copies even where mappable
  // Longest wait for one submission before the device is declared hung (and treated as
  // lost). 0: BENDRAY_VK_TIMEOUT (seconds) if set, else kGpuSubmitTimeout for a GPU and
  // kCpuSubmitTimeout for a CPU device such as lavapipe (docs/vulkan.md, "Faults").
  double submitTimeoutSeconds = 0;
};

constexpr double kGpuSubmitTimeout = 120;   // seconds; GPU drivers' own watchdogs are shorter
constexpr double kCpuSubmitTimeout = 3600;  // seconds; lavapipe runs a tile on the CPU cores

// The testing hook BENDRAY_VK_FAULT=KIND[:N] (docs/vulkan.md, "Faults"): the N-th call
// (default 1) of the matching kind reports the failure instead of calling the driver.
enum class FaultKind {
  None,
  OutOfDeviceMemory,  // "oom": vkAllocateMemory -> VK_ERROR_OUT_OF_DEVICE_MEMORY
  OutOfHostMemory,    // "oom-host": vkAllocateMemory -> VK_ERROR_OUT_OF_HOST_MEMORY
  MapFailed,          // "map": vkMapMemory -> VK_ERROR_MEMORY_MAP_FAILED
  LostAtSubmit,       // "lost": vkQueueSubmit -> VK_ERROR_DEVICE_LOST
  LostAtWait,         // "lost-wait": vkWaitForFences -> VK_ERROR_DEVICE_LOST
  Hang,               // "hang": vkWaitForFences -> VK_TIMEOUT (the submission timed out)
};
struct FaultPlan {
  FaultKind kind = FaultKind::None;
  int nth = 1;
};
// Parses a BENDRAY_VK_FAULT value (null or empty: no fault); RuntimeError if malformed.
FaultPlan parseFaultPlan(const char* text);
// Parses a BENDRAY_VK_TIMEOUT value in seconds (> 0); RuntimeError if malformed.
double parseTimeoutSeconds(const char* text);

// Devices the loader reports (empty without a loader or ICD; never throws).
std::vector<DeviceInfo> listDevices();

class Context {
 public:
  explicit Context(const ContextOptions& options);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  VkDevice device() const { return device_; }
  const DeviceInfo& info() const { return info_; }
  // Nanoseconds per timestamp tick.
  double timestampPeriod() const { return timestampPeriod_; }
  // Invocations per subgroup (SIMD lanes that run in lock-step): 32 on NVIDIA, 8 on lavapipe with 256-bit vectors.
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
  int findMemoryType(std::uint32_t typeBits, VkMemoryPropertyFlags flags, bool onDeviceHeap = false) const;
  VkCommandBuffer beginCommands();
  // Submits, waits at most submitTimeout() seconds, frees the command buffer. A lost
  // device (VK_ERROR_DEVICE_LOST) or a timeout throws RuntimeError and marks the context
  // lost: every later submission throws at once.
  void submitAndWait(VkCommandBuffer commands);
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

  // Fault injection (BENDRAY_VK_FAULT): at a call site of the given kind, the VkResult to
  // report instead of calling the driver, or VK_SUCCESS to call it.
  enum class Site { Allocate, Map, Submit, Wait };
  VkResult injectedFault(Site site);

  // Debug messenger target.
  void report(VkDebugUtilsMessageSeverityFlagBitsEXT severity, const char* message);

 private:
  void release();
  void createInstance(bool validation);
  void createDebugMessenger();
  void pickPhysicalDevice(int requested, bool needFloat64);
  void createDevice(bool needFloat64, bool wantClock);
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
  FaultPlan fault_;
  int faultCalls_ = 0;
};

// A host-visible, host-coherent storage buffer, mapped for its lifetime.
// `purpose` names the buffer in error messages ("the pixel buffer").
// Where a buffer lives (docs/vulkan.md, "Memory"). Host: host-visible coherent memory,
// mapped (the kernel reads and writes it across the bus on a discrete GPU). Upload:
// written once by the host, read by the kernels: device-local memory, mapped directly
// where the device-local heap is host-visible (lavapipe and other unified-memory devices,
// or a BAR over the whole VRAM), else filled through a host-visible staging buffer and a
// copy. Readback: written by the kernels, read by the host: device-local, mapped directly
// where that memory is also host-cached, else copied into a host-cached staging buffer by
// download().
enum class Placement { Host, Upload, Readback };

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

// A 2D image of float RGBA texels (VK_FORMAT_R32G32B32A32_SFLOAT, a format every Vulkan
// device can sample) in device-local memory, filled once through a host-visible staging
// buffer and then read by kernels through the texture path (`sampler2D` and texelFetch,
// with a nearest-texel sampler: the kernel filters itself, in full float precision).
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

// One compute pipeline over storage buffers at the given bindings of set 0, and combined
// image samplers at `imageBindings`, with `pushBytes` of push constants.
class ComputeKernel {
 public:
  ComputeKernel(Context& context, const std::uint32_t* spirv, std::size_t spirvBytes,
                const std::vector<std::uint32_t>& bindings, std::uint32_t pushBytes,
                const std::vector<std::uint32_t>& imageBindings = {});
  ~ComputeKernel();
  ComputeKernel(const ComputeKernel&) = delete;
  ComputeKernel& operator=(const ComputeKernel&) = delete;

  // Points binding `binding` at `buffer` (whole range).
  void bind(std::uint32_t binding, const Buffer& buffer);
  void bind(std::uint32_t binding, const Image& image);
  // Runs groups (x, y, 1) with the push constants; returns the GPU time in ms.
  double dispatch(std::uint32_t groupsX, std::uint32_t groupsY, const void* push);
  // The driver compiler's statistics of the kernel, name and value ("Register Count",
  // "64" on NVIDIA); empty where the device does not report them.
  const std::vector<std::pair<std::string, std::string>>& statistics() const { return statistics_; }

 private:
  void release();
  void prepareDescriptorSet(const std::vector<std::uint32_t>& bindings, const std::vector<std::uint32_t>& imageBindings);
  void preparePipeline(const std::uint32_t* spirv, std::size_t spirvBytes);
  void prepareTimestamps();
  void readStatistics();

  Context& context_;
  std::uint32_t pushBytes_;
  VkDescriptorSetLayout setLayout_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  std::vector<std::pair<std::string, std::string>> statistics_;
};

}  // namespace bendray::vk
