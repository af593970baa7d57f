#version 460
// The viewer's display pass (src/vulkan/display_pass.h, docs/viewer.md "How a frame
// reaches the screen"): the render kernel's pixel records to 8-bit sRGB BGRA words on the
// device, as the colour tone mapped like a .png, the fates in their colours or the steps
// heat map (shared/display.h), and the frame's counts for the HUD, so that a frame never
// travels to the host to be shown. One invocation a pixel, in square workgroups.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#define BR_FP32
#include "shared/compat.h"
#include "shared/display.h"
#include "shared/gpu_scene.h"

layout(local_size_x = BR_DISPLAY_LOCAL_SIZE, local_size_y = BR_DISPLAY_LOCAL_SIZE, local_size_z = 1) in;

layout(std430, set = 0, binding = BR_DISPLAY_BINDING_PIXELS) readonly buffer PixelBuffer { GpuPixel pixels[]; };
layout(std430, set = 0, binding = BR_DISPLAY_BINDING_BGRA) writeonly buffer BgraBuffer { uint bgra[]; };
layout(std430, set = 0, binding = BR_DISPLAY_BINDING_STATS) buffer StatsBuffer { uint stats[]; };
layout(push_constant) uniform PushConstants { GpuDisplayPush push; };

const uint kGroupSize = BR_DISPLAY_LOCAL_SIZE * BR_DISPLAY_LOCAL_SIZE;
shared float stepSums[kGroupSize];
shared uint fateCounts[BR_FATE_COUNT];
shared uint mostSteps;

uint packBgra(uvec3 rgb) { return rgb.b | (rgb.g << 8) | (rgb.r << 16) | (255u << 24); }

void main() {
  const uint lane = gl_LocalInvocationIndex;
  const bool counting = push.stage == 0;  // uniform: every barrier below is reached by all
  if (counting) {
    if (lane < BR_FATE_COUNT) fateCounts[lane] = 0u;
    if (lane == 0u) mostSteps = 0u;
    barrier();
  }
  const ivec2 at = ivec2(gl_GlobalInvocationID.xy);
  const bool inside = at.x < push.width && at.y < push.height;
  float steps = 0.0;
  if (inside) {
    const uint k = uint(at.y) * uint(push.width) + uint(at.x);
    const GpuPixel p = pixels[k];
    int flags;
    const int fate = recordedFate(p.fate, flags);
    steps = max(p.steps, 0.0);
    if (counting) {
      atomicAdd(fateCounts[fate], 1u);
      atomicMax(mostSteps, floatBitsToUint(steps));
    }
    const bool heat = push.overlay == BR_OVERLAY_STEPS;
    if (heat != counting) {
      uvec3 rgb;
      if (push.overlay == BR_OVERLAY_COLOUR) {
        rgb = uvec3(displayByte(displayChannel(p.color.r, push.colourScale, BR_TONE_ACES)),
                    displayByte(displayChannel(p.color.g, push.colourScale, BR_TONE_ACES)),
                    displayByte(displayChannel(p.color.b, push.colourScale, BR_TONE_ACES)));
      } else if (push.overlay == BR_OVERLAY_FATES) {
        rgb = uvec3(kFateColours[3 * fate], kFateColours[3 * fate + 1], kFateColours[3 * fate + 2]);
      } else {
        const float most = uintBitsToFloat(stats[BR_DISPLAY_STATS_MOST_STEPS]);
        const vec3 c = heatColour(heatPosition(steps, most));
        rgb = uvec3(displayByte(c.r), displayByte(c.g), displayByte(c.b));
      }
      bgra[k] = packBgra(rgb);
    }
  }
  if (!counting) return;
  // The workgroup's sum of steps (a tree in shared memory), then one atomic a count.
  stepSums[lane] = steps;
  barrier();
  [[dont_unroll]] for (uint half_ = kGroupSize / 2u; half_ > 0u; half_ >>= 1u) {
    if (lane < half_) stepSums[lane] += stepSums[lane + half_];
    barrier();
  }
  if (lane < BR_FATE_COUNT) atomicAdd(stats[BR_DISPLAY_STATS_FATES + lane], fateCounts[lane]);
  if (lane == 0u) {
    atomicMax(stats[BR_DISPLAY_STATS_MOST_STEPS], mostSteps);
    const uint group = gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
    stats[BR_DISPLAY_STATS_SUMS + group] = floatBitsToUint(stepSums[0]);
  }
}
