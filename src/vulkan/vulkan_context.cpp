#include "vulkan/vulkan_context.h"

#include "core/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace bendray::vk {

const char* resultName(VkResult result) {
  switch (result) {
    case VK_SUCCESS: return "VK_SUCCESS";
    case VK_NOT_READY: return "VK_NOT_READY";
    case VK_TIMEOUT: return "VK_TIMEOUT";
    case VK_INCOMPLETE: return "VK_INCOMPLETE";
    case VK_ERROR_OUT_OF_HOST_MEMORY: return "VK_ERROR_OUT_OF_HOST_MEMORY";
    case VK_ERROR_OUT_OF_DEVICE_MEMORY: return "VK_ERROR_OUT_OF_DEVICE_MEMORY";
    case VK_ERROR_INITIALIZATION_FAILED: return "VK_ERROR_INITIALIZATION_FAILED";
    case VK_ERROR_DEVICE_LOST: return "VK_ERROR_DEVICE_LOST";
    case VK_ERROR_MEMORY_MAP_FAILED: return "VK_ERROR_MEMORY_MAP_FAILED";
    case VK_ERROR_LAYER_NOT_PRESENT: return "VK_ERROR_LAYER_NOT_PRESENT";
    case VK_ERROR_EXTENSION_NOT_PRESENT: return "VK_ERROR_EXTENSION_NOT_PRESENT";
    case VK_ERROR_FEATURE_NOT_PRESENT: return "VK_ERROR_FEATURE_NOT_PRESENT";
    case VK_ERROR_INCOMPATIBLE_DRIVER: return "VK_ERROR_INCOMPATIBLE_DRIVER";
    case VK_ERROR_TOO_MANY_OBJECTS: return "VK_ERROR_TOO_MANY_OBJECTS";
    case VK_ERROR_FORMAT_NOT_SUPPORTED: return "VK_ERROR_FORMAT_NOT_SUPPORTED";
    case VK_ERROR_FRAGMENTED_POOL: return "VK_ERROR_FRAGMENTED_POOL";
    case VK_ERROR_OUT_OF_POOL_MEMORY: return "VK_ERROR_OUT_OF_POOL_MEMORY";
    default: return "VkResult";
  }
}

void checkResult(VkResult result, const char* call, const char* file, int line) {
  if (result == VK_SUCCESS) return;
  throw RuntimeError(fmt::format("Vulkan: {} failed with {} ({}) at {}:{}", call, resultName(result),
                                 static_cast<int>(result), file, line));
}

namespace {

const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

// "12582912 bytes (12.0 MiB)".
std::string formatBytes(std::uint64_t bytes) {
  const double b = static_cast<double>(bytes);
  if (b >= 1024.0 * 1024 * 1024) return fmt::format("{} bytes ({:.1f} GiB)", bytes, b / (1024.0 * 1024 * 1024));
  if (b >= 1024.0 * 1024) return fmt::format("{} bytes ({:.1f} MiB)", bytes, b / (1024.0 * 1024));
  if (b >= 1024.0) return fmt::format("{} bytes ({:.1f} KiB)", bytes, b / 1024.0);
  return fmt::format("{} bytes", bytes);
}

// A hung submission gets this much longer to finish before its resources are abandoned.
constexpr std::uint64_t kGraceNs = 5'000'000'000ull;

std::uint64_t toNanoseconds(double seconds) {
  return static_cast<std::uint64_t>(std::min(seconds, 1e9) * 1e9);
}

const char* typeName(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
    default: return "other";
  }
}

VkResult makeInstance(bool validation, VkInstance& instance) {
  VkApplicationInfo app{};
  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.pApplicationName = "bendray";
  app.apiVersion = VK_API_VERSION_1_2;
  VkInstanceCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  info.pApplicationInfo = &app;
  const char* extension = VK_EXT_DEBUG_UTILS_EXTENSION_NAME;
  if (validation) {
    info.enabledLayerCount = 1;
    info.ppEnabledLayerNames = &kValidationLayer;
    info.enabledExtensionCount = 1;
    info.ppEnabledExtensionNames = &extension;
  }
  return vkCreateInstance(&info, nullptr, &instance);
}

