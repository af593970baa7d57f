// A physical device as the loader reports it: name, kind, Vulkan version and the
// features bendray needs, before any logical device is created (bendray info lists them;
// Context picks one).
#pragma once

#include <vulkan/vulkan.h>

#include <cstdint>
#include <string>
#include <vector>

namespace bendray::vk {

// VkPhysicalDeviceType, for the choices that depend on what runs the kernels (a CPU
// device such as lavapipe is given longer submission timeouts and one sample a dispatch).
enum class DeviceKind { Cpu, Integrated, Discrete, Virtual, Other };
DeviceKind deviceKind(VkPhysicalDeviceType type);
// For messages and listings: "discrete GPU", "integrated GPU", "virtual GPU", "CPU", "other".
const char* deviceKindName(DeviceKind kind);

struct DeviceInfo {
  int index = 0;
  std::string name;
  DeviceKind kind = DeviceKind::Other;
  std::uint32_t apiVersion = 0;
  bool float64 = false;  // shaderFloat64
  bool int64 = false;    // shaderInt64
  bool computeQueue = false;
  bool suitable = false;  // Vulkan 1.2, a compute queue, shaderInt64
};

// What `device` (the loader's device number `index`) offers.
DeviceInfo describeDevice(VkPhysicalDevice device, int index);
// The instance's physical devices (empty if the loader cannot enumerate them).
std::vector<VkPhysicalDevice> physicalDevices(VkInstance instance);

}  // namespace bendray::vk
