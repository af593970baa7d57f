// std430 layout checks of the structs shared with the kernels (kernels/shared/gpu_scene.h):
// every size and offset as GLSL's std430 rules place them (vec4 and mat4 aligned to 16,
// scalars to 4, struct sizes rounded up to 16).
#include <shared/gpu_scene.h>

#include <cstddef>

namespace bendray::gpu {

static_assert(sizeof(vec4) == 16 && sizeof(mat4) == 64);

static_assert(offsetof(GpuParams, covariantHi) == 0);
static_assert(offsetof(GpuParams, covariantLo) == 64);
static_assert(offsetof(GpuParams, contravariantHi) == 128);
static_assert(offsetof(GpuParams, contravariantLo) == 192);
static_assert(offsetof(GpuParams, cameraHi) == 256);
static_assert(offsetof(GpuParams, cameraLo) == 272);
static_assert(offsetof(GpuParams, image) == 288);
static_assert(offsetof(GpuParams, background0) == 304);
static_assert(offsetof(GpuParams, background1) == 320);
static_assert(offsetof(GpuParams, worldToSky) == 336);
static_assert(offsetof(GpuParams, world) == 400);
static_assert(offsetof(GpuParams, limits) == 416);
static_assert(offsetof(GpuParams, footprint) == 432);
static_assert(offsetof(GpuParams, control) == 448);
static_assert(offsetof(GpuParams, geometryLower) == 464);
static_assert(offsetof(GpuParams, geometryUpper) == 480);
static_assert(offsetof(GpuParams, model) == 496);
static_assert(offsetof(GpuParams, mode) == 500);
static_assert(offsetof(GpuParams, massCount) == 504);
static_assert(offsetof(GpuParams, primitiveCount) == 508);
static_assert(offsetof(GpuParams, materialCount) == 512);
static_assert(offsetof(GpuParams, lightCount) == 516);
static_assert(offsetof(GpuParams, instanceCount) == 520);
static_assert(offsetof(GpuParams, tlasRoot) == 524);
static_assert(offsetof(GpuParams, maxSteps) == 528);
static_assert(offsetof(GpuParams, maxBounces) == 532);
static_assert(offsetof(GpuParams, samples) == 536);
static_assert(offsetof(GpuParams, backgroundKind) == 540);
static_assert(offsetof(GpuParams, skyWidth) == 544);
static_assert(offsetof(GpuParams, skyHeight) == 548);
static_assert(offsetof(GpuParams, seedLo) == 552);
static_assert(offsetof(GpuParams, seedHi) == 556);
static_assert(offsetof(GpuParams, nodeChunkShift) == 560);
static_assert(offsetof(GpuParams, triangleChunkShift) == 564);
static_assert(offsetof(GpuParams, loopProbe) == 568);
static_assert(sizeof(GpuParams) == 576);

static_assert(offsetof(GpuMass, centerHi) == 0);
static_assert(offsetof(GpuMass, centerLo) == 16);
static_assert(offsetof(GpuMass, spin) == 32);
static_assert(offsetof(GpuMass, frameHi) == 48);
static_assert(offsetof(GpuMass, frameLo) == 112);
static_assert(offsetof(GpuMass, radii) == 176);
static_assert(offsetof(GpuMass, object) == 192);
static_assert(sizeof(GpuMass) == 208);

static_assert(offsetof(GpuPrimitive, centerRadius) == 0);
static_assert(offsetof(GpuPrimitive, axisInner) == 16);
static_assert(offsetof(GpuPrimitive, e1Thickness) == 32);
static_assert(offsetof(GpuPrimitive, e2) == 48);
static_assert(offsetof(GpuPrimitive, kind) == 64);
static_assert(offsetof(GpuPrimitive, object) == 68);
static_assert(offsetof(GpuPrimitive, material) == 72);
static_assert(sizeof(GpuPrimitive) == 80);

static_assert(offsetof(GpuMaterial, color) == 0);
static_assert(offsetof(GpuMaterial, type) == 16);
static_assert(sizeof(GpuMaterial) == 32);

static_assert(offsetof(GpuLight, position) == 0);
static_assert(offsetof(GpuLight, intensity) == 16);
static_assert(sizeof(GpuLight) == 32);

static_assert(offsetof(GpuBvhNode, child0Lower) == 0);
static_assert(offsetof(GpuBvhNode, child0Upper) == 16);
static_assert(offsetof(GpuBvhNode, child1Lower) == 32);
static_assert(offsetof(GpuBvhNode, child1Upper) == 48);
static_assert(sizeof(GpuBvhNode) == 64);

static_assert(offsetof(GpuTriangle, v0) == 0);
static_assert(offsetof(GpuTriangle, v1) == 16);
static_assert(offsetof(GpuTriangle, v2) == 32);
static_assert(sizeof(GpuTriangle) == 48);

static_assert(offsetof(GpuInstance, worldToObject) == 0);
static_assert(offsetof(GpuInstance, normalToWorld) == 64);
static_assert(offsetof(GpuInstance, blasRoot) == 128);
static_assert(offsetof(GpuInstance, object) == 132);
static_assert(offsetof(GpuInstance, material) == 136);
static_assert(offsetof(GpuInstance, identity) == 140);
static_assert(sizeof(GpuInstance) == 144);

static_assert(offsetof(GpuPixel, color) == 0);
static_assert(offsetof(GpuPixel, escape) == 16);
static_assert(offsetof(GpuPixel, fate) == 32);
static_assert(offsetof(GpuPixel, id) == 36);
static_assert(offsetof(GpuPixel, steps) == 40);
static_assert(offsetof(GpuPixel, queries) == 44);
static_assert(offsetof(GpuPixel, hit) == 48);
static_assert(offsetof(GpuPixel, cycles) == 64);
static_assert(sizeof(GpuPixel) == 80);

static_assert(sizeof(GpuPush) == 24);

}  // namespace bendray::gpu
