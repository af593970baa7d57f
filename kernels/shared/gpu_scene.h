// Buffer structs the Vulkan renderer shares with its kernels (nvpro-samples
// `host_device.h` style: one declaration, read by both C++ and GLSL, so they cannot
// drift). std430 layout, members only scalars, vec4 and mat4; the C++ side checks every
// size and offset with static_assert (src/vulkan/gpu_layout.cpp).
//
// Precision: geometry is float. The physics inputs that fp64 kernels need to full double
// precision (camera basis, mass centres, frames, spins) are stored as hi/lo float pairs,
// x = hi + lo with hi = float(x), lo = float(x - hi): 48 significant bits, a relative
// error below 4e-15, with no double type in any struct (the fp32 kernel needs no
// shaderFloat64).
#ifndef BENDRAY_SHARED_GPU_SCENE_H
#define BENDRAY_SHARED_GPU_SCENE_H

#ifdef __cplusplus
#include <glm/glm.hpp>
namespace bendray::gpu {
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
// The BVH nodes and the triangles are split into up to BR_CHUNKS buffers of a power-of-two
// element count each, so that no buffer binds more than the device's maxStorageBufferRange
// (128 MiB on lavapipe): chunk c of the nodes is binding BR_BINDING_NODES for c = 0 and
// BR_BINDING_NODES_1 + c - 1 after; element k lives in chunk k >> GpuParams::nodeChunkShift
// at k & ((1 << shift) - 1). Likewise for the triangles.
#define BR_CHUNKS 4
#define BR_BINDING_NODES_1 11
#define BR_BINDING_TRIANGLES_1 (BR_BINDING_NODES_1 + BR_CHUNKS - 1)
#define BR_BINDING_COUNT (BR_BINDING_TRIANGLES_1 + BR_CHUNKS - 1)
// The equirectangular sky of an `image` background: a sampled image (combined image
// sampler), not a storage buffer; a 1 x 1 texel for the other backgrounds.
#define BR_BINDING_SKY_IMAGE (BR_BINDING_COUNT + 1)

// Spacetime models (GpuParams::model).
#define BR_MODEL_FLAT 0
#define BR_MODEL_NEWTONIAN 1
#define BR_MODEL_KERR_SCHILD 2

// Marching modes (GpuParams::mode).
#define BR_MODE_ADAPTIVE 0
#define BR_MODE_UNIFORM 1

// Backgrounds (GpuParams::backgroundKind); stars: the CPU star field, uploaded (render.comp starField).
#define BR_BACKGROUND_COLOR 0
#define BR_BACKGROUND_CHECKER 1
#define BR_BACKGROUND_STARS 2
#define BR_BACKGROUND_IMAGE 3

// Analytic primitives (GpuPrimitive::kind).
#define BR_PRIM_SPHERE 0
#define BR_PRIM_PLANE 1
#define BR_PRIM_THIN_DISK 2
#define BR_PRIM_SDF_DISK 3

// Materials (GpuMaterial::type), as MaterialKind.
#define BR_MAT_DIFFUSE 0
#define BR_MAT_MIRROR 1
#define BR_MAT_EMISSIVE 2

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
  vec4 cameraHi;         // (t, x, y, z)
  vec4 cameraLo;
  vec4 image;            // width, height, tan(fov/2), aspect
  vec4 background0;      // colour (checker: first colour) times intensity; w: checker size (degrees)
  vec4 background1;      // checker: second colour times intensity; w: intensity (image)
  mat4 worldToSky;       // image background: world direction to map direction
  vec4 world;            // bounding sphere of regions and finite geometry (uniform mode): centre, radius
  vec4 limits;           // step factor, uniform step length, constraint limit, max path (unused)
  vec4 footprint;        // background footprint (radians), pixel angle, plane extent, sdf tolerance
  vec4 control;          // dopri5 tolerance (0: fixed rk4 steps), segment tolerance, unused, unused
  vec4 geometryLower;    // box of the finite geometry; w: 1 when the scene has geometry
  vec4 geometryUpper;    // w: 1 when some geometry is unbounded (a plane)
  int model;             // BR_MODEL_*
  int mode;              // BR_MODE_*
  int massCount;
  int primitiveCount;
  int materialCount;
  int lightCount;
  int instanceCount;
  int tlasRoot;          // child reference of the top-level BVH root (GpuBvhNode); instanceCount 0: no meshes
  int maxSteps;
  int maxBounces;
  int samples;
  int backgroundKind;
  int skyWidth;
  int skyHeight;
  int seedLo;            // render.seed, low and high 32 bits
  int seedHi;
  int nodeChunkShift;    // log2 of the nodes per chunk buffer (BR_CHUNKS)
  int triangleChunkShift;
  int loopProbe;         // 2: the trip count of the kernel's loop-cap probe (render.comp)
  int chunkPad1;
};

