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
// The stages, one file each under render/, included in order (each uses only those
// before it): bindings (descriptor set, push constants), then ../scene_constants.glsl (the
// scene's switches, specialization constants), profiling (counters, clocks, the
// loop-cap probe), scene_query (primitives, BVH, intersectScene), launch (camera rays,
// rays that leave a surface, relaunch), regions (influence regions, straight tails), walk
// (walkPass: one ray, pass by pass, to its fate), sky (backgrounds), shading (radiance:
// mirrors, shadow rays), sampling (the jitter), film (the pixel's record), ray_state (a
// suspended ray's state, the live lists). main, at the end, is the list of stages each
// sample of a pixel goes through.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#ifdef BR_CLOCK
// The timed variant (docs/vulkan.md, "Where the time goes"): subgroup clock cycles of the
// whole invocation, of its scene queries and of its integration steps (VK_KHR_shader_clock).
#extension GL_ARB_shader_clock : require
#endif

#include "shared/cie.h"
#include "shared/compat.h"
#include "shared/dopri5.h"
#include "shared/emission.h"
#include "shared/fate.h"
#include "shared/gpu_scene.h"
#include "shared/hash.h"
#include "shared/kerr_schild.h"
#include "shared/mass_rules.h"
#include "shared/primitives.h"
#include "shared/sky.h"
#include "shared/step_control.h"
#include "shared/straight_tail.h"

#include "render/bindings.glsl"
#include "scene_constants.glsl"

#include "geodesic.glsl"

const real kInf = R(1e30);
const float kPi = 3.14159265358979323846;

#include "render/profiling.glsl"
#include "render/scene_query.glsl"
#include "render/launch.glsl"
#include "render/regions.glsl"
#include "render/walk.glsl"
#include "render/sky.glsl"
#include "render/shading.glsl"
#include "render/sampling.glsl"
#include "render/film.glsl"

#include "render/ray_state.glsl"

// Sample s of pixel (i, j) started: its jitter, its camera ray, its path and the walk of
// that ray.
void startSample(int i, int j, int s, out Path path, out Walk w) {
  real jx, jy;
  sampleJitter(i, j, s, jx, jy);
  rvec4 x, p;
  cameraRay(i, j, jx, jy, x, p);
  path = startPath(p);
  w = startWalk(x, p, path.maxPath);
}

// One pixel's samples of this dispatch (pbrt-v4's wavefront render loop, one pixel at a
// time), from its first sample or from where its ray was suspended: each sample's jitter
// and camera ray, the walk of every ray its path takes (shadow rays, mirrors), its
// radiance and its record on the film. After tile.passBudget passes of walks the ray is
// suspended (ray_state.glsl) and a later dispatch of the live rays resumes it; then the
// loop-cap probe, and the pixel written. The walk's passes are a loop of their own inside
// the loop over the path's rays: the lanes of a SIMD group run a branch together whenever
// any one of them takes it, so with the shading inside the pass loop a group paid the
// shading and the start of the next ray at every pass where one of its rays ended; here
// the group's walks run to their ends (or to the budget) first and the group shades them
// together (docs/vulkan.md, "Rays that resume").
void main() {
  int i, j;
  uint k;
  if (!rayOfDispatch(i, j, k)) return;
  startCounters();
  PixelSamples film;
  Path path;
  Walk w;
  int s = tile.sampleBegin;
  bool cut = false;
  if (tile.resume != 0) {
    film.index = j * int(params.width) + i;
    loadRay(k, w, path, film, s, cut);
  } else {
    film = openPixel(i, j);
    if (s < tile.sampleEnd) startSample(i, j, s, path, w);
  }
  bool done = s >= tile.sampleEnd;
  int pass = 0;
  while (!done) {
    bool walking = true;
    while (tile.passBudget <= 0 || pass < tile.passBudget) {
      ++pass;
      if (!walkPass(w)) {
        walking = false;
        break;
      }
    }
    if (walking) break;
    Trace tr = finished(w);
    const bool cameraRay = path.ray == 0;
    rvec4 x, p;
    const bool more = radiance(path, tr, x, p);  // sets the camera ray's redshift and disk radius
    if (cameraRay) addTrace(film, s, tr);
    if (more) {
      w = startWalk(x, p, path.maxPath);
      continue;
    }
    addColor(film, path.color);
    ++s;
    if (s < tile.sampleEnd) startSample(i, j, s, path, w);
    else done = true;
  }
  cut = cut || loopCapRanOut();
  if (!done) {
    suspendRay(k, w, path, film, s, cut);
    return;
  }
  if (cut) loopCapFlag(film.px);
  closePixel(film);
}
