// The testing hook BENDRAY_VK_FAULT=KIND[:N] (docs/vulkan.md, "Faults"): the N-th call
// (default 1) of the matching kind reports the failure instead of calling the driver, so
// that the handling of faults a working device never shows (out of memory, failed maps,
// a lost or hung device) can be tested on any device.
#pragma once

#include <vulkan/vulkan.h>

namespace bendray::vk {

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

// The kinds of call site a fault can be injected at.
enum class FaultSite { Allocate, Map, Submit, Wait };

// Counts the calls at the plan's site and fails the N-th.
class FaultInjector {
 public:
  FaultInjector() = default;
  explicit FaultInjector(FaultPlan plan) : plan_(plan) {}
  // At a call site of the given kind, the VkResult to report instead of calling the
  // driver, or VK_SUCCESS to call it.
  VkResult at(FaultSite site);

 private:
  FaultPlan plan_;
  int calls_ = 0;  // calls at the plan's site so far
};

}  // namespace bendray::vk
