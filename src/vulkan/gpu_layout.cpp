// std430 layout checks of the structs shared with the kernels (kernels/shared/gpu_scene.h):
// every size and offset as GLSL's std430 rules place them (vec3, vec4 and mat4 aligned to
// 16, scalars to 4, struct sizes rounded up to their largest member alignment); and the
// fate numbers of kernels/shared/fate.h against the Fate the host makes of them.
#include "image/film.h"

#include <shared/fate.h>
#include <shared/gpu_scene.h>

#include <cstddef>

namespace bendray::gpu {

static_assert(static_cast<int>(Fate::Escaped) == BR_FATE_ESCAPED);
static_assert(static_cast<int>(Fate::Captured) == BR_FATE_CAPTURED);
static_assert(static_cast<int>(Fate::Hit) == BR_FATE_HIT);
static_assert(static_cast<int>(Fate::BudgetExhausted) == BR_FATE_BUDGET_EXHAUSTED);
static_assert(static_cast<int>(Fate::NumericalFailure) == BR_FATE_NUMERICAL_FAILURE);
static_assert(kFateCount == BR_FATE_COUNT);
static_assert(BR_FATE_LOOP_CAP >= BR_FATE_COUNT);  // a fate plus the flag is no fate

static_assert(sizeof(vec3) == 12 && sizeof(vec4) == 16 && sizeof(mat4) == 64);

static_assert(offsetof(GpuParams, covariantHi) == 0);
static_assert(offsetof(GpuParams, covariantLo) == 64);
static_assert(offsetof(GpuParams, contravariantHi) == 128);
static_assert(offsetof(GpuParams, contravariantLo) == 192);
static_assert(offsetof(GpuParams, cameraHi) == 256);
static_assert(offsetof(GpuParams, cameraLo) == 272);
static_assert(offsetof(GpuParams, width) == 288);
static_assert(offsetof(GpuParams, height) == 292);
static_assert(offsetof(GpuParams, tanHalfFov) == 296);
static_assert(offsetof(GpuParams, aspect) == 300);
static_assert(offsetof(GpuParams, backgroundColor) == 304);
static_assert(offsetof(GpuParams, checkerSize) == 316);
static_assert(offsetof(GpuParams, checkerColor2) == 320);
static_assert(offsetof(GpuParams, skyIntensity) == 332);
static_assert(offsetof(GpuParams, worldToSky) == 336);
static_assert(offsetof(GpuParams, worldCenter) == 400);
static_assert(offsetof(GpuParams, worldRadius) == 412);
static_assert(offsetof(GpuParams, geometryLower) == 416);
static_assert(offsetof(GpuParams, hasGeometry) == 428);
static_assert(offsetof(GpuParams, geometryUpper) == 432);
static_assert(offsetof(GpuParams, unboundedGeometry) == 444);
static_assert(offsetof(GpuParams, step) == 448);
static_assert(offsetof(GpuParams, uniformStep) == 452);
static_assert(offsetof(GpuParams, constraintLimit) == 456);
static_assert(offsetof(GpuParams, tolerance) == 460);
static_assert(offsetof(GpuParams, segmentTolerance) == 464);
static_assert(offsetof(GpuParams, skyFootprint) == 468);
static_assert(offsetof(GpuParams, planeExtent) == 472);
static_assert(offsetof(GpuParams, sdfTolerance) == 476);
static_assert(offsetof(GpuParams, model) == 480);
static_assert(offsetof(GpuParams, mode) == 484);
static_assert(offsetof(GpuParams, massCount) == 488);
static_assert(offsetof(GpuParams, primitiveCount) == 492);
static_assert(offsetof(GpuParams, materialCount) == 496);
static_assert(offsetof(GpuParams, lightCount) == 500);
static_assert(offsetof(GpuParams, instanceCount) == 504);
static_assert(offsetof(GpuParams, tlasRoot) == 508);
static_assert(offsetof(GpuParams, maxSteps) == 512);
static_assert(offsetof(GpuParams, maxBounces) == 516);
static_assert(offsetof(GpuParams, samples) == 520);
static_assert(offsetof(GpuParams, backgroundKind) == 524);
static_assert(offsetof(GpuParams, skyWidth) == 528);
static_assert(offsetof(GpuParams, skyHeight) == 532);
static_assert(offsetof(GpuParams, seedLo) == 536);
static_assert(offsetof(GpuParams, seedHi) == 540);
static_assert(offsetof(GpuParams, nodeChunkShift) == 544);
static_assert(offsetof(GpuParams, triangleChunkShift) == 548);
static_assert(offsetof(GpuParams, loopProbe) == 552);
static_assert(offsetof(GpuParams, skyDoppler) == 556);
static_assert(offsetof(GpuParams, skyRestColor) == 560);
static_assert(offsetof(GpuParams, skyTemperature) == 572);
static_assert(sizeof(GpuParams) == 576);

static_assert(offsetof(GpuMass, centerHi) == 0);
static_assert(offsetof(GpuMass, massHi) == 12);
static_assert(offsetof(GpuMass, centerLo) == 16);
static_assert(offsetof(GpuMass, massLo) == 28);
static_assert(offsetof(GpuMass, spinHi) == 32);
static_assert(offsetof(GpuMass, spinLo) == 36);
static_assert(offsetof(GpuMass, captureHi) == 40);
static_assert(offsetof(GpuMass, captureLo) == 44);
static_assert(offsetof(GpuMass, frameHi) == 48);
static_assert(offsetof(GpuMass, frameLo) == 112);
static_assert(offsetof(GpuMass, bodyRadius) == 176);
static_assert(offsetof(GpuMass, influenceRadius) == 180);
static_assert(offsetof(GpuMass, horizonRadius) == 184);
static_assert(offsetof(GpuMass, object) == 188);
static_assert(sizeof(GpuMass) == 192);

static_assert(offsetof(GpuPrimitive, center) == 0);
static_assert(offsetof(GpuPrimitive, radius) == 12);
static_assert(offsetof(GpuPrimitive, axis) == 16);
static_assert(offsetof(GpuPrimitive, innerRadius) == 28);
static_assert(offsetof(GpuPrimitive, e1) == 32);
static_assert(offsetof(GpuPrimitive, halfThickness) == 44);
static_assert(offsetof(GpuPrimitive, e2) == 48);
static_assert(offsetof(GpuPrimitive, kind) == 60);
static_assert(offsetof(GpuPrimitive, object) == 64);
static_assert(offsetof(GpuPrimitive, material) == 68);
static_assert(offsetof(GpuPrimitive, diskMass) == 72);
static_assert(offsetof(GpuPrimitive, orbit) == 76);
static_assert(offsetof(GpuPrimitive, diskInner) == 80);
static_assert(offsetof(GpuPrimitive, fluxPeak) == 84);
static_assert(offsetof(GpuPrimitive, diskM) == 88);
static_assert(offsetof(GpuPrimitive, diskSpin) == 92);
static_assert(sizeof(GpuPrimitive) == 96);

static_assert(offsetof(GpuMaterial, color) == 0);
static_assert(offsetof(GpuMaterial, emission) == 12);
static_assert(offsetof(GpuMaterial, type) == 16);
static_assert(offsetof(GpuMaterial, temperature) == 20);
static_assert(offsetof(GpuMaterial, peakTemperature) == 24);
static_assert(offsetof(GpuMaterial, pad0) == 28);
static_assert(sizeof(GpuMaterial) == 32);

static_assert(offsetof(GpuLight, position) == 0);
static_assert(offsetof(GpuLight, pad0) == 12);
static_assert(offsetof(GpuLight, intensity) == 16);
static_assert(offsetof(GpuLight, pad1) == 28);
static_assert(sizeof(GpuLight) == 32);

static_assert(offsetof(GpuBvhNode, child0Lower) == 0);
static_assert(offsetof(GpuBvhNode, child0) == 12);
static_assert(offsetof(GpuBvhNode, child0Upper) == 16);
static_assert(offsetof(GpuBvhNode, pad0) == 28);
static_assert(offsetof(GpuBvhNode, child1Lower) == 32);
static_assert(offsetof(GpuBvhNode, child1) == 44);
static_assert(offsetof(GpuBvhNode, child1Upper) == 48);
static_assert(offsetof(GpuBvhNode, pad1) == 60);
static_assert(sizeof(GpuBvhNode) == 64);

static_assert(offsetof(GpuTriangle, v0) == 0);
static_assert(offsetof(GpuTriangle, normalRecord) == 12);
static_assert(offsetof(GpuTriangle, v1) == 16);
static_assert(offsetof(GpuTriangle, pad0) == 28);
static_assert(offsetof(GpuTriangle, v2) == 32);
static_assert(offsetof(GpuTriangle, pad1) == 44);
static_assert(sizeof(GpuTriangle) == 48);

static_assert(offsetof(GpuInstance, worldToObject) == 0);
static_assert(offsetof(GpuInstance, normalToWorld) == 64);
static_assert(offsetof(GpuInstance, blasRoot) == 128);
static_assert(offsetof(GpuInstance, object) == 132);
static_assert(offsetof(GpuInstance, material) == 136);
static_assert(offsetof(GpuInstance, identity) == 140);
static_assert(sizeof(GpuInstance) == 144);

static_assert(offsetof(GpuPixel, color) == 0);
static_assert(offsetof(GpuPixel, alpha) == 12);
static_assert(offsetof(GpuPixel, escape) == 16);
static_assert(offsetof(GpuPixel, constraint) == 28);
static_assert(offsetof(GpuPixel, fate) == 32);
static_assert(offsetof(GpuPixel, id) == 36);
static_assert(offsetof(GpuPixel, steps) == 40);
static_assert(offsetof(GpuPixel, queries) == 44);
static_assert(offsetof(GpuPixel, hit) == 48);
static_assert(offsetof(GpuPixel, stepsInside) == 60);
static_assert(offsetof(GpuPixel, cycles) == 64);
static_assert(offsetof(GpuPixel, queryCycles) == 68);
static_assert(offsetof(GpuPixel, stepCycles) == 72);
static_assert(offsetof(GpuPixel, rejected) == 76);
static_assert(offsetof(GpuPixel, redshift) == 80);
static_assert(offsetof(GpuPixel, diskRadius) == 84);
static_assert(sizeof(GpuPixel) == 96);

static_assert(sizeof(GpuPush) == 44);
static_assert(offsetof(GpuPush, pixelChunkShift) == 40);
static_assert(offsetof(GpuPush, passBudget) == 24);
static_assert(offsetof(GpuPush, rayCapacity) == 36);
static_assert(sizeof(GpuLiveHeader) == 16);

}  // namespace bendray::gpu
