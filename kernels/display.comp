#version 460
// The viewer's display pass (src/vulkan/display_pass.h, docs/viewer.md "How a frame
// reaches the screen"): the render kernel's pixel records to 8-bit sRGB BGRA words on the
// device, as the colour tone mapped like a .png, the fates in their colours or the steps
// heat map (shared/display.h), and the frame's counts for the HUD, so that a frame never
// travels to the host to be shown. A workgroup converts BR_DISPLAY_GROUP_PIXELS pixels.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#define BR_FP32
#include "shared/compat.h"
#include "shared/display.h"
#include "shared/gpu_scene.h"

layout(local_size_x = BR_DISPLAY_LOCAL_SIZE, local_size_y = 1, local_size_z = 1) in;

layout(std430, set = 0, binding = BR_DISPLAY_BINDING_PIXELS) readonly buffer PixelBuffer0 { GpuPixel pixels0[]; };
layout(std430, set = 0, binding = BR_DISPLAY_BINDING_PIXELS_1) readonly buffer PixelBuffer1 { GpuPixel pixels1[]; };
layout(std430, set = 0, binding = BR_DISPLAY_BINDING_PIXELS_1 + 1) readonly buffer PixelBuffer2 { GpuPixel pixels2[]; };
layout(std430, set = 0, binding = BR_DISPLAY_BINDING_PIXELS_1 + 2) readonly buffer PixelBuffer3 { GpuPixel pixels3[]; };
layout(std430, set = 0, binding = BR_DISPLAY_BINDING_BGRA) writeonly buffer BgraBuffer { uint bgra[]; };
layout(std430, set = 0, binding = BR_DISPLAY_BINDING_STATS) buffer StatsBuffer { uint stats[]; };
layout(push_constant) uniform PushConstants { GpuDisplayPush push; };

shared float stepSums[BR_DISPLAY_LOCAL_SIZE];
shared uint fateCounts[BR_FATE_COUNT];
shared uint mostSteps;

// The fields of record i of chunk c (gpu_scene.h, BR_CHUNKS) that the pass reads.
float recordFateAt(uint c, uint i) {
  if (c == 0u) return pixels0[i].fate;
  if (c == 1u) return pixels1[i].fate;
  if (c == 2u) return pixels2[i].fate;
  return pixels3[i].fate;
}

float recordStepsAt(uint c, uint i) {
  if (c == 0u) return pixels0[i].steps;
  if (c == 1u) return pixels1[i].steps;
  if (c == 2u) return pixels2[i].steps;
  return pixels3[i].steps;
}

vec3 recordColourAt(uint c, uint i) {
  if (c == 0u) return pixels0[i].color;
  if (c == 1u) return pixels1[i].color;
  if (c == 2u) return pixels2[i].color;
  return pixels3[i].color;
}

uint packBgra(uvec3 rgb) { return rgb.b | (rgb.g << 8) | (rgb.r << 16) | (255u << 24); }

void main() {
  const uint lane = gl_LocalInvocationID.x;
  const bool counting = push.stage == 0;  // uniform: every barrier below is reached by all
  const bool heat = push.overlay == BR_OVERLAY_STEPS;
  const bool writing = heat != counting;  // the heat map in stage 1, the others in stage 0
  const float most = heat && !counting ? uintBitsToFloat(stats[BR_DISPLAY_STATS_MOST_STEPS]) : 0.0;
  uint fates[BR_FATE_COUNT] = uint[BR_FATE_COUNT](0u, 0u, 0u, 0u, 0u);
  float sum = 0.0, largest = 0.0;
  const uint first = gl_WorkGroupID.x * uint(BR_DISPLAY_GROUP_PIXELS) + lane;
  const uint end = min(gl_WorkGroupID.x * uint(BR_DISPLAY_GROUP_PIXELS) + uint(BR_DISPLAY_GROUP_PIXELS),
                       uint(push.pixels));
  const uint shift = uint(push.pixelChunkShift), mask = (1u << shift) - 1u;
  for (uint k = first; k < end; k += uint(BR_DISPLAY_LOCAL_SIZE)) {
    const uint c = k >> shift, i = k & mask;
    int flags;
    // Clamped: a device may fold recordedFate's NaN test away, and fates[] is indexed.
    const int fate = clamp(recordedFate(recordFateAt(c, i), flags), 0, BR_FATE_COUNT - 1);
    const float recorded = recordStepsAt(c, i);
    const float steps = recorded > 0.0 ? recorded : 0.0;  // NaN too
    if (counting) {
      fates[fate] += 1u;
      sum += steps;
      largest = max(largest, steps);
    }
    if (!writing) continue;
    if (push.overlay == BR_OVERLAY_COLOUR) {
      const vec3 rgb = recordColourAt(c, i);
      bgra[k] = packBgra(uvec3(displayByte(displayChannel(rgb.r, push.colourScale, BR_TONE_ACES)),
                               displayByte(displayChannel(rgb.g, push.colourScale, BR_TONE_ACES)),
                               displayByte(displayChannel(rgb.b, push.colourScale, BR_TONE_ACES))));
    } else if (push.overlay == BR_OVERLAY_FATES) {
      bgra[k] = (255u << 24) | fateColourRgb(fate);  // 0xRRGGBB is the word's low bytes B, G, R
    } else {
      const vec3 rgb = heatColour(heatPosition(steps, most));
      bgra[k] = packBgra(uvec3(displayByte(rgb.r), displayByte(rgb.g), displayByte(rgb.b)));
    }
  }
  if (!counting) return;
  // The workgroup's counts: shared atomics for the fates and the most steps, a tree in
  // shared memory for the sum of steps; then one global atomic a count.
  if (lane < BR_FATE_COUNT) fateCounts[lane] = 0u;
  if (lane == 0u) mostSteps = 0u;
  stepSums[lane] = sum;
  barrier();
  [[unroll]] for (int f = 0; f < BR_FATE_COUNT; ++f)
    if (fates[f] > 0u) atomicAdd(fateCounts[f], fates[f]);
  atomicMax(mostSteps, floatBitsToUint(largest));
  [[dont_unroll]] for (uint half_ = uint(BR_DISPLAY_LOCAL_SIZE) / 2u; half_ > 0u; half_ >>= 1u) {
    if (lane < half_) stepSums[lane] += stepSums[lane + half_];
    barrier();
  }
  if (lane < BR_FATE_COUNT) atomicAdd(stats[BR_DISPLAY_STATS_FATES + lane], fateCounts[lane]);
  if (lane == 0u) {
    atomicMax(stats[BR_DISPLAY_STATS_MOST_STEPS], mostSteps);
    stats[BR_DISPLAY_STATS_SUMS + gl_WorkGroupID.x] = floatBitsToUint(stepSums[0]);
  }
}
