#include "vulkan/context.h"

#include "core/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace bendray::vk {

namespace {

const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

// A hung submission gets this much longer to finish before its resources are abandoned.
constexpr std::uint64_t kGraceNs = 5'000'000'000ull;

std::uint64_t toNanoseconds(double seconds) {
  return static_cast<std::uint64_t>(std::min(seconds, 1e9) * 1e9);
}

VkResult makeInstance(bool validation, VkInstance& instance,
                      const std::vector<std::string>& extra = {}) {
  VkApplicationInfo app{};
  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.pApplicationName = "bendray";
  app.apiVersion = VK_API_VERSION_1_2;
  VkInstanceCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  info.pApplicationInfo = &app;
  std::vector<const char*> extensions;
  for (const std::string& e : extra) extensions.push_back(e.c_str());
  if (validation) {
    info.enabledLayerCount = 1;
    info.ppEnabledLayerNames = &kValidationLayer;
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  }
  info.enabledExtensionCount = static_cast<std::uint32_t>(extensions.size());
  info.ppEnabledExtensionNames = extensions.empty() ? nullptr : extensions.data();
  return vkCreateInstance(&info, nullptr, &instance);
}

VKAPI_ATTR VkBool32 VKAPI_CALL debugCallback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                             VkDebugUtilsMessageTypeFlagsEXT,
                                             const VkDebugUtilsMessengerCallbackDataEXT* data,
                                             void* user) {
  static_cast<Context*>(user)->report(severity, data && data->pMessage ? data->pMessage : "");
  return VK_FALSE;
}

}  // namespace

double parseTimeoutSeconds(const char* text) {
  char* end = nullptr;
  const double seconds = text ? std::strtod(text, &end) : 0;
  if (!text || end == text || *end != '\0' || !std::isfinite(seconds) || !(seconds > 0))
    throw RuntimeError(
        fmt::format("BENDRAY_VK_TIMEOUT='{}': expected a number of seconds > 0", text ? text : ""));
  return seconds;
}

std::vector<DeviceInfo> listDevices() {
  VkInstance instance = VK_NULL_HANDLE;
  if (makeInstance(false, instance) != VK_SUCCESS) return {};
  std::vector<DeviceInfo> out;
  const auto devices = physicalDevices(instance);
  for (std::size_t i = 0; i < devices.size(); ++i)
    out.push_back(describeDevice(devices[i], static_cast<int>(i)));
  vkDestroyInstance(instance, nullptr);
  return out;
}

Context::Context(const ContextOptions& options) {
  faults_ = FaultInjector(parseFaultPlan(std::getenv("BENDRAY_VK_FAULT")));
  const char* timeout = std::getenv("BENDRAY_VK_TIMEOUT");
  const double envTimeout = timeout && *timeout ? parseTimeoutSeconds(timeout) : 0;
  try {
    createInstance(options.validation, options.instanceExtensions);
    if (options.validation) createDebugMessenger();
    pickPhysicalDevice(options.device, options.needFloat64);
    if (options.submitTimeoutSeconds > 0) timeoutSeconds_ = options.submitTimeoutSeconds;
    else if (envTimeout > 0) timeoutSeconds_ = envTimeout;
    else timeoutSeconds_ = info_.kind == DeviceKind::Cpu ? kCpuSubmitTimeout : kGpuSubmitTimeout;
    forceStaging_ = options.forceStaging;
    createDevice(options.needFloat64, options.wantClock, options.deviceExtensions);
    createCommandPool();
  } catch (...) {
    release();
    throw;
  }
}

Context::~Context() { release(); }

void Context::release() {
  if (abandoned_) {
    // A submission still runs on a hung device: waiting for it or destroying what it uses
    // could hang or crash, so the device and instance are left to the process exit.
    device_ = VK_NULL_HANDLE, messenger_ = VK_NULL_HANDLE, instance_ = VK_NULL_HANDLE;
    return;
  }
  if (device_) {
    vkDeviceWaitIdle(device_);  // VK_ERROR_DEVICE_LOST on a lost device: nothing to wait for
    if (fence_) vkDestroyFence(device_, fence_, nullptr);
    if (commandPool_) vkDestroyCommandPool(device_, commandPool_, nullptr);
    vkDestroyDevice(device_, nullptr);
    device_ = VK_NULL_HANDLE;
  }
  if (messenger_) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance_, messenger_, nullptr);
    messenger_ = VK_NULL_HANDLE;
  }
  if (instance_) vkDestroyInstance(instance_, nullptr);
  instance_ = VK_NULL_HANDLE;
}

