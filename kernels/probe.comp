#version 460
// The probe kernel (fp64 only): one rk4 step of each ray of a table, with the render
// kernel's right-hand side and step (shared/gpu_geodesic.h), so a test can hold the GPU
// physics to the CPU's rk4Step (src/geodesic/integrators.h) ray by ray.
//
// Table layout (doubles, kProbeStride per ray): x (4), p (4), h, unused, then the kernel
// writes x (4) and p (4) after the step.
#extension GL_GOOGLE_include_directive : require

#include "shared/compat.h"
#include "shared/gpu_scene.h"
#include "shared/kerr_schild.h"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(std430, set = 0, binding = BR_BINDING_PARAMS) readonly buffer ParamsBuffer { GpuParams params; };
layout(std430, set = 0, binding = BR_BINDING_MASSES) readonly buffer MassBuffer { GpuMass masses[]; };
layout(std430, set = 0, binding = BR_BINDING_PROBE) buffer ProbeBuffer { double probe[]; };

layout(push_constant) uniform PushConstants { GpuPush tile; };

#include "shared/gpu_geodesic.h"

const int kProbeStride = 18;

void main() {
  const int ray = int(gl_GlobalInvocationID.x);
  if (ray >= tile.tileWidth) return;
  const int base = ray * kProbeStride;
  rvec4 x = rvec4(probe[base + 0], probe[base + 1], probe[base + 2], probe[base + 3]);
  rvec4 p = rvec4(probe[base + 4], probe[base + 5], probe[base + 6], probe[base + 7]);
  const real h = probe[base + 8];
  rvec4 kx, kp;
  geodesicRhs(x, p, kx, kp);
  rk4Step(x, p, kx, kp, h);
  for (int k = 0; k < 4; ++k) {
    probe[base + 10 + k] = x[k];
    probe[base + 14 + k] = p[k];
  }
}
