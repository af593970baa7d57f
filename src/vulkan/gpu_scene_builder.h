// The GPU scene builder: a scene, its spacetime and its camera packed into the buffers the
// kernels read (kernels/shared/gpu_scene.h), in host memory alone, so that the packing can
// be checked without a device. VulkanRenderer uploads what it builds, dispatches and reads
// back.
#pragma once

#include "geodesic/camera.h"
#include "render/render_setup.h"
#include "scene/scene.h"
#include "spacetime/spacetime.h"

#include <shared/gpu_scene.h>

#include <cstdint>
#include <vector>

namespace bendray {

// The tightest dopri5 tolerance the kernels follow in each precision (docs/vulkan.md).
double gpuToleranceFloor(VulkanPrecision precision);

// Everything the kernels read of one scene, one member per buffer.
struct GpuScene {
  // The frame's parameters; nodeChunkShift and triangleChunkShift are left 0 for the
  // device's buffer limits (gpuChunkShift, set by VulkanRenderer).
  gpu::GpuParams params{};
  std::vector<gpu::GpuMass> masses;           // spacetime.masses, then the gravitating spheres
  std::vector<gpu::GpuPrimitive> primitives;  // the analytic objects in scene order
  std::vector<gpu::GpuMaterial> materials;    // one default material where the scene has none
  std::vector<gpu::GpuLight> lights;
  std::vector<gpu::GpuBvhNode> nodes;  // each mesh's BVH in turn, then the top level over instances
  std::vector<gpu::GpuTriangle> triangles;  // every vertex record, then the normal records
  std::vector<gpu::GpuInstance> instances;  // in the top-level BVH's leaf order
  std::vector<gpu::vec4> sky;  // the star field of a `stars` background, else one texel
  std::vector<gpu::vec4>
      skyImage;  // an `image` background's texels (skyWidth x skyHeight), else one
  std::vector<double> influenceRadii;  // one per mass (src/vulkan/influence.h)
};

// Packs `scene` (its auto choices applied) for the kernels, with the spacetime model the
// renderer resolved, its spacetime and its camera. Throws InputError for an object or a
// background the kernels cannot take (file, line and key), RuntimeError for a sky image
// that is not equirectangular or cannot be read.
GpuScene buildGpuScene(const Scene& scene, ModelKind model, const Spacetime& spacetime,
                       const Camera& camera);
// The same for the set-up both renderers start from (makeRenderSetup).
GpuScene buildGpuScene(const RenderSetup& setup);

// The render kernel's specialization constants for these parameters, BR_SPEC_* in order
// (kernels/scene_constants.glsl): the members that stay fixed for a renderer's life.
std::vector<std::int32_t> kernelSpecialization(const gpu::GpuParams& params);

// x = hi + lo (gpu_scene.h's hi/lo float pairs), as the builder splits every double it
// uploads; the renderer's setView splits a new camera with it. Compiled in
// gpu_scene_builder.cpp only (CMakeLists.txt: GCC's SLP vectorizer folds lo to 0).
void splitHiLo(double x, float& hi, float& lo);
void splitHiLo(const glm::dvec3& v, glm::vec3& hi, glm::vec3& lo);
void splitHiLo(const glm::dvec4& v, glm::vec4& hi, glm::vec4& lo);

}  // namespace bendray