void Context::report(VkDebugUtilsMessageSeverityFlagBitsEXT severity, const char* message) {
  if (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) {
    ++errors_;
  } else if (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
    ++warnings_;
  } else {
    return;
  }
  messages_.emplace_back(message);
}

void Context::createInstance(bool validation, const std::vector<std::string>& extensions) {
  if (validation) {
    std::uint32_t count = 0;
    vkEnumerateInstanceLayerProperties(&count, nullptr);
    std::vector<VkLayerProperties> layers(count);
    vkEnumerateInstanceLayerProperties(&count, layers.data());
    const bool present = std::any_of(layers.begin(), layers.end(), [](const VkLayerProperties& l) {
      return std::strcmp(l.layerName, kValidationLayer) == 0;
    });
    if (!present)
      throw RuntimeError(
          "Vulkan: the validation layer VK_LAYER_KHRONOS_validation is not installed");
  }
  const VkResult r = makeInstance(validation, instance_, extensions);
  if (r != VK_SUCCESS)
    throw RuntimeError(
        fmt::format("Vulkan: cannot create an instance ({}): no Vulkan loader or driver; "
                    "use --backend cpu",
                    resultName(r)));
}

void Context::createDebugMessenger() {
  auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
      vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
  if (!create) throw RuntimeError("Vulkan: VK_EXT_debug_utils is not available");
  VkDebugUtilsMessengerCreateInfoEXT info{};
  info.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT;
  info.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                         VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  info.pfnUserCallback = debugCallback;
  info.pUserData = this;
  BENDRAY_VK_CHECK(create(instance_, &info, nullptr, &messenger_));
}

void Context::pickPhysicalDevice(int requested, bool needFloat64) {
  const auto devices = physicalDevices(instance_);
  if (devices.empty()) throw RuntimeError("Vulkan: no Vulkan device found; use --backend cpu");
  if (requested >= static_cast<int>(devices.size()))
    throw RuntimeError(
        fmt::format("Vulkan: there is no device {} (found {}; bendray info lists them)", requested,
                    devices.size()));
  int chosen = requested;
  if (chosen < 0) {
    for (std::size_t i = 0; i < devices.size() && chosen < 0; ++i)
      if (describeDevice(devices[i], static_cast<int>(i)).suitable) chosen = static_cast<int>(i);
    if (chosen < 0)
      throw RuntimeError(
          "Vulkan: no device supports Vulkan 1.2 compute with shaderInt64; use --backend cpu");
  }
  physical_ = devices[static_cast<std::size_t>(chosen)];
  info_ = describeDevice(physical_, chosen);
  if (!info_.suitable)
    throw RuntimeError(fmt::format(
        "Vulkan: device {} ({}) lacks Vulkan 1.2 compute with shaderInt64; use --backend cpu",
        chosen, info_.name));
  if (needFloat64 && !info_.float64)
    throw RuntimeError(
        fmt::format("Vulkan: device {} ({}) has no shaderFloat64; set vulkan.precision = \"fp32\"",
                    chosen, info_.name));
  VkPhysicalDeviceMaintenance3Properties maintenance3{};
  maintenance3.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES;
  VkPhysicalDeviceSubgroupProperties subgroup{};
  subgroup.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES;
  maintenance3.pNext = &subgroup;
  VkPhysicalDeviceProperties2 props2{};
  props2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
  props2.pNext = &maintenance3;
  vkGetPhysicalDeviceProperties2(physical_, &props2);
  subgroupSize_ = std::max<std::uint32_t>(subgroup.subgroupSize, 1);
  timestampPeriod_ = props2.properties.limits.timestampPeriod;
  maxStorageRange_ = props2.properties.limits.maxStorageBufferRange;
  maxImage2D_ = props2.properties.limits.maxImageDimension2D;
  if (maintenance3.maxMemoryAllocationSize > 0)
    maxAllocation_ = maintenance3.maxMemoryAllocationSize;
  vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);
}