DeviceInfo describe(VkPhysicalDevice device, int index) {
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(device, &props);
  VkPhysicalDeviceFeatures features;
  vkGetPhysicalDeviceFeatures(device, &features);
  DeviceInfo d;
  d.index = index;
  d.name = props.deviceName;
  d.type = typeName(props.deviceType);
  d.apiVersion = props.apiVersion;
  d.float64 = features.shaderFloat64 == VK_TRUE;
  d.int64 = features.shaderInt64 == VK_TRUE;
  std::uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(device, &count, families.data());
  for (const auto& f : families)
    if ((f.queueFlags & VK_QUEUE_COMPUTE_BIT) && f.timestampValidBits > 0) d.computeQueue = true;
  d.suitable = d.apiVersion >= VK_API_VERSION_1_2 && d.computeQueue && d.int64;
  return d;
}

std::vector<VkPhysicalDevice> physicalDevices(VkInstance instance) {
  std::uint32_t count = 0;
  if (vkEnumeratePhysicalDevices(instance, &count, nullptr) != VK_SUCCESS) return {};
  std::vector<VkPhysicalDevice> devices(count);
  if (vkEnumeratePhysicalDevices(instance, &count, devices.data()) < 0) return {};
  devices.resize(count);
  return devices;
}

VKAPI_ATTR VkBool32 VKAPI_CALL debugCallback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                             VkDebugUtilsMessageTypeFlagsEXT,
                                             const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  static_cast<Context*>(user)->report(severity, data && data->pMessage ? data->pMessage : "");
  return VK_FALSE;
}

}  // namespace

