// The fates of a traced ray, as numbers both the kernels and C++ read: GpuPixel::fate
// (gpu_scene.h) holds one, and the host turns it into a Fate (src/image/film.h;
// src/vulkan/gpu_layout.cpp checks that the two agree).
#ifndef BENDRAY_SHARED_FATE_H
#define BENDRAY_SHARED_FATE_H

#define BR_FATE_ESCAPED 0
#define BR_FATE_CAPTURED 1
#define BR_FATE_HIT 2
#define BR_FATE_BUDGET_EXHAUSTED 3
#define BR_FATE_NUMERICAL_FAILURE 4
#define BR_FATE_COUNT 5

// Added to GpuPixel::fate where the device ended the invocation's loops early (lavapipe's
// cap on the loop iterations of a shader invocation; render/profiling.glsl, docs/vulkan.md).
#define BR_FATE_LOOP_CAP 16

#endif  // BENDRAY_SHARED_FATE_H
