#include "vulkan/compute_kernel.h"

#include <fmt/format.h>

#include <utility>

namespace bendray::vk {

ComputeKernel::ComputeKernel(Context& context, const std::uint32_t* spirv, std::size_t spirvBytes,
                             const std::vector<std::uint32_t>& bindings, std::uint32_t pushBytes,
                             const std::vector<std::uint32_t>& imageBindings,
                             const std::vector<std::int32_t>& specialization)
    : context_(context), pushBytes_(pushBytes) {
  try {
    prepareDescriptorSet(bindings, imageBindings);
    preparePipeline(spirv, spirvBytes, specialization);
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
  for (const auto& [list, type] :
       {std::pair{&bindings, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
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
    sizes.push_back(
        {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, static_cast<std::uint32_t>(bindings.size())});
  if (!imageBindings.empty())
    sizes.push_back({VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER,
                     static_cast<std::uint32_t>(imageBindings.size())});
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

void ComputeKernel::preparePipeline(const std::uint32_t* spirv, std::size_t spirvBytes,
                                    const std::vector<std::int32_t>& specialization) {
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
  // Constant k is the k-th 32-bit integer of `specialization` (VkSpecializationInfo).
  std::vector<VkSpecializationMapEntry> entries;
  for (std::size_t k = 0; k < specialization.size(); ++k)
    entries.push_back({static_cast<std::uint32_t>(k),
                       static_cast<std::uint32_t>(k * sizeof(std::int32_t)), sizeof(std::int32_t)});
  VkSpecializationInfo constants{};
  constants.mapEntryCount = static_cast<std::uint32_t>(entries.size());
  constants.pMapEntries = entries.data();
  constants.dataSize = specialization.size() * sizeof(std::int32_t);
  constants.pData = specialization.data();
  if (!specialization.empty()) info.stage.pSpecializationInfo = &constants;
  info.layout = layout_;
  if (context_.kernelStatistics()) info.flags |= VK_PIPELINE_CREATE_CAPTURE_STATISTICS_BIT_KHR;
  const VkResult r =
      vkCreateComputePipelines(context_.device(), VK_NULL_HANDLE, 1, &info, nullptr, &pipeline_);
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
        case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_BOOL32_KHR:
          value = st.value.b32 ? "yes" : "no";
          break;
        case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_INT64_KHR:
          value = std::to_string(st.value.i64);
          break;
        case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_UINT64_KHR:
          value = std::to_string(st.value.u64);
          break;
        case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_FLOAT64_KHR:
          value = fmt::format("{:g}", st.value.f64);
          break;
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
  VkDescriptorImageInfo info{image.sampler(), image.view(),
                             VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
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
  CommandBuffer recording = context_.beginCommands();
  const VkCommandBuffer commands = recording.handle();
  vkCmdResetQueryPool(commands, queries_, 0, 2);
  vkCmdBindPipeline(commands, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
  vkCmdBindDescriptorSets(commands, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, 1, &set_, 0,
                          nullptr);
  if (pushBytes_)
    vkCmdPushConstants(commands, layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, pushBytes_, push);
  // The writes of earlier dispatches (submissions) visible to this one, which may read
  // them (a band's later samples add to the pixels: VulkanRenderer::render). A pipeline
  // barrier's first scope covers every command earlier in submission order.
  memoryBarrier(commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT,
                VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
  vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, 0);
  vkCmdDispatch(commands, groupsX, groupsY, 1);
  vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, 1);
  // Make the kernel's writes visible to the host that maps the buffers.
  memoryBarrier(commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT,
                VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
  context_.submitAndWait(std::move(recording));
  std::uint64_t stamps[2] = {0, 0};
  // The fence has signalled, so WAIT_BIT returns at once (or VK_ERROR_DEVICE_LOST).
  context_.check(vkGetQueryPoolResults(context_.device(), queries_, 0, 2, sizeof(stamps), stamps,
                                       sizeof(std::uint64_t),
                                       VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
                 "vkGetQueryPoolResults");
  return static_cast<double>(timestampTicks(stamps[0], stamps[1], context_.timestampValidBits())) *
         context_.timestampPeriod() * 1e-6;
}

}  // namespace bendray::vk