FaultPlan parseFaultPlan(const char* text) {
  FaultPlan plan;
  if (!text || !*text) return plan;
  std::string value(text);
  std::string kind = value;
  const std::size_t colon = value.find(':');
  if (colon != std::string::npos) {
    kind = value.substr(0, colon);
    const std::string count = value.substr(colon + 1);
    char* end = nullptr;
    const long n = std::strtol(count.c_str(), &end, 10);
    if (count.empty() || *end != '\0' || n < 1 || n > 1'000'000'000)
      throw RuntimeError(fmt::format("BENDRAY_VK_FAULT='{}': the count after ':' must be an integer >= 1", value));
    plan.nth = static_cast<int>(n);
  }
  if (kind == "oom") plan.kind = FaultKind::OutOfDeviceMemory;
  else if (kind == "oom-host") plan.kind = FaultKind::OutOfHostMemory;
  else if (kind == "map") plan.kind = FaultKind::MapFailed;
  else if (kind == "lost") plan.kind = FaultKind::LostAtSubmit;
  else if (kind == "lost-wait") plan.kind = FaultKind::LostAtWait;
  else if (kind == "hang") plan.kind = FaultKind::Hang;
  else
    throw RuntimeError(fmt::format("BENDRAY_VK_FAULT='{}': unknown fault (expected oom, oom-host, map, lost, "
                                   "lost-wait or hang, optionally followed by :N)",
                                   value));
  return plan;
}

double parseTimeoutSeconds(const char* text) {
  char* end = nullptr;
  const double seconds = text ? std::strtod(text, &end) : 0;
  if (!text || end == text || *end != '\0' || !std::isfinite(seconds) || !(seconds > 0))
    throw RuntimeError(fmt::format("BENDRAY_VK_TIMEOUT='{}': expected a number of seconds > 0", text ? text : ""));
  return seconds;
}

std::vector<DeviceInfo> listDevices() {
  VkInstance instance = VK_NULL_HANDLE;
  if (makeInstance(false, instance) != VK_SUCCESS) return {};
  std::vector<DeviceInfo> out;
  const auto devices = physicalDevices(instance);
  for (std::size_t i = 0; i < devices.size(); ++i) out.push_back(describe(devices[i], static_cast<int>(i)));
  vkDestroyInstance(instance, nullptr);
  return out;
}

Context::Context(const ContextOptions& options) {
  fault_ = parseFaultPlan(std::getenv("BENDRAY_VK_FAULT"));
  const char* timeout = std::getenv("BENDRAY_VK_TIMEOUT");
  const double envTimeout = timeout && *timeout ? parseTimeoutSeconds(timeout) : 0;
  try {
    createInstance(options.validation);
    if (options.validation) createDebugMessenger();
    pickPhysicalDevice(options.device, options.needFloat64);
    if (options.submitTimeoutSeconds > 0)
      timeoutSeconds_ = options.submitTimeoutSeconds;
    else if (envTimeout > 0)
      timeoutSeconds_ = envTimeout;
    else
      timeoutSeconds_ = info_.type == "CPU" ? kCpuSubmitTimeout : kGpuSubmitTimeout;
    forceStaging_ = options.forceStaging;
    createDevice(options.needFloat64, options.wantClock);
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

void Context::createInstance(bool validation) {
  if (validation) {
    std::uint32_t count = 0;
    vkEnumerateInstanceLayerProperties(&count, nullptr);
    std::vector<VkLayerProperties> layers(count);
    vkEnumerateInstanceLayerProperties(&count, layers.data());
    const bool present = std::any_of(layers.begin(), layers.end(),
                                     [](const VkLayerProperties& l) { return std::strcmp(l.layerName, kValidationLayer) == 0; });
    if (!present) throw RuntimeError("Vulkan: the validation layer VK_LAYER_KHRONOS_validation is not installed");
  }
  const VkResult r = makeInstance(validation, instance_);
  if (r != VK_SUCCESS)
    throw RuntimeError(fmt::format("Vulkan: cannot create an instance ({}): no Vulkan loader or driver; "
                                   "use --backend cpu",
                                   resultName(r)));
}

void Context::createDebugMessenger() {
  auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
      vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
  if (!create) throw RuntimeError("Vulkan: VK_EXT_debug_utils is not available");
  VkDebugUtilsMessengerCreateInfoEXT info{};
  info.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT;
  info.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  info.pfnUserCallback = debugCallback;
  info.pUserData = this;
  BENDRAY_VK_CHECK(create(instance_, &info, nullptr, &messenger_));
}

void Context::pickPhysicalDevice(int requested, bool needFloat64) {
  const auto devices = physicalDevices(instance_);
  if (devices.empty()) throw RuntimeError("Vulkan: no Vulkan device found; use --backend cpu");
  if (requested >= static_cast<int>(devices.size()))
    throw RuntimeError(fmt::format("Vulkan: there is no device {} (found {}; bendray info lists them)", requested,
                                   devices.size()));
  int chosen = requested;
  if (chosen < 0) {
    for (std::size_t i = 0; i < devices.size() && chosen < 0; ++i)
      if (describe(devices[i], static_cast<int>(i)).suitable) chosen = static_cast<int>(i);
    if (chosen < 0)
      throw RuntimeError("Vulkan: no device supports Vulkan 1.2 compute with shaderInt64; use --backend cpu");
  }
  physical_ = devices[static_cast<std::size_t>(chosen)];
  info_ = describe(physical_, chosen);
  if (!info_.suitable)
    throw RuntimeError(fmt::format("Vulkan: device {} ({}) lacks Vulkan 1.2 compute with shaderInt64; use --backend cpu",
                                   chosen, info_.name));
  if (needFloat64 && !info_.float64)
    throw RuntimeError(fmt::format("Vulkan: device {} ({}) has no shaderFloat64; set vulkan.precision = \"fp32\"",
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
  if (maintenance3.maxMemoryAllocationSize > 0) maxAllocation_ = maintenance3.maxMemoryAllocationSize;
  vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);
}

void Context::createDevice(bool needFloat64, bool wantClock) {
  std::uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &count, families.data());
  bool found = false;
  for (std::uint32_t i = 0; i < count && !found; ++i)
    if ((families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) && families[i].timestampValidBits > 0) {
      queueFamily_ = i;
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
    return std::any_of(extensions.begin(), extensions.end(),
                       [&](const VkExtensionProperties& e) { return std::string(e.extensionName) == name; });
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

int Context::findMemoryType(std::uint32_t typeBits, VkMemoryPropertyFlags flags, bool onDeviceHeap) const {
  int deviceHeap = -1;
  VkDeviceSize largest = 0;
  for (std::uint32_t h = 0; h < memory_.memoryHeapCount; ++h)
    if ((memory_.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) && memory_.memoryHeaps[h].size > largest)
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

VkResult Context::injectedFault(Site site) {
  Site at = Site::Allocate;
  VkResult result = VK_SUCCESS;
  switch (fault_.kind) {
    case FaultKind::None: return VK_SUCCESS;
    case FaultKind::OutOfDeviceMemory: at = Site::Allocate, result = VK_ERROR_OUT_OF_DEVICE_MEMORY; break;
    case FaultKind::OutOfHostMemory: at = Site::Allocate, result = VK_ERROR_OUT_OF_HOST_MEMORY; break;
    case FaultKind::MapFailed: at = Site::Map, result = VK_ERROR_MEMORY_MAP_FAILED; break;
    case FaultKind::LostAtSubmit: at = Site::Submit, result = VK_ERROR_DEVICE_LOST; break;
    case FaultKind::LostAtWait: at = Site::Wait, result = VK_ERROR_DEVICE_LOST; break;
    case FaultKind::Hang: at = Site::Wait, result = VK_TIMEOUT; break;
  }
  if (at != site || ++faultCalls_ != fault_.nth) return VK_SUCCESS;
  return result;
}

void Context::check(VkResult result, const char* call) {
  if (result == VK_SUCCESS) return;
  if (result == VK_ERROR_DEVICE_LOST) {
    lost_ = true;
    throw RuntimeError(fmt::format("Vulkan: device lost (VK_ERROR_DEVICE_LOST) in {} at submission {} on {}: the "
                                   "driver reset the device or the GPU faulted, and the render stopped (run it "
                                   "again, or use --backend cpu)",
                                   call, submissions_, info_.name));
  }
  if (result == VK_ERROR_OUT_OF_DEVICE_MEMORY || result == VK_ERROR_OUT_OF_HOST_MEMORY)
    throw RuntimeError(fmt::format("Vulkan: out of {} memory ({}) in {} on {} ({} buffers of {} allocated)",
                                   result == VK_ERROR_OUT_OF_HOST_MEMORY ? "host" : "device", resultName(result),
                                   call, info_.name, allocations_, formatBytes(allocatedBytes_)));
  throw RuntimeError(fmt::format("Vulkan: {} failed with {} ({}) on {}", call, resultName(result),
                                 static_cast<int>(result), info_.name));
}

VkCommandBuffer Context::beginCommands() {
  if (lost_) throw RuntimeError(fmt::format("Vulkan: the device {} was lost; no more work can be submitted", info_.name));
  VkCommandBufferAllocateInfo alloc{};
  alloc.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
  alloc.commandPool = commandPool_;
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  VkCommandBuffer commands;
  check(vkAllocateCommandBuffers(device_, &alloc, &commands), "vkAllocateCommandBuffers");
  VkCommandBufferBeginInfo begin{};
  begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  const VkResult r = vkBeginCommandBuffer(commands, &begin);
  if (r != VK_SUCCESS) vkFreeCommandBuffers(device_, commandPool_, 1, &commands);
  check(r, "vkBeginCommandBuffer");
  return commands;
}

// Every wait is bounded (timeoutSeconds_): a submission that does not finish in time is
// reported as a hang and the device treated as lost, rather than waiting forever.
void Context::submitAndWait(VkCommandBuffer commands) {
  const auto freeCommands = [&] { vkFreeCommandBuffers(device_, commandPool_, 1, &commands); };
  if (lost_) {
    freeCommands();
    throw RuntimeError(fmt::format("Vulkan: the device {} was lost; no more work can be submitted", info_.name));
  }
  VkResult r = vkEndCommandBuffer(commands);
  if (r == VK_SUCCESS) r = vkResetFences(device_, 1, &fence_);
  if (r != VK_SUCCESS) {
    freeCommands();
    check(r, "vkEndCommandBuffer/vkResetFences");
  }
  VkSubmitInfo submit{};
  submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &commands;
  ++submissions_;
  r = injectedFault(Site::Submit);
  if (r == VK_SUCCESS) r = vkQueueSubmit(queue_, 1, &submit, fence_);
  if (r != VK_SUCCESS) {
    freeCommands();  // not submitted (or, on a lost device, never to run)
    check(r, "vkQueueSubmit");
  }
  r = injectedFault(Site::Wait);
  if (r == VK_SUCCESS) r = vkWaitForFences(device_, 1, &fence_, VK_TRUE, toNanoseconds(timeoutSeconds_));
  if (r == VK_SUCCESS) {
    freeCommands();
    return;
  }
  // Failed or timed out: the command buffer may still be pending. Give it a grace period
  // (a lost device answers at once); free it only once it is no longer running.
  lost_ = true;
  const VkResult settled = vkWaitForFences(device_, 1, &fence_, VK_TRUE, kGraceNs);
  if (settled == VK_SUCCESS || settled == VK_ERROR_DEVICE_LOST)
    freeCommands();
  else
    abandoned_ = true;
  if (r == VK_TIMEOUT)
    throw RuntimeError(fmt::format("Vulkan: submission {} on {} did not finish within {} s: the device is treated "
                                   "as hung (lost) and the render stopped (BENDRAY_VK_TIMEOUT=SECONDS sets the "
                                   "limit; or use --backend cpu)",
                                   submissions_, info_.name, timeoutSeconds_));
  check(r, "vkWaitForFences");
  throw RuntimeError("Vulkan: vkWaitForFences failed");  // unreachable: check throws
}

// --- buffers ------------------------------------------------------------------------------

Buffer::Buffer(Context& context, std::size_t bytes, std::string purpose, Placement placement)
    : context_(context), purpose_(std::move(purpose)), placement_(placement), size_(std::max<std::size_t>(bytes, 16)) {
  try {
    create();
  } catch (...) {
    release();
    throw;
  }
}

namespace {
constexpr VkMemoryPropertyFlags kHostVisible = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
constexpr VkMemoryPropertyFlags kHostCached = kHostVisible | VK_MEMORY_PROPERTY_HOST_CACHED_BIT;
constexpr VkMemoryPropertyFlags kDeviceLocal = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
}  // namespace

void Buffer::create() {
  // Limits first. The specification allows binding no larger storage buffer than
  // maxStorageBufferRange and promises no larger allocation than maxMemoryAllocationSize,
  // but drivers may do more (lavapipe renders 320 MiB triangle buffers correctly past its
  // 128 MiB range), so going past them is a warning, and a failed allocation the error.
  if (size_ > context_.maxStorageBufferRange())
    std::fprintf(stderr, "%s\n",
                 fmt::format("bendray: warning: Vulkan: {} needs {}, more than {} promises to bind "
                             "(maxStorageBufferRange {}); results may be wrong (a smaller image or scene, or "
                             "--backend cpu, avoids it)",
                             purpose_, formatBytes(size_), context_.info().name,
                             formatBytes(context_.maxStorageBufferRange()))
                     .c_str());
  if (size_ > context_.maxAllocationBytes())
    std::fprintf(stderr, "%s\n",
                 fmt::format("bendray: warning: Vulkan: {} needs {}, more than {} promises to allocate at "
                             "once (maxMemoryAllocationSize {})",
                             purpose_, formatBytes(size_), context_.info().name,
                             formatBytes(context_.maxAllocationBytes()))
                     .c_str());
  // The buffer the kernels bind; transfer usage too, so that it can be staged.
  constexpr VkBufferUsageFlags kTransfer = VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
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
  VkCommandBuffer commands = context_.beginCommands();
  VkMemoryBarrier before{};
  before.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  before.srcAccessMask = toDevice ? VK_ACCESS_HOST_WRITE_BIT : VK_ACCESS_SHADER_WRITE_BIT;
  before.dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  vkCmdPipelineBarrier(commands, toDevice ? VK_PIPELINE_STAGE_HOST_BIT : VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                       VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &before, 0, nullptr, 0, nullptr);
  VkBufferCopy region{0, 0, size_};
  vkCmdCopyBuffer(commands, from, to, 1, &region);
  VkMemoryBarrier after{};
  after.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  after.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  after.dstAccessMask = toDevice ? VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT : VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_TRANSFER_BIT,
                       toDevice ? VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT : VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &after, 0,
                       nullptr, 0, nullptr);
  context_.submitAndWait(commands);
}

void Buffer::fail(VkResult result, const char* call, std::uint64_t bytes, int type) {
  const std::size_t before = context_.allocatedBytes() - static_cast<std::size_t>(counted_) * size_;
  const int buffers = context_.allocations() - counted_;
  if (result == VK_ERROR_OUT_OF_DEVICE_MEMORY || result == VK_ERROR_OUT_OF_HOST_MEMORY) {
    std::string heap;
    if (bytes > context_.maxAllocationBytes())
      heap = fmt::format(", over the device's maxMemoryAllocationSize {}", formatBytes(context_.maxAllocationBytes()));
    if (result == VK_ERROR_OUT_OF_DEVICE_MEMORY && type >= 0) {
      const auto t = static_cast<std::uint32_t>(type);
      heap += fmt::format(", in a {} memory heap of {}", context_.deviceLocal(t) ? "device-local" : "host",
                          formatBytes(context_.heapBytes(t)));
    }
    const std::string earlier =
        buffers == 0 ? std::string("the first buffer")
                     : fmt::format("{} {} of {} already allocated", buffers, buffers == 1 ? "buffer" : "buffers",
                                   formatBytes(before));
    throw RuntimeError(fmt::format("Vulkan: out of {} memory ({}) allocating {} for {} on {} ({}; {}{}): use a "
                                   "smaller image or scene, or --backend cpu",
                                   result == VK_ERROR_OUT_OF_HOST_MEMORY ? "host" : "device", resultName(result),
                                   formatBytes(bytes), purpose_, context_.info().name, call, earlier, heap));
  }
  if (result == VK_ERROR_MEMORY_MAP_FAILED)
    throw RuntimeError(fmt::format("Vulkan: cannot map {} of {} into host memory (VK_ERROR_MEMORY_MAP_FAILED) on {}",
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

// --- images -------------------------------------------------------------------------------

Image::Image(Context& context, std::uint32_t width, std::uint32_t height, const float* rgba, std::string purpose)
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
  sampler_ = VK_NULL_HANDLE, view_ = VK_NULL_HANDLE, image_ = VK_NULL_HANDLE, memory_ = VK_NULL_HANDLE;
}

void Image::create(const float* rgba) {
  const std::uint32_t largest = context_.maxImageDimension2D();
  if (width_ > largest || height_ > largest)
    throw RuntimeError(fmt::format("Vulkan: {} is {} x {} texels, larger than {} can sample (maxImageDimension2D "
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
    throw RuntimeError(fmt::format("Vulkan: out of {} memory ({}) allocating {} for {} on {}: use a smaller image, "
                                   "or --backend cpu",
                                   r == VK_ERROR_OUT_OF_HOST_MEMORY ? "host" : "device", resultName(r),
                                   formatBytes(req.size), purpose_, context_.info().name));
  context_.check(r, "vkAllocateMemory");
  context_.check(vkBindImageMemory(d, image_, memory_, 0), "vkBindImageMemory");

  // The texels through a staging buffer: undefined -> transfer destination, the copy,
  // then shader-read-only for the kernels.
  const std::size_t bytes = std::size_t{width_} * height_ * 4 * sizeof(float);
  Buffer staging(context_, bytes, purpose_ + " (staging)", Placement::Host);
  staging.upload(rgba, bytes);
  VkCommandBuffer commands = context_.beginCommands();
  VkImageMemoryBarrier toTransfer{};
  toTransfer.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER;
  toTransfer.srcAccessMask = 0;
  toTransfer.dstAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  toTransfer.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  toTransfer.newLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
  toTransfer.srcQueueFamilyIndex = toTransfer.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  toTransfer.image = image_;
  toTransfer.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_HOST_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0,
                       nullptr, 1, &toTransfer);
  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {width_, height_, 1};
  vkCmdCopyBufferToImage(commands, staging.handle(), image_, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
  VkImageMemoryBarrier toShader = toTransfer;
  toShader.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  toShader.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
  toShader.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
  toShader.newLayout = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
  vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 0, nullptr,
                       0, nullptr, 1, &toShader);
  context_.submitAndWait(commands);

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
  sampler.addressModeU = sampler.addressModeV = sampler.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  sampler.maxLod = 0.0f;
  context_.check(vkCreateSampler(d, &sampler, nullptr, &sampler_), "vkCreateSampler");
}

// --- kernels ------------------------------------------------------------------------------

ComputeKernel::ComputeKernel(Context& context, const std::uint32_t* spirv, std::size_t spirvBytes,
                             const std::vector<std::uint32_t>& bindings, std::uint32_t pushBytes,
                             const std::vector<std::uint32_t>& imageBindings)
    : context_(context), pushBytes_(pushBytes) {
  try {
    prepareDescriptorSet(bindings, imageBindings);
    preparePipeline(spirv, spirvBytes);
    prepareTimestamps();
  } catch (...) {
    release();
    throw;
  }
}

ComputeKernel::~ComputeKernel() { release(); }

void ComputeKernel::release() {
  if (context_.abandoned()) return;  // a hung submission may still use it (Context::abandoned)
  VkDevice d = context_.device();
  if (queries_) vkDestroyQueryPool(d, queries_, nullptr);
  if (pipeline_) vkDestroyPipeline(d, pipeline_, nullptr);
  if (layout_) vkDestroyPipelineLayout(d, layout_, nullptr);
  if (pool_) vkDestroyDescriptorPool(d, pool_, nullptr);
  if (setLayout_) vkDestroyDescriptorSetLayout(d, setLayout_, nullptr);
  queries_ = VK_NULL_HANDLE, pipeline_ = VK_NULL_HANDLE, layout_ = VK_NULL_HANDLE;
  pool_ = VK_NULL_HANDLE, setLayout_ = VK_NULL_HANDLE;
}

void ComputeKernel::prepareDescriptorSet(const std::vector<std::uint32_t>& bindings,
                                         const std::vector<std::uint32_t>& imageBindings) {
  std::vector<VkDescriptorSetLayoutBinding> layoutBindings;
  for (const auto& [list, type] : {std::pair{&bindings, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
                                   std::pair{&imageBindings, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER}})
    for (std::uint32_t b : *list) {
      VkDescriptorSetLayoutBinding lb{};
      lb.binding = b;
      lb.descriptorType = type;
      lb.descriptorCount = 1;
      lb.stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
      layoutBindings.push_back(lb);
    }
  VkDescriptorSetLayoutCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
  info.bindingCount = static_cast<std::uint32_t>(layoutBindings.size());
  info.pBindings = layoutBindings.data();
  BENDRAY_VK_CHECK(vkCreateDescriptorSetLayout(context_.device(), &info, nullptr, &setLayout_));
  std::vector<VkDescriptorPoolSize> sizes;
  if (!bindings.empty())
    sizes.push_back({VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, static_cast<std::uint32_t>(bindings.size())});
  if (!imageBindings.empty())
    sizes.push_back({VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, static_cast<std::uint32_t>(imageBindings.size())});
  VkDescriptorPoolCreateInfo pool{};
  pool.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  pool.maxSets = 1;
  pool.poolSizeCount = static_cast<std::uint32_t>(sizes.size());
  pool.pPoolSizes = sizes.data();
  BENDRAY_VK_CHECK(vkCreateDescriptorPool(context_.device(), &pool, nullptr, &pool_));
  VkDescriptorSetAllocateInfo alloc{};
  alloc.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
  alloc.descriptorPool = pool_;
  alloc.descriptorSetCount = 1;
  alloc.pSetLayouts = &setLayout_;
  BENDRAY_VK_CHECK(vkAllocateDescriptorSets(context_.device(), &alloc, &set_));
}

void ComputeKernel::preparePipeline(const std::uint32_t* spirv, std::size_t spirvBytes) {
  VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, pushBytes_};
  VkPipelineLayoutCreateInfo layout{};
  layout.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
  layout.setLayoutCount = 1;
  layout.pSetLayouts = &setLayout_;
  layout.pushConstantRangeCount = pushBytes_ ? 1 : 0;
  layout.pPushConstantRanges = &range;
  BENDRAY_VK_CHECK(vkCreatePipelineLayout(context_.device(), &layout, nullptr, &layout_));
  VkShaderModuleCreateInfo module{};
  module.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
  module.codeSize = spirvBytes;
  module.pCode = spirv;
  VkShaderModule shader;
  BENDRAY_VK_CHECK(vkCreateShaderModule(context_.device(), &module, nullptr, &shader));
  VkComputePipelineCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
  info.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  info.stage.module = shader;
  info.stage.pName = "main";
  info.layout = layout_;
  if (context_.kernelStatistics()) info.flags |= VK_PIPELINE_CREATE_CAPTURE_STATISTICS_BIT_KHR;
  const VkResult r = vkCreateComputePipelines(context_.device(), VK_NULL_HANDLE, 1, &info, nullptr, &pipeline_);
  vkDestroyShaderModule(context_.device(), shader, nullptr);
  checkResult(r, "vkCreateComputePipelines", __FILE__, __LINE__);
  if (context_.kernelStatistics()) readStatistics();
}

void ComputeKernel::readStatistics() {
  const VkDevice d = context_.device();
  const auto properties = reinterpret_cast<PFN_vkGetPipelineExecutablePropertiesKHR>(
      vkGetDeviceProcAddr(d, "vkGetPipelineExecutablePropertiesKHR"));
  const auto statistics = reinterpret_cast<PFN_vkGetPipelineExecutableStatisticsKHR>(
      vkGetDeviceProcAddr(d, "vkGetPipelineExecutableStatisticsKHR"));
  if (!properties || !statistics) return;
  VkPipelineInfoKHR pipeline{};
  pipeline.sType = VK_STRUCTURE_TYPE_PIPELINE_INFO_KHR;
  pipeline.pipeline = pipeline_;
  std::uint32_t count = 0;
  if (properties(d, &pipeline, &count, nullptr) != VK_SUCCESS || count == 0) return;
  std::vector<VkPipelineExecutablePropertiesKHR> executables(count);
  for (auto& e : executables) e.sType = VK_STRUCTURE_TYPE_PIPELINE_EXECUTABLE_PROPERTIES_KHR;
  if (properties(d, &pipeline, &count, executables.data()) != VK_SUCCESS) return;
  for (std::uint32_t k = 0; k < count; ++k) {
    VkPipelineExecutableInfoKHR which{};
    which.sType = VK_STRUCTURE_TYPE_PIPELINE_EXECUTABLE_INFO_KHR;
    which.pipeline = pipeline_;
    which.executableIndex = k;
    std::uint32_t n = 0;
    if (statistics(d, &which, &n, nullptr) != VK_SUCCESS) continue;
    std::vector<VkPipelineExecutableStatisticKHR> stats(n);
    for (auto& st : stats) st.sType = VK_STRUCTURE_TYPE_PIPELINE_EXECUTABLE_STATISTIC_KHR;
    if (statistics(d, &which, &n, stats.data()) != VK_SUCCESS) continue;
    const std::string prefix = count > 1 ? fmt::format("{}: ", executables[k].name) : std::string();
    for (std::uint32_t i = 0; i < n; ++i) {
      const VkPipelineExecutableStatisticKHR& st = stats[i];
      std::string value;
      switch (st.format) {
        case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_BOOL32_KHR: value = st.value.b32 ? "yes" : "no"; break;
        case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_INT64_KHR: value = std::to_string(st.value.i64); break;
        case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_UINT64_KHR: value = std::to_string(st.value.u64); break;
        case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_FLOAT64_KHR: value = fmt::format("{:g}", st.value.f64); break;
        default: continue;
      }
      statistics_.emplace_back(prefix + st.name, value);
    }
  }
}

void ComputeKernel::prepareTimestamps() {
  VkQueryPoolCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
  info.queryType = VK_QUERY_TYPE_TIMESTAMP;
  info.queryCount = 2;
  BENDRAY_VK_CHECK(vkCreateQueryPool(context_.device(), &info, nullptr, &queries_));
}

void ComputeKernel::bind(std::uint32_t binding, const Buffer& buffer) {
  VkDescriptorBufferInfo info{buffer.handle(), 0, VK_WHOLE_SIZE};
  VkWriteDescriptorSet write{};
  write.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
  write.dstSet = set_;
  write.dstBinding = binding;
  write.descriptorCount = 1;
  write.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  write.pBufferInfo = &info;
  vkUpdateDescriptorSets(context_.device(), 1, &write, 0, nullptr);
}

void ComputeKernel::bind(std::uint32_t binding, const Image& image) {
  VkDescriptorImageInfo info{image.sampler(), image.view(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
  VkWriteDescriptorSet write{};
  write.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
  write.dstSet = set_;
  write.dstBinding = binding;
  write.descriptorCount = 1;
  write.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
  write.pImageInfo = &info;
  vkUpdateDescriptorSets(context_.device(), 1, &write, 0, nullptr);
}

double ComputeKernel::dispatch(std::uint32_t groupsX, std::uint32_t groupsY, const void* push) {
  VkCommandBuffer commands = context_.beginCommands();
  vkCmdResetQueryPool(commands, queries_, 0, 2);
  vkCmdBindPipeline(commands, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
  vkCmdBindDescriptorSets(commands, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, 1, &set_, 0, nullptr);
  if (pushBytes_) vkCmdPushConstants(commands, layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, pushBytes_, push);
  // The writes of earlier dispatches (submissions) visible to this one, which may read
  // them (a band's later samples add to the pixels: VulkanRenderer::render). A pipeline
  // barrier's first scope covers every command earlier in submission order.
  VkMemoryBarrier before{};
  before.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  before.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  before.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1,
                       &before, 0, nullptr, 0, nullptr);
  vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, 0);
  vkCmdDispatch(commands, groupsX, groupsY, 1);
  vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, 1);
  // Make the kernel's writes visible to the host that maps the buffers.
  VkMemoryBarrier barrier{};
  barrier.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  barrier.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  barrier.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &barrier, 0,
                       nullptr, 0, nullptr);
  context_.submitAndWait(commands);
  std::uint64_t stamps[2] = {0, 0};
  // The fence has signalled, so WAIT_BIT returns at once (or VK_ERROR_DEVICE_LOST).
  context_.check(vkGetQueryPoolResults(context_.device(), queries_, 0, 2, sizeof(stamps), stamps,
                                       sizeof(std::uint64_t), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
                 "vkGetQueryPoolResults");
  return static_cast<double>(stamps[1] - stamps[0]) * context_.timestampPeriod() * 1e-6;
}

}  // namespace bendray::vk
