// Buffer structs the Vulkan renderer shares with its kernels (nvpro-samples
// `host_device.h` style: one declaration, read by both C++ and GLSL, so they cannot
// drift). std430 layout, members only scalars, vec4, mat4 and a vec3 at a 16-byte offset
// followed by a 4-byte scalar (std430 puts the scalar in the vec3's last 4 bytes, as C++
// does); every meaning its own member. The C++ side checks every size and offset with
// static_assert (src/vulkan/gpu_layout.cpp).
//
// Precision: geometry is float. The physics inputs that fp64 kernels need to full double
// precision (camera basis, mass centres, frames, spins) are stored as hi/lo float pairs,
// x = hi + lo with hi = float(x), lo = float(x - hi): 48 significant bits, a relative
// error below 4e-15, with no double type in any struct (the fp32 kernel needs no
// shaderFloat64).
#ifndef BENDRAY_SHARED_GPU_SCENE_H
#define BENDRAY_SHARED_GPU_SCENE_H

#include "compat.h"
#include "fate.h"

#ifdef __cplusplus
#include <glm/glm.hpp>

#include <cstdint>
namespace bendray::gpu {
using uint = std::uint32_t;
using vec3 = glm::vec3;
using vec4 = glm::vec4;
using mat4 = glm::mat4;
#endif

// Descriptor bindings of set 0 (render kernel; the probe kernel uses the first two).
#define BR_BINDING_PARAMS 0
#define BR_BINDING_MASSES 1
#define BR_BINDING_PRIMITIVES 2
#define BR_BINDING_MATERIALS 3
#define BR_BINDING_LIGHTS 4
#define BR_BINDING_NODES 5
#define BR_BINDING_TRIANGLES 6
#define BR_BINDING_INSTANCES 7
#define BR_BINDING_SKY 8  // the star field of a `stars` background
#define BR_BINDING_PIXELS 9
#define BR_BINDING_PROBE 10
// The BVH nodes, the triangles and the pixel records are split into up to BR_CHUNKS
// buffers of a power-of-two element count each, so that no buffer binds more than the
// device's maxStorageBufferRange (128 MiB on lavapipe, where a 1920 x 1080 frame's records
// are 199 MB): chunk c of the nodes is binding BR_BINDING_NODES for c = 0 and
// BR_BINDING_NODES_1 + c - 1 after; element k lives in chunk k >> GpuParams::nodeChunkShift
// at k & ((1 << shift) - 1). Likewise for the triangles (GpuParams::triangleChunkShift) and
// the pixels (GpuPush::pixelChunkShift, which may change with the view).
#define BR_CHUNKS 4
#define BR_BINDING_NODES_1 11
#define BR_BINDING_TRIANGLES_1 (BR_BINDING_NODES_1 + BR_CHUNKS - 1)
#define BR_BINDING_PIXELS_1 (BR_BINDING_TRIANGLES_1 + BR_CHUNKS - 1)
#define BR_BINDING_LAST_CHUNK (BR_BINDING_PIXELS_1 + BR_CHUNKS - 2)
// The equirectangular sky of an `image` background: a sampled image (combined image
// sampler), not a storage buffer; a 1 x 1 texel for the other backgrounds.
#define BR_BINDING_SKY_IMAGE (BR_BINDING_LAST_CHUNK + 1)
// The ray-state buffers (render.comp, render/ray_state.glsl): a suspended ray's state, one
// column per field (structure of arrays: field f of the ray in slot k at
// f * GpuPush::rayCapacity + k), BR_RAY_REALS fields of the kernel's real (float in the
// fp32 kernel, double in fp64) and BR_RAY_WORDS 32-bit fields (ints, floats, flags); and
// the live lists (GpuLiveHeader, then two lists of rayCapacity slots each).
#define BR_BINDING_RAY_REALS (BR_BINDING_SKY_IMAGE + 1)
#define BR_BINDING_RAY_WORDS (BR_BINDING_SKY_IMAGE + 2)
#define BR_BINDING_LIVE (BR_BINDING_SKY_IMAGE + 3)
#define BR_RAY_REALS 42
#define BR_RAY_WORDS 32

// Spacetime models (GpuParams::model).
#define BR_MODEL_FLAT 0
#define BR_MODEL_NEWTONIAN 1
#define BR_MODEL_KERR_SCHILD 2

// Marching modes (GpuParams::mode).
#define BR_MODE_ADAPTIVE 0
#define BR_MODE_UNIFORM 1

// Backgrounds (GpuParams::backgroundKind); stars: the CPU star field, uploaded (render.comp
// starField).
#define BR_BACKGROUND_COLOR 0
#define BR_BACKGROUND_CHECKER 1
#define BR_BACKGROUND_STARS 2
#define BR_BACKGROUND_IMAGE 3

// Specialization constants of the render kernel (kernels/scene_constants.glsl): the
// GpuParams members that stay fixed for a renderer's life, fixed again when the host builds
// the pipeline so that the driver's compiler drops the branches of the other models, modes
// and backgrounds and knows the mass loops' trip count (docs/vulkan.md, "Specialization").
#define BR_SPEC_MODEL 0       // GpuParams::model
#define BR_SPEC_MODE 1        // GpuParams::mode
#define BR_SPEC_ADAPTIVE 2    // 1: dopri5 inside regions (tolerance > 0, adaptive mode)
#define BR_SPEC_MASS_COUNT 3  // GpuParams::massCount
#define BR_SPEC_BACKGROUND 4  // GpuParams::backgroundKind
#define BR_SPEC_COUNT 5

// Analytic primitives (GpuPrimitive::kind).
#define BR_PRIM_SPHERE 0
#define BR_PRIM_PLANE 1
#define BR_PRIM_THIN_DISK 2
#define BR_PRIM_SDF_DISK 3

// Materials (GpuMaterial::type), as MaterialKind.
#define BR_MAT_DIFFUSE 0
#define BR_MAT_MIRROR 1
#define BR_MAT_EMISSIVE 2
#define BR_MAT_PAGE_THORNE 3
#define BR_MAT_BLACKBODY 4

#define BR_MAX_MASSES 8
#define BR_BVH_STACK 64
#define BR_LOCAL_SIZE 8

// Everything about the frame that is not an array.
struct GpuParams {
  // Camera basis at the observer, hi and lo parts. Covariant columns: P0 = g(-u),
  // Pr = g(e_right), Pu = g(e_up), Pf = g(e_forward), so the traced momentum of local
  // direction n is p = P0 + n.x Pr + n.y Pu + n.z Pf (observer.cpp backwardRayState).
  // Contravariant columns: u, e_right, e_up, e_forward (the newtonian model uses these).
  mat4 covariantHi;
  mat4 covariantLo;
  mat4 contravariantHi;
  mat4 contravariantLo;
  vec4 cameraHi;  // (t, x, y, z)
  vec4 cameraLo;
  float width;  // render.width, render.height (pixels)
  float height;
  float tanHalfFov;      // tan(camera.fov / 2)
  float aspect;          // width / height
  vec3 backgroundColor;  // colour (checker: the first colour) times intensity
  float checkerSize;     // checker: square size (degrees)
  vec3 checkerColor2;    // checker: the second colour times intensity
  float skyIntensity;    // stars and image: background.intensity
  mat4 worldToSky;       // image background: world direction to map direction
  vec3 worldCenter;      // bounding sphere of regions and finite geometry (uniform mode)
  float worldRadius;
  vec3 geometryLower;  // box of the finite geometry (0 without)
  int hasGeometry;     // 1: the scene has geometry (finite or a plane)
  vec3 geometryUpper;
  int unboundedGeometry;   // 1: some geometry is unbounded (a plane)
  float step;              // integrator.step: the fixed step's factor on stepScale
  float uniformStep;       // uniform mode's step length
  float constraintLimit;   // numerical failure beyond |H| / max(p_t^2, |p|^2) of this
  float tolerance;         // dopri5 tolerance inside regions (0: fixed rk4 steps)
  float segmentTolerance;  // chord-to-curve distance allowed near geometry (0: none)
  float skyFootprint;      // the background's footprint: half the pixel angle (radians)
  float planeExtent;       // half extent of a plane (EmbreeScene::kPlaneExtent)
  float sdfTolerance;      // sdf disk sphere-tracing tolerance, relative to its radius
  int model;               // BR_MODEL_*
  int mode;                // BR_MODE_*
  int massCount;
  int primitiveCount;
  int materialCount;
  int lightCount;
  int instanceCount;
  int tlasRoot;  // child reference of the top-level BVH root (GpuBvhNode); instanceCount 0: no
                 // meshes
  int maxSteps;
  int maxBounces;
  int samples;
  int backgroundKind;  // BR_BACKGROUND_*
  int skyWidth;        // image: texels; stars: cells per cube face edge
  int skyHeight;       // image: texels; stars: the star count
  int seedLo;          // render.seed, low and high 32 bits
  int seedHi;
  int nodeChunkShift;  // log2 of the nodes per chunk buffer (BR_CHUNKS)
  int triangleChunkShift;
  int loopProbe;         // 2: the trip count of the kernel's loop-cap probe (render/profiling.glsl)
  int skyDoppler;        // background.doppler as kSkyDoppler* (cie.h)
  vec3 skyRestColor;     // doppler = blackbody: blackbodyColor(skyTemperature, skyTemperature)
  float skyTemperature;  // doppler = blackbody: the sky's temperature (kelvin)
};

// One mass (spacetime.masses, then gravitating spheres), as MassTerm.
struct GpuMass {
  vec3 centerHi;  // centre
  float massHi;   // M
  vec3 centerLo;
  float massLo;
  float spinHi;  // a = spin * M
  float spinLo;
  float captureHi;  // capture radius (0: none)
  float captureLo;
  mat4 frameHi;  // columns e1, e2, e3 (e3 = spin axis), unused
  mat4 frameLo;
  float bodyRadius;       // a gravitating sphere's radius (0: a hole)
  float influenceRadius;  // the influence region's radius (src/vulkan/influence.h)
  float horizonRadius;    // r+ (newtonian: 2 |M|; 0 without a capture radius)
  int object;             // gravitating sphere: index into Scene::objects, else -1
};

// A sphere, a plane, or a disk in a mass's equatorial plane (embree_scene.cpp semantics).
struct GpuPrimitive {
  vec3 center;          // sphere centre / plane point / disk centre
  float radius;         // sphere radius / disk outer radius
  vec3 axis;            // plane normal / disk axis (frame e3)
  float innerRadius;    // disk inner radius
  vec3 e1;              // frame e1
  float halfThickness;  // sdf disk half thickness
  vec3 e2;              // frame e2
  int kind;             // BR_PRIM_*
  int object;           // index into Scene::objects
  int material;
  // Disk matter (emission.h): the mass it orbits (-1: a static emitter, without a
  // metric), the orbit's sense (+1 prograde, -1 retrograde), the Boyer-Lindquist radius of
  // the zero-torque inner edge, the peak Page-Thorne flux over the disk, the mass M and
  // the signed spin orbit * a / M of the flux.
  int diskMass;
  float orbit;
  float diskInner;
  float fluxPeak;
  float diskM;
  float diskSpin;
};

struct GpuMaterial {
  vec3 color;             // rgb
  float emission;         // emission factor (emissive, page_thorne, blackbody)
  int type;               // BR_MAT_*
  float temperature;      // blackbody sphere or mesh: kelvin
  float peakTemperature;  // blackbody disk: the maximum of T(r), kelvin
  int pad0;
};

struct GpuLight {
  vec3 position;
  float pad0;
  vec3 intensity;
  float pad1;
};

// A BVH node (top level over instances or bottom level over one mesh's triangles), 64
// bytes: the boxes of both children (Aila & Laine 2009, "Understanding the efficiency of
// ray traversal on GPUs"), so one fetch decides which to visit and in which order, and
// their references: an inner node's absolute index (>= 0), or a leaf of count (1..4)
// items from `first` (instances for the top level, triangles otherwise) as
// -(first * 4 + count - 1) - 1. Leaves have no node of their own; a tree of one leaf is
// just that reference (GpuParams::tlasRoot, GpuInstance::blasRoot).
struct GpuBvhNode {
  vec3 child0Lower;
  int child0;
  vec3 child0Upper;
  int pad0;
  vec3 child1Lower;
  int child1;
  vec3 child1Upper;
  int pad1;
};

// A triangle record, 48 bytes: either a triangle's vertices, in the mesh's space (world
// for plain meshes, object space for instanced ones), with the index of its normal record
// (-1 without per-vertex normals); or a normal record, that triangle's three unit vertex
// normals in v0..v2. The kernel reads normals only at a hit, so the vertex records, which
// traversal reads, come first and alone.
struct GpuTriangle {
  vec3 v0;
  int normalRecord;  // vertex record: its normal record's index, or -1; unused in a normal record
  vec3 v1;
  int pad0;
  vec3 v2;
  int pad1;
};

// One placement of a mesh. Plain meshes are one instance with identity matrices (their
// vertices are already in world space).
struct GpuInstance {
  mat4 worldToObject;
  mat4 normalToWorld;  // inverse transpose of the linear part (3x3 in the upper left)
  int blasRoot;        // node index of the mesh's BVH root
  int object;
  int material;
  int identity;  // 1: no transform
};

// One pixel's result (film AOVs of sample 0; colour averaged over samples).
struct GpuPixel {
  vec3 color;  // rgb, averaged over the samples
  float alpha;
  vec3 escape;       // escape direction (escaped), else 0
  float constraint;  // max |H| / p_t^2 along the ray
  float fate;        // BR_FATE_* (fate.h), plus BR_FATE_LOOP_CAP where the loop-cap probe ran short
  float id;          // the object hit, -1 for none
  float steps;       // the primary steps (all samples)
  float queries;     // the scene queries (all rays of all samples)
  vec3 hit;          // world coordinates of the first hit (fate hit), else 0
  float stepsInside;  // the primary steps (all samples) that start inside an influence region
  // Timed kernel (BR_CLOCK): subgroup clock cycles of the pixel's invocations (one per
  // dispatch of its samples), of their scene queries and of their integration steps;
  // else 0.
  float cycles;
  float queryCycles;
  float stepCycles;
  float rejected;    // the primary rays' rejected step attempts (all samples)
  float redshift;    // g = nu_obs / nu_em at what sample 0 met (0: captured)
  float diskRadius;  // the Boyer-Lindquist radius of the disk point it met, else 0
  float pad0;
  float pad1;
};

// Push constants: the tile of this dispatch.
struct GpuPush {
  int tileX;
  int tileY;
  int tileWidth;
  int tileHeight;
  // The samples [sampleBegin, sampleEnd) of this dispatch. A dispatch that does not start
  // at sample 0 adds to the pixels the dispatches before it wrote (render.comp).
  int sampleBegin;
  int sampleEnd;
  // Resumable rays (docs/vulkan.md, "Rays that resume"): a dispatch advances each of its
  // rays by at most passBudget passes of the walk (0: no bound) and saves the state of
  // those still going in their slot of the ray-state buffers (the pixel's index in the
  // tile, row-major), their slots appended to live list 1 - liveIn. resume = 0: one
  // invocation per pixel of the tile, from its first sample; resume = 1: one per slot of
  // live list liveIn (liveCount[liveIn] of them), from its saved state.
  int passBudget;
  int resume;
  int liveIn;
  int rayCapacity;      // slots per ray-state column and per live list
  int pixelChunkShift;  // log2 of the pixel records per chunk buffer (BR_CHUNKS)
};

// The head of the live-list buffer: how many slots each of the two lists holds (the
// kernel appends with atomicAdd; the host zeroes the list a dispatch writes).
struct GpuLiveHeader {
  uint liveCount[2];
  uint reserved[2];
};

// The integrator inside the regions, the switch BR_SPEC_ADAPTIVE fixes: dopri5 where the
// scene has a tolerance (GpuParams::tolerance > 0) and marches adaptively (GpuParams::mode),
// else the fixed step (rk4 with its step, or the uniform march). The host sets the
// constant from it (kernelSpecialization); a kernel built without the constant asks it of
// its parameters (scene_constants.glsl).
BR_INLINE bool dopriInsideRegions(float tolerance, int mode) {
  return tolerance > 0.0f && mode != BR_MODE_UNIFORM;
}

#ifdef __cplusplus
}  // namespace bendray::gpu
#endif

#endif  // BENDRAY_SHARED_GPU_SCENE_H
