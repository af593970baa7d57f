#version 460
// The adaptive Vulkan renderer's kernel: one invocation per pixel of the dispatched tile.
// Compiled twice (docs/vulkan.md): with BR_FP32 defined the physics runs in float, without
// it in double (shaderFloat64).
//
// A ray outside every mass's influence region is a straight line: one scene query up to
// the next region's boundary (or to infinity), its direction turned there by the
// first-order bending accumulated on the way (straight_tail.h). Inside a region it is
// integrated (dopri5 with the CPU tracer's error norm and controller, or fixed-step rk4
// with h = step * stepScale, as the CPU's fixed-step rule), every chord one scene query.
// Escaping rays get the first-order tail applied to their direction for the background
// lookup. Uniform mode (the seed paper's baseline) marches every ray with one fixed step
// length until it leaves the world's bounding sphere.
//
// The stages, one file each under render/, in the order they are included (each uses
// only those before it): bindings, profiling (counters and clocks), scene_query, launch
// (states of rays that leave a surface), walk (traceRay), sky, shading (radiance),
// sampling (the jitter); main below runs them for each sample of the pixel.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#ifdef BR_CLOCK
// The timed variant (docs/vulkan.md, "Where the time goes"): subgroup clock cycles of the
// whole invocation, of its scene queries and of its integration steps (VK_KHR_shader_clock).
#extension GL_ARB_shader_clock : require
#endif

#include "shared/compat.h"
#include "shared/gpu_scene.h"
#include "shared/kerr_schild.h"
#include "shared/straight_tail.h"

#include "render/bindings.glsl"

#include "shared/gpu_geodesic.h"

const real kInf = R(1e30);
const float kPi = 3.14159265358979323846;

// Fates (film.h).
const int kEscaped = 0;
const int kCaptured = 1;
const int kHit = 2;
const int kBudget = 3;
const int kFailure = 4;

#include "render/profiling.glsl"
#include "render/scene_query.glsl"
#include "render/launch.glsl"
#include "render/walk.glsl"
#include "render/sky.glsl"
#include "render/shading.glsl"
#include "render/sampling.glsl"

void main() {
  const int i = tile.tileX + int(gl_GlobalInvocationID.x);
  const int j = tile.tileY + int(gl_GlobalInvocationID.y);
  if (int(gl_GlobalInvocationID.x) >= tile.tileWidth || int(gl_GlobalInvocationID.y) >= tile.tileHeight) return;
  const int width = int(params.image.x), height = int(params.image.y);
  if (i >= width || j >= height) return;
  gQueries = 0;
#ifdef BR_CLOCK
  const uint64_t invocationStart = clockARB();
  gQueryCycles = 0ul;
  gStepCycles = 0ul;
#endif

  const rvec4 camera = hiLo4(params.cameraHi, params.cameraLo);
  const uint64_t seed = (uint64_t(uint(params.seedHi)) << 32) | uint64_t(uint(params.seedLo));
  // A frame's samples may come in several dispatches (VulkanOptions::samplesPerDispatch):
  // the first starts the pixel, each later one adds its samples' share of the colour and
  // its counts to what the ones before wrote. The AOVs are sample 0's.
  const int k = j * width + i;
  GpuPixel px;
  if (tile.sampleBegin == 0) {
    px.color = vec4(0.0);
    px.escape = vec4(0.0);
    px.fate = float(kFailure);
    px.id = -1.0;
    px.steps = 0.0;
    px.queries = 0.0;
    px.hit = vec4(0.0);
    px.cycles = vec4(0.0);
  } else {
    px = pixels[k];
  }
  vec3 color = vec3(0.0);
  float stepsInside = 0.0, rejected = 0.0;
  for (int s = tile.sampleBegin; s < tile.sampleEnd; ++s) {
    real jx = R(0.5), jy = R(0.5);
    if (params.samples > 1) {
      const uint64_t key = mixHash(seed ^ mixHash(uint64_t(j) * 65536ul + uint64_t(i)) ^ (uint64_t(s) << 40));
      jx = real(toUnit(mixHash(key)));
      jy = real(toUnit(mixHash(key + 1ul)));
    }
    // Camera::localDirection.
    const real u = R(2.0) * (real(i) + jx) / real(width) - R(1.0);
    const real v = R(1.0) - R(2.0) * (real(j) + jy) / real(height);
    const real tanHalf = real(params.image.z), aspect = real(params.image.w);
    const rvec3 n = normalize(rvec3(u * tanHalf * aspect, v * tanHalf, R(1.0)));
    rvec4 x = camera, p;
    if (params.model == BR_MODEL_NEWTONIAN) {
      const rvec4 spatial = n.x * hiLo4(params.contravariantHi[1], params.contravariantLo[1]) +
                            n.y * hiLo4(params.contravariantHi[2], params.contravariantLo[2]) +
                            n.z * hiLo4(params.contravariantHi[3], params.contravariantLo[3]);
      p = rvec4(R(0.0), normalize(spatial.yzw));
    } else {
      p = hiLo4(params.covariantHi[0], params.covariantLo[0]) +
          n.x * hiLo4(params.covariantHi[1], params.covariantLo[1]) +
          n.y * hiLo4(params.covariantHi[2], params.covariantLo[2]) +
          n.z * hiLo4(params.covariantHi[3], params.covariantLo[3]);
    }
    Trace tr;
    color += radiance(x, p, tr);
    px.steps += float(tr.steps);
    stepsInside += float(tr.stepsInside);
    rejected += float(tr.rejected);
    if (s == 0) {
      px.fate = float(tr.fate);
      px.id = tr.fate == kHit ? float(tr.object) : -1.0;
      px.escape = vec4(tr.fate == kEscaped ? vec3(tr.escape) : vec3(0.0), float(tr.constraint));
      px.hit = vec4(tr.fate == kHit ? vec3(tr.point) : vec3(0.0), 0.0);
    }
  }
  // The loop-cap probe. llvmpipe (lavapipe) bounds every shader invocation's loops: one
  // counter per invocation's group of SIMD lanes, set to LP_MAX_TGSI_LOOP_ITERATIONS
  // (65535) and decremented at every pass round any loop, ends all its loops once it runs
  // out (Mesa, gallivm/lp_bld_ir_common.c, lp_exec_endloop). A ray cut short that way
  // falls out of traceRay's loop as budget exhausted, whatever integrator.max_steps, and
  // every later loop of the group (shadow rays, BVH traversals) stops after one pass. A
  // loop of params.loopProbe (2, unknown to the compiler) passes that runs fewer tells
  // that this happened to the group this pixel ran in; the host counts and reports these
  // pixels. Elsewhere the probe always runs its two passes.
  int probePasses = 0;
  for (int q = 0; q < params.loopProbe; ++q) ++probePasses;
  if (probePasses < params.loopProbe && px.fate < float(BR_FATE_LOOP_CAP)) px.fate += float(BR_FATE_LOOP_CAP);
  px.hit.w += stepsInside;
  px.color = vec4(px.color.xyz + color / float(params.samples), 1.0);
  px.queries += float(gQueries);
  px.cycles.w += rejected;
#ifdef BR_CLOCK
  px.cycles.xyz += vec3(float(clockARB() - invocationStart), float(gQueryCycles), float(gStepCycles));
#endif
  pixels[k] = px;
}
