// VkResult checking: a failed call becomes a RuntimeError that names the call, the
// result, the file and the line (BENDRAY_VK_CHECK); the names of results and sizes for
// the messages of the other Vulkan objects.
#pragma once

#include <vulkan/vulkan.h>

#include <cstdint>
#include <string>

namespace bendray::vk {

// Throws RuntimeError naming the VkResult, the call, the file and the line.
void checkResult(VkResult result, const char* call, const char* file, int line);
const char* resultName(VkResult result);
// "12582912 bytes (12.0 MiB)".
std::string formatBytes(std::uint64_t bytes);

#define BENDRAY_VK_CHECK(call) ::bendray::vk::checkResult((call), #call, __FILE__, __LINE__)

}  // namespace bendray::vk
