// The probe kernel (kernels/probe.comp, fp64): every function of kernels/shared/ as the
// GPU evaluates it, for a table of inputs, on a renderer's scene (its masses and model).
// The test suite holds each output to the C++ instantiation of the same function
// (tests/vulkan/probe_test.cpp).
#pragma once

#include "vulkan/vulkan_renderer.h"

#include <shared/probe_layout.h>

#include <array>
#include <vector>

namespace bendray {

// One row of the probe's table: inputs at the BR_PROBE_* offsets below BR_PROBE_INPUTS,
// outputs after them (kernels/shared/probe_layout.h).
using ProbeRow = std::array<double, BR_PROBE_STRIDE>;

// Runs the probe kernel on every row (its inputs) with the scene buffers of `renderer`
// (fp64 only: RuntimeError otherwise) and returns the rows with the outputs filled in.
std::vector<ProbeRow> runKernelProbe(VulkanRenderer& renderer, const std::vector<ProbeRow>& rows);

}  // namespace bendray
