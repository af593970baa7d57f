#include "vulkan/fault_injection.h"

#include "core/error.h"

#include <fmt/format.h>

#include <cstdlib>
#include <string>

namespace bendray::vk {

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
      throw RuntimeError(
          fmt::format("BENDRAY_VK_FAULT='{}': the count after ':' must be an integer >= 1", value));
    plan.nth = static_cast<int>(n);
  }
  if (kind == "oom") plan.kind = FaultKind::OutOfDeviceMemory;
  else if (kind == "oom-host") plan.kind = FaultKind::OutOfHostMemory;
  else if (kind == "map") plan.kind = FaultKind::MapFailed;
  else if (kind == "lost") plan.kind = FaultKind::LostAtSubmit;
  else if (kind == "lost-wait") plan.kind = FaultKind::LostAtWait;
  else if (kind == "hang") plan.kind = FaultKind::Hang;
  else
    throw RuntimeError(
        fmt::format("BENDRAY_VK_FAULT='{}': unknown fault (expected oom, oom-host, map, lost, "
                    "lost-wait or hang, optionally followed by :N)",
                    value));
  return plan;
}

VkResult FaultInjector::at(FaultSite site) {
  FaultSite where = FaultSite::Allocate;
  VkResult result = VK_SUCCESS;
  switch (plan_.kind) {
    case FaultKind::None: return VK_SUCCESS;
    case FaultKind::OutOfDeviceMemory:
      where = FaultSite::Allocate, result = VK_ERROR_OUT_OF_DEVICE_MEMORY;
      break;
    case FaultKind::OutOfHostMemory:
      where = FaultSite::Allocate, result = VK_ERROR_OUT_OF_HOST_MEMORY;
      break;
    case FaultKind::MapFailed: where = FaultSite::Map, result = VK_ERROR_MEMORY_MAP_FAILED; break;
    case FaultKind::LostAtSubmit: where = FaultSite::Submit, result = VK_ERROR_DEVICE_LOST; break;
    case FaultKind::LostAtWait: where = FaultSite::Wait, result = VK_ERROR_DEVICE_LOST; break;
    case FaultKind::Hang: where = FaultSite::Wait, result = VK_TIMEOUT; break;
  }
  if (where != site || ++calls_ != plan_.nth) return VK_SUCCESS;
  return result;
}

}  // namespace bendray::vk
