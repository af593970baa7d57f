// One compute pipeline over storage buffers at the given bindings of set 0, and combined
// image samplers at `imageBindings`, with `pushBytes` of push constants and the values of
// the kernel's specialization constants 0, 1, ... (`specialization`; none: the kernel's
// defaults); each dispatch is one submission, timed by timestamp queries.
#pragma once

#include "vulkan/buffer.h"
#include "vulkan/context.h"
#include "vulkan/image.h"

#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace bendray::vk {

class ComputeKernel {
 public:
  ComputeKernel(Context& context, const std::uint32_t* spirv, std::size_t spirvBytes,
                const std::vector<std::uint32_t>& bindings, std::uint32_t pushBytes,
                const std::vector<std::uint32_t>& imageBindings = {},
                const std::vector<std::int32_t>& specialization = {});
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
  void prepareDescriptorSet(const std::vector<std::uint32_t>& bindings,
                            const std::vector<std::uint32_t>& imageBindings);
  void preparePipeline(const std::uint32_t* spirv, std::size_t spirvBytes,
                       const std::vector<std::int32_t>& specialization);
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