void Context::createDevice(bool needFloat64, bool wantClock,
                           const std::vector<std::string>& extra) {
  std::uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &count, families.data());
  bool found = false;
  for (std::uint32_t i = 0; i < count && !found; ++i)
    if ((families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) && families[i].timestampValidBits > 0) {
      queueFamily_ = i;
      timestampValidBits_ = families[i].timestampValidBits;
      found = true;
    }
  if (!found) throw RuntimeError("Vulkan: the device has no compute queue with timestamps");
  const float priority = 1.0f;
  VkDeviceQueueCreateInfo queue{};
  queue.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
  queue.queueFamilyIndex = queueFamily_;
  queue.queueCount = 1;
  queue.pQueuePriorities = &priority;
  VkPhysicalDeviceFeatures features{};
  features.shaderInt64 = VK_TRUE;
  features.shaderFloat64 = needFloat64 ? VK_TRUE : VK_FALSE;
  VkDeviceCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
  info.queueCreateInfoCount = 1;
  info.pQueueCreateInfos = &queue;
  info.pEnabledFeatures = &features;
  std::uint32_t n = 0;
  vkEnumerateDeviceExtensionProperties(physical_, nullptr, &n, nullptr);
  std::vector<VkExtensionProperties> extensions(n);
  vkEnumerateDeviceExtensionProperties(physical_, nullptr, &n, extensions.data());
  const auto listed = [&](const char* name) {
    return std::any_of(extensions.begin(), extensions.end(), [&](const VkExtensionProperties& e) {
      return std::string(e.extensionName) == name;
    });
  };
  std::vector<const char*> enabled;
  void* chain = nullptr;
  // Fills an extension's feature struct from the device.
  const auto queryFeatures = [&](void* extensionFeatures) {
    VkPhysicalDeviceFeatures2 query{};
    query.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2;
    query.pNext = extensionFeatures;
    vkGetPhysicalDeviceFeatures2(physical_, &query);
  };
  // The subgroup clock of the timed kernels (docs/vulkan.md, "Where the time goes").
  VkPhysicalDeviceShaderClockFeaturesKHR clock{};
  clock.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SHADER_CLOCK_FEATURES_KHR;
  if (wantClock && listed(VK_KHR_SHADER_CLOCK_EXTENSION_NAME)) {
    queryFeatures(&clock);
    if (clock.shaderSubgroupClock == VK_TRUE) {
      clock.shaderDeviceClock = VK_FALSE;
      clock.pNext = chain;
      chain = &clock;
      enabled.push_back(VK_KHR_SHADER_CLOCK_EXTENSION_NAME);
      shaderClock_ = true;
    }
  }
  // The compiler's statistics of a kernel (registers, spills, ...), where the driver
  // reports them (VK_KHR_pipeline_executable_properties; NVIDIA does, lavapipe does not).
  VkPhysicalDevicePipelineExecutablePropertiesFeaturesKHR executable{};
  executable.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PIPELINE_EXECUTABLE_PROPERTIES_FEATURES_KHR;
  if (listed(VK_KHR_PIPELINE_EXECUTABLE_PROPERTIES_EXTENSION_NAME)) {
    queryFeatures(&executable);
    if (executable.pipelineExecutableInfo == VK_TRUE) {
      executable.pNext = chain;
      chain = &executable;
      enabled.push_back(VK_KHR_PIPELINE_EXECUTABLE_PROPERTIES_EXTENSION_NAME);
      kernelStatistics_ = true;
    }
  }
  for (const std::string& e : extra) {
    if (!listed(e.c_str())) throw RuntimeError(fmt::format("Vulkan: {} has no {}", info_.name, e));
    enabled.push_back(e.c_str());
  }
  info.pNext = chain;
  info.enabledExtensionCount = static_cast<std::uint32_t>(enabled.size());
  info.ppEnabledExtensionNames = enabled.data();
  BENDRAY_VK_CHECK(vkCreateDevice(physical_, &info, nullptr, &device_));
  vkGetDeviceQueue(device_, queueFamily_, 0, &queue_);
}

void Context::createCommandPool() {
  VkCommandPoolCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
  info.queueFamilyIndex = queueFamily_;
  info.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  BENDRAY_VK_CHECK(vkCreateCommandPool(device_, &info, nullptr, &commandPool_));
  VkFenceCreateInfo fence{};
  fence.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
  BENDRAY_VK_CHECK(vkCreateFence(device_, &fence, nullptr, &fence_));
}

std::uint32_t Context::memoryType(std::uint32_t typeBits, VkMemoryPropertyFlags flags) const {
  for (std::uint32_t i = 0; i < memory_.memoryTypeCount; ++i)
    if ((typeBits & (1u << i)) && (memory_.memoryTypes[i].propertyFlags & flags) == flags) return i;
  throw RuntimeError("Vulkan: no host-visible coherent memory type");
}

int Context::findMemoryType(std::uint32_t typeBits, VkMemoryPropertyFlags flags,
                            bool onDeviceHeap) const {
  int deviceHeap = -1;
  VkDeviceSize largest = 0;
  for (std::uint32_t h = 0; h < memory_.memoryHeapCount; ++h)
    if ((memory_.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) &&
        memory_.memoryHeaps[h].size > largest)
      largest = memory_.memoryHeaps[h].size, deviceHeap = static_cast<int>(h);
  for (std::uint32_t i = 0; i < memory_.memoryTypeCount; ++i)
    if ((typeBits & (1u << i)) && (memory_.memoryTypes[i].propertyFlags & flags) == flags &&
        (!onDeviceHeap || static_cast<int>(memory_.memoryTypes[i].heapIndex) == deviceHeap))
      return static_cast<int>(i);
  return -1;
}

