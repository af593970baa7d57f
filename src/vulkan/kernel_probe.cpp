#include "vulkan/kernel_probe.h"

#include "core/error.h"

#include <shared/gpu_scene.h>

#include <algorithm>

#include "probe_fp64.spv.h"

namespace bendray {

std::vector<ProbeRow> runKernelProbe(VulkanRenderer& renderer, const std::vector<ProbeRow>& rows) {
  if (renderer.precision() != VulkanPrecision::Fp64)
    throw RuntimeError("the probe kernel runs in fp64: set vulkan.precision = \"fp64\"");
  if (rows.empty()) return {};
  const std::size_t bytes = rows.size() * sizeof(ProbeRow);
  vk::Buffer table(renderer.context(), bytes, "the probe table");
  table.upload(rows.data(), bytes);
  vk::ComputeKernel kernel(renderer.context(), kProbeFp64Spv, sizeof(kProbeFp64Spv),
                           {BR_BINDING_PARAMS, BR_BINDING_MASSES, BR_BINDING_PROBE},
                           static_cast<std::uint32_t>(sizeof(gpu::GpuPush)));
  kernel.bind(BR_BINDING_PARAMS, renderer.sceneBuffer(BR_BINDING_PARAMS));
  kernel.bind(BR_BINDING_MASSES, renderer.sceneBuffer(BR_BINDING_MASSES));
  kernel.bind(BR_BINDING_PROBE, table);
  const gpu::GpuPush push{0, 0, static_cast<int>(rows.size()), 1, 0, 0, 0, 0, 0, 0, 0};
  kernel.dispatch(static_cast<std::uint32_t>((rows.size() + 63) / 64), 1, &push);
  table.download();
  std::vector<ProbeRow> out(rows.size());
  const auto* data = static_cast<const ProbeRow*>(table.data());
  std::copy(data, data + rows.size(), out.begin());
  return out;
}

}  // namespace bendray