// One mass (spacetime.masses, then gravitating spheres), as MassTerm.
struct GpuMass {
  vec4 centerHi;     // centre xyz, w: mass
  vec4 centerLo;     // centre xyz lo, w: mass lo
  vec4 spin;         // a = spin * mass (hi, lo), capture radius (hi, lo; 0: none)
  mat4 frameHi;      // columns e1, e2, e3 (e3 = spin axis), unused
  mat4 frameLo;
  vec4 radii;        // capture radius (float), body radius (0: a hole), influence radius, horizon r+
  int object;        // gravitating sphere: index into Scene::objects, else -1
  int pad0;
  int pad1;
  int pad2;
};

// A sphere, a plane, or a disk in a mass's equatorial plane (embree_scene.cpp semantics).
struct GpuPrimitive {
  vec4 centerRadius;   // sphere centre / plane point / disk centre; w: sphere radius or disk outer radius
  vec4 axisInner;      // plane normal / disk axis (frame e3); w: disk inner radius
  vec4 e1Thickness;    // frame e1; w: sdf disk half thickness
  vec4 e2;             // frame e2
  int kind;            // BR_PRIM_*
  int object;          // index into Scene::objects
  int material;
  int pad0;
};

struct GpuMaterial {
  vec4 color;          // rgb; w: emission factor
  int type;            // BR_MAT_*
  int pad0;
  int pad1;
  int pad2;
};

struct GpuLight {
  vec4 position;
  vec4 intensity;
};

// A BVH node (top level over instances or bottom level over one mesh's triangles), 64
// bytes: the boxes of both children (Aila & Laine 2009, "Understanding the efficiency of
// ray traversal on GPUs"), so one fetch decides which to visit and in which order. A
// child reference is stored as the bits of child0Lower.w / child1Lower.w: an inner
// node's absolute index (>= 0), or a leaf of count (1..4) items from `first` (instances
// for the top level, triangles otherwise) as -(first * 4 + count - 1) - 1. Leaves have no
// node of their own; a tree of one leaf is just that reference (GpuParams::tlasRoot,
// GpuInstance::blasRoot).
struct GpuBvhNode {
  vec4 child0Lower;
  vec4 child0Upper;
  vec4 child1Lower;
  vec4 child1Upper;
};

// A triangle record, 48 bytes: either a triangle's vertices, in the mesh's space (world
// for plain meshes, object space for instanced ones), with the bits of v0.w the index of
// its normal record (-1 without per-vertex normals); or a normal record, that triangle's
// three unit vertex normals in v0..v2.xyz. The kernel reads normals only at a hit, so the
// vertex records, which traversal reads, come first and alone.
struct GpuTriangle {
  vec4 v0;
  vec4 v1;
  vec4 v2;
};

// One placement of a mesh. Plain meshes are one instance with identity matrices (their
// vertices are already in world space).
struct GpuInstance {
  mat4 worldToObject;
  mat4 normalToWorld;  // inverse transpose of the linear part (3x3 in the upper left)
  int blasRoot;        // node index of the mesh's BVH root
  int object;
  int material;
  int identity;        // 1: no transform
};

// Added to GpuPixel::fate where the device ended the invocation's loops early (lavapipe's
// cap on the loop iterations of a shader invocation; render.comp, docs/vulkan.md).
#define BR_FATE_LOOP_CAP 16

// One pixel's result (film AOVs of sample 0; colour averaged over samples).
struct GpuPixel {
  vec4 color;          // rgb, alpha
  vec4 escape;         // escape direction xyz; w: max |H| / p_t^2
  float fate;          // Fate, plus BR_FATE_LOOP_CAP where the loop-cap probe ran short
  float id;
  float steps;
  float queries;
  vec4 hit;            // xyz: world coordinates of the first hit (fate 2), else 0;
                       // w: the primary steps (all samples) that start inside an influence region
  vec4 cycles;         // xyz, timed kernel (BR_CLOCK): subgroup clock cycles of the pixel's
                       // invocations (one per dispatch of its samples), of their scene
                       // queries and of their integration steps; else 0. w: the primary
                       // rays' rejected step attempts (all samples)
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
};

#ifdef __cplusplus
}  // namespace bendray::gpu
#endif

#endif  // BENDRAY_SHARED_GPU_SCENE_H