std::uint64_t Context::heapBytes(std::uint32_t type) const {
  return memory_.memoryHeaps[memory_.memoryTypes[type].heapIndex].size;
}

bool Context::deviceLocal(std::uint32_t type) const {
  return (memory_.memoryTypes[type].propertyFlags & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT) != 0;
}

void Context::check(VkResult result, const char* call) {
  if (result == VK_SUCCESS) return;
  if (result == VK_ERROR_DEVICE_LOST) {
    lost_ = true;
    throw RuntimeError(
        fmt::format("Vulkan: device lost (VK_ERROR_DEVICE_LOST) in {} at submission {} on {}: the "
                    "driver reset the device or the GPU faulted, and the render stopped (run it "
                    "again, or use --backend cpu)",
                    call, submissions_, info_.name));
  }
  if (result == VK_ERROR_OUT_OF_DEVICE_MEMORY || result == VK_ERROR_OUT_OF_HOST_MEMORY)
    throw RuntimeError(
        fmt::format("Vulkan: out of {} memory ({}) in {} on {} ({} buffers of {} allocated)",
                    result == VK_ERROR_OUT_OF_HOST_MEMORY ? "host" : "device", resultName(result),
                    call, info_.name, allocations_, formatBytes(allocatedBytes_)));
  throw RuntimeError(fmt::format("Vulkan: {} failed with {} ({}) on {}", call, resultName(result),
                                 static_cast<int>(result), info_.name));
}

CommandBuffer Context::beginCommands() {
  if (lost_)
    throw RuntimeError(
        fmt::format("Vulkan: the device {} was lost; no more work can be submitted", info_.name));
  VkCommandBufferAllocateInfo alloc{};
  alloc.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
  alloc.commandPool = commandPool_;
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  VkCommandBuffer handle = VK_NULL_HANDLE;
  check(vkAllocateCommandBuffers(device_, &alloc, &handle), "vkAllocateCommandBuffers");
  CommandBuffer commands(device_, commandPool_, handle);
  VkCommandBufferBeginInfo begin{};
  begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  check(vkBeginCommandBuffer(handle, &begin), "vkBeginCommandBuffer");
  return commands;
}

// Every wait is bounded (timeoutSeconds_): a submission that does not finish in time is
// reported as a hang and the device treated as lost, rather than waiting forever. Every
// way out frees the command buffer (`commands` goes out of scope), except a hung
// submission that still runs it.
void Context::submitAndWait(CommandBuffer commands) {
  if (lost_)
    throw RuntimeError(
        fmt::format("Vulkan: the device {} was lost; no more work can be submitted", info_.name));
  const VkCommandBuffer handle = commands.handle();
  VkResult r = vkEndCommandBuffer(handle);
  if (r == VK_SUCCESS) r = vkResetFences(device_, 1, &fence_);
  check(r, "vkEndCommandBuffer/vkResetFences");
  VkSubmitInfo submit{};
  submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &handle;
  ++submissions_;
  r = injectedFault(Site::Submit);
  if (r == VK_SUCCESS) r = vkQueueSubmit(queue_, 1, &submit, fence_);
  check(r, "vkQueueSubmit");  // not submitted (or, on a lost device, never to run): freed
  r = injectedFault(Site::Wait);
  if (r == VK_SUCCESS)
    r = vkWaitForFences(device_, 1, &fence_, VK_TRUE, toNanoseconds(timeoutSeconds_));
  if (r == VK_SUCCESS) return;
  // Failed or timed out: the command buffer may still be pending. Give it a grace period
  // (a lost device answers at once); free it only once it is no longer running.
  lost_ = true;
  const VkResult settled = vkWaitForFences(device_, 1, &fence_, VK_TRUE, kGraceNs);
  if (settled == VK_SUCCESS || settled == VK_ERROR_DEVICE_LOST) {
    commands.free();
  } else {
    commands.abandon();
    abandoned_ = true;
  }
  if (r == VK_TIMEOUT)
    throw RuntimeError(
        fmt::format("Vulkan: submission {} on {} did not finish within {} s: the device is treated "
                    "as hung (lost) and the render stopped (BENDRAY_VK_TIMEOUT=SECONDS sets the "
                    "limit; or use --backend cpu)",
                    submissions_, info_.name, timeoutSeconds_));
  check(r, "vkWaitForFences");
  throw RuntimeError("Vulkan: vkWaitForFences failed");  // unreachable: check throws
}

}  // namespace bendray::vk
