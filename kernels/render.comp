#version 460
// The adaptive Vulkan renderer's kernel: one invocation per pixel of the dispatched tile.
// Compiled twice (docs/vulkan.md): with BR_FP32 defined the physics runs in float, without
// it in double (shaderFloat64).
//
// A ray outside every mass's influence region is a straight line: one scene query up to
// the next region's boundary (or to infinity), its direction turned there by the
// first-order bending accumulated on the way (straight_tail.h). Inside a region it is
// integrated with fixed-step rk4 (h = step * stepScale, as the CPU's fixed-step rule),
// every chord one scene query. Escaping rays get the first-order tail applied to their
// direction for the background lookup. Uniform mode (the seed paper's baseline) marches
// every ray with one fixed step length until it leaves the world's bounding sphere.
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
#include "shared/primitives.h"
#include "shared/straight_tail.h"

layout(local_size_x = BR_LOCAL_SIZE, local_size_y = BR_LOCAL_SIZE, local_size_z = 1) in;

layout(std430, set = 0, binding = BR_BINDING_PARAMS) readonly buffer ParamsBuffer { GpuParams params; };
layout(std430, set = 0, binding = BR_BINDING_MASSES) readonly buffer MassBuffer { GpuMass masses[]; };
layout(std430, set = 0, binding = BR_BINDING_PRIMITIVES) readonly buffer PrimitiveBuffer { GpuPrimitive primitives[]; };
layout(std430, set = 0, binding = BR_BINDING_MATERIALS) readonly buffer MaterialBuffer { GpuMaterial materials[]; };
layout(std430, set = 0, binding = BR_BINDING_LIGHTS) readonly buffer LightBuffer { GpuLight lights[]; };
// BVH nodes and triangles in BR_CHUNKS buffers each (gpu_scene.h); nodeAt / triangleAt pick one.
layout(std430, set = 0, binding = BR_BINDING_NODES) readonly buffer NodeBuffer0 { GpuBvhNode nodes0[]; };
layout(std430, set = 0, binding = BR_BINDING_NODES_1) readonly buffer NodeBuffer1 { GpuBvhNode nodes1[]; };
layout(std430, set = 0, binding = BR_BINDING_NODES_1 + 1) readonly buffer NodeBuffer2 { GpuBvhNode nodes2[]; };
layout(std430, set = 0, binding = BR_BINDING_NODES_1 + 2) readonly buffer NodeBuffer3 { GpuBvhNode nodes3[]; };
layout(std430, set = 0, binding = BR_BINDING_TRIANGLES) readonly buffer TriangleBuffer0 { GpuTriangle triangles0[]; };
layout(std430, set = 0, binding = BR_BINDING_TRIANGLES_1) readonly buffer TriangleBuffer1 { GpuTriangle triangles1[]; };
layout(std430, set = 0, binding = BR_BINDING_TRIANGLES_1 + 1) readonly buffer TriangleBuffer2 { GpuTriangle triangles2[]; };
layout(std430, set = 0, binding = BR_BINDING_TRIANGLES_1 + 2) readonly buffer TriangleBuffer3 { GpuTriangle triangles3[]; };
layout(std430, set = 0, binding = BR_BINDING_INSTANCES) readonly buffer InstanceBuffer { GpuInstance instances[]; };
layout(std430, set = 0, binding = BR_BINDING_SKY) readonly buffer SkyBuffer { vec4 sky[]; };
layout(set = 0, binding = BR_BINDING_SKY_IMAGE) uniform sampler2D skyImage;
layout(std430, set = 0, binding = BR_BINDING_PIXELS) buffer PixelBuffer { GpuPixel pixels[]; };

layout(push_constant) uniform PushConstants { GpuPush tile; };

#include "shared/gpu_geodesic.h"

const real kInf = R(1e30);
const float kPi = 3.14159265358979323846;

// Fates (film.h).
const int kEscaped = 0;
const int kCaptured = 1;
const int kHit = 2;
const int kBudget = 3;
const int kFailure = 4;

// ---------------------------------------------------------------------------------------
// Scene queries (embree_scene.cpp semantics for the analytic primitives).

struct Hit {
  real t;
  int object;
  int material;
  rvec3 normal;  // unit, world, as stored (flipped toward the ray by the shader)
};

// Roots of |o + t d - c|^2 = r^2 (Haines et al. 2019, Ray Tracing Gems ch. 7, eq. 10;
// the cancellation-free root pair of Numerical Recipes eq. 5.6.4-5).
bool sphereRoots(rvec3 o, rvec3 d, rvec3 c, real r, out real t0, out real t1) {
  t0 = R(0.0);
  t1 = R(0.0);
  const rvec3 oc = o - c;
  const real a = dot(d, d);
  const real b = dot(oc, d);
  const rvec3 chordOffset = oc - (b / a) * d;
  const real disc = a * (r * r - dot(chordOffset, chordOffset));
  if (!(disc >= R(0.0))) return false;
  const real q = -(b + (b >= R(0.0) ? sqrt(disc) : -sqrt(disc)));
  const real constant = dot(oc, oc) - r * r;
  if (q == R(0.0)) return constant == R(0.0);
  t0 = constant / q;
  t1 = q / a;
  if (t0 > t1) {
    const real tmp = t0;
    t0 = t1;
    t1 = tmp;
  }
  return true;
}

bool planeCrossing(rvec3 point, rvec3 normal, rvec3 o, rvec3 d, real tNear, real tFar, out real t) {
  const real den = dot(normal, d);
  t = R(0.0);
  if (den == R(0.0)) return false;
  t = dot(normal, point - o) / den;
  return t > tNear && t <= tFar;
}

// SDF disk (Marvil 2023 sec. 6; embree_scene.cpp sdfDisk): ball of radius `outer` and
// slab |z| <= h, minus the cylinder rho < inner, in the mass's frame.
real sdfDisk(rvec3 q, real outer, real inner, real h, out rvec3 normal) {
  const real radius = length(q);
  real best = radius - outer;
  normal = radius > R(0.0) ? q / radius : rvec3(R(0.0), R(0.0), R(1.0));
  const real slab = abs(q.z) - h;
  if (slab > best) {
    best = slab;
    normal = rvec3(R(0.0), R(0.0), q.z < R(0.0) ? R(-1.0) : R(1.0));
  }
  if (inner > R(0.0)) {
    const real rho = length(q.xy);
    const real wall = inner - rho;
    if (wall > best) {
      best = wall;
      normal = rho > R(0.0) ? -rvec3(q.x, q.y, R(0.0)) / rho : rvec3(R(1.0), R(0.0), R(0.0));
    }
  }
  return best;
}

bool intersectPrimitive(int k, rvec3 o, rvec3 d, real tNear, real tFar, out real tHit, out rvec3 normal) {
  const GpuPrimitive prim = primitives[k];
  const rvec3 center = rvec3(prim.centerRadius.xyz);
  const real radius = real(prim.centerRadius.w);
  const rvec3 axis = rvec3(prim.axisInner.xyz);
  tHit = R(0.0);
  normal = axis;
  if (prim.kind == BR_PRIM_SPHERE) {
    real t0, t1;
    if (!sphereRoots(o, d, center, radius, t0, t1)) return false;
    if (t0 > tNear && t0 <= tFar) tHit = t0;
    else if (t1 > tNear && t1 <= tFar) tHit = t1;
    else return false;
    normal = normalize(o + tHit * d - center);
    return true;
  }
  if (prim.kind == BR_PRIM_PLANE) {
    real t;
    if (!planeCrossing(center, axis, o, d, tNear, tFar, t)) return false;
    const rvec3 x = o + t * d;
    const real extent = real(params.footprint.z);
    if (abs(x.x) > extent || abs(x.y) > extent || abs(x.z) > extent) return false;
    tHit = t;
    return true;
  }
  const real inner = real(prim.axisInner.w);
  if (prim.kind == BR_PRIM_THIN_DISK) {
    real t;
    if (!planeCrossing(center, axis, o, d, tNear, tFar, t)) return false;
    rvec3 offset = o + t * d - center;
    offset -= axis * dot(axis, offset);
    const real rho = length(offset);
    if (rho < inner || rho > radius) return false;
    tHit = t;
    return true;
  }
  // SDF disk: sphere tracing on the part of the ray inside ball and slab.
  const rvec3 e1 = rvec3(prim.e1Thickness.xyz), e2 = rvec3(prim.e2.xyz);
  const real h = real(prim.e1Thickness.w);
  const rvec3 rel = o - center;
  const rvec3 lo = rvec3(dot(e1, rel), dot(e2, rel), dot(axis, rel));
  const rvec3 ld = rvec3(dot(e1, d), dot(e2, d), dot(axis, d));
  real ball0, ball1;
  if (!sphereRoots(lo, ld, rvec3(R(0.0)), radius, ball0, ball1)) return false;
  real a = max(tNear, ball0), b = min(tFar, ball1);
  if (ld.z != R(0.0)) {
    real s0 = (-h - lo.z) / ld.z, s1 = (h - lo.z) / ld.z;
    if (s0 > s1) {
      const real tmp = s0;
      s0 = s1;
      s1 = tmp;
    }
    a = max(a, s0);
    b = min(b, s1);
  } else if (abs(lo.z) > h) {
    return false;
  }
  if (a > b) return false;
  const real tolerance = real(params.footprint.w) * radius;
  const real speed = length(ld);
  rvec3 n;
  real t = a;
  real f = sdfDisk(lo + t * ld, radius, inner, h, n);
  int steps = 1;
  if (a <= tNear && abs(f) <= tolerance) {
    while (abs(f) <= tolerance) {
      t += tolerance / speed;
      if (t > b || ++steps > kSdfMaxSteps) return false;
      f = sdfDisk(lo + t * ld, radius, inner, h, n);
    }
  }
  if (f < R(0.0)) {
    while (f < -tolerance) {
      t += -f / speed;
      if (t > b || ++steps > kSdfMaxSteps) return false;
      f = sdfDisk(lo + t * ld, radius, inner, h, n);
    }
  } else {
    while (f > tolerance) {
      t += f / speed;
      if (t > b || ++steps > kSdfMaxSteps) return false;
      f = sdfDisk(lo + t * ld, radius, inner, h, n);
    }
  }
  if (!(t > tNear && t <= tFar)) return false;
  tHit = t;
  normal = normalize(e1 * n.x + e2 * n.y + axis * n.z);
  return true;
}

// Slab test of a float box against the ray on [0, tFar] (pbrt-v4's robust bound:
// tFar grown by 1 + 2 gamma(3) against float rounding); `enter` the entry distance, for
// ordered traversal.
bool hitsBoxAt(vec3 lower, vec3 upper, vec3 o, vec3 invD, float tFar, out float enter) {
  const vec3 t0 = (lower - o) * invD;
  const vec3 t1 = (upper - o) * invD;
  const vec3 tmin = min(t0, t1), tmax = max(t0, t1);
  enter = max(max(tmin.x, tmin.y), max(tmin.z, 0.0));
  const float leave = min(min(tmax.x, tmax.y), min(tmax.z, tFar)) * 1.0000004;
  return enter <= leave;
}

vec3 safeInverse(vec3 d) {
  const float big = 1e30;
  return vec3(d.x != 0.0 ? 1.0 / d.x : big, d.y != 0.0 ? 1.0 / d.y : big, d.z != 0.0 ? 1.0 / d.z : big);
}

// Moller-Trumbore (1997); barycentrics for the shading normal.
bool intersectTriangle(GpuTriangle tri, rvec3 o, rvec3 d, real tFar, out real t, out real u, out real v) {
  const rvec3 p0 = rvec3(tri.v0.xyz), e1 = rvec3(tri.v1.xyz) - p0, e2 = rvec3(tri.v2.xyz) - p0;
  const rvec3 pv = cross(d, e2);
  const real det = dot(e1, pv);
  t = R(0.0);
  u = R(0.0);
  v = R(0.0);
  if (det == R(0.0)) return false;
  const real inv = R(1.0) / det;
  const rvec3 tv = o - p0;
  u = dot(tv, pv) * inv;
  if (u < R(0.0) || u > R(1.0)) return false;
  const rvec3 qv = cross(tv, e1);
  v = dot(d, qv) * inv;
  if (v < R(0.0) || u + v > R(1.0)) return false;
  t = dot(e2, qv) * inv;
  return t > R(0.0) && t <= tFar;
}

GpuBvhNode nodeAt(int k) {
  const int c = k >> params.nodeChunkShift, i = k & ((1 << params.nodeChunkShift) - 1);
  if (c == 0) return nodes0[i];
  if (c == 1) return nodes1[i];
  if (c == 2) return nodes2[i];
  return nodes3[i];
}

GpuTriangle triangleAt(int k) {
  const int c = k >> params.triangleChunkShift, i = k & ((1 << params.triangleChunkShift) - 1);
  if (c == 0) return triangles0[i];
  if (c == 1) return triangles1[i];
  if (c == 2) return triangles2[i];
  return triangles3[i];
}

// No child reference (INT_MIN: leaf references, -(first * 4 + count - 1) - 1, stay far above it).
const int kNoRef = int(0x80000000u);

// One inner node of an ordered traversal: its children hit on [0, tFar], the nearer
// returned to visit next and the farther in `later` to push (kNoRef where none).
int visitNode(int ref, vec3 o, vec3 invD, float tFar, out int later) {
  const GpuBvhNode node = nodeAt(ref);
  float enter0, enter1;
  const bool hit0 = hitsBoxAt(node.child0Lower.xyz, node.child0Upper.xyz, o, invD, tFar, enter0);
  const bool hit1 = hitsBoxAt(node.child1Lower.xyz, node.child1Upper.xyz, o, invD, tFar, enter1);
  const int ref0 = floatBitsToInt(node.child0Lower.w), ref1 = floatBitsToInt(node.child1Lower.w);
  later = kNoRef;
  if (hit0 && hit1) {
    const bool swap = enter1 < enter0;
    later = swap ? ref0 : ref1;
    return swap ? ref1 : ref0;
  }
  return hit0 ? ref0 : hit1 ? ref1 : kNoRef;
}

// The nearest triangle of the mesh BVH at `root` on o + t d with t <= hit.t (object
// space): hit.t and hit.normal (object space, unit) updated where one is found.
bool intersectMesh(int root, rvec3 o, rvec3 d, inout Hit hit) {
  const vec3 of = vec3(o), invD = safeInverse(vec3(d));
  int stack[BR_BVH_STACK];
  int top = 0;
  int ref = root;
  int best = -1;
  real bestU = R(0.0), bestV = R(0.0);
  while (true) {
    if (ref >= 0) {
      int later;
      ref = visitNode(ref, of, invD, float(hit.t), later);
      if (later != kNoRef) stack[top++] = later;
      if (ref != kNoRef) continue;
    } else {
      const int first = (-ref - 1) >> 2, count = ((-ref - 1) & 3) + 1;
      for (int j = first; j < first + count; ++j) {
        real t, u, v;
        if (!intersectTriangle(triangleAt(j), o, d, hit.t, t, u, v)) continue;
        hit.t = t;
        best = j;
        bestU = u;
        bestV = v;
      }
    }
    if (top == 0) break;
    ref = stack[--top];
  }
  if (best < 0) return false;
  // The shading normal, read only for the hit: interpolated vertex normals where the mesh
  // has them (the normal record, gpu_scene.h), else the geometric normal.
  const GpuTriangle tri = triangleAt(best);
  const rvec3 face = cross(rvec3(tri.v1.xyz - tri.v0.xyz), rvec3(tri.v2.xyz - tri.v0.xyz));
  rvec3 n = face;
  const int normals = floatBitsToInt(tri.v0.w);
  if (normals >= 0) {
    const GpuTriangle rec = triangleAt(normals);
    n = (R(1.0) - bestU - bestV) * rvec3(rec.v0.xyz) + bestU * rvec3(rec.v1.xyz) + bestV * rvec3(rec.v2.xyz);
    if (dot(n, n) == R(0.0)) n = face;
  }
  hit.normal = normalize(n);
  return true;
}

int gQueries;
#ifdef BR_CLOCK
uint64_t gQueryCycles, gStepCycles;
#define BR_CLOCK_START(c) const uint64_t c = clockARB()
#define BR_CLOCK_ADD(total, c) total += clockARB() - c
#else
#define BR_CLOCK_START(c)
#define BR_CLOCK_ADD(total, c)
#endif

bool intersectSceneUntimed(rvec3 o, rvec3 d, real tFar, out Hit hit);

// First hit on o + t d, 0 < t <= tFar (d need not be unit; t is in its units).
bool intersectScene(rvec3 o, rvec3 d, real tFar, out Hit hit) {
  BR_CLOCK_START(c0);
  const bool found = intersectSceneUntimed(o, d, tFar, hit);
  BR_CLOCK_ADD(gQueryCycles, c0);
  return found;
}

bool intersectSceneUntimed(rvec3 o, rvec3 d, real tFar, out Hit hit) {
  ++gQueries;
  hit.t = tFar;
  hit.object = -1;
  hit.material = 0;
  hit.normal = rvec3(R(0.0), R(0.0), R(1.0));
  bool found = false;
  for (int k = 0; k < params.primitiveCount; ++k) {
    real t;
    rvec3 n;
    if (intersectPrimitive(k, o, d, R(0.0), hit.t, t, n)) {
      hit.t = t;
      hit.object = primitives[k].object;
      hit.material = primitives[k].material;
      hit.normal = n;
      found = true;
    }
  }
  if (params.instanceCount == 0) return found;

  // Two levels: the top-level BVH over instance boxes, then each instance's mesh BVH in
  // object space (the ray mapped by the instance's inverse matrix; t is preserved
  // because the direction is mapped without renormalizing). Ordered traversal (Aila &
  // Laine 2009): a node holds both children's boxes; of two hit children the nearer is
  // visited next and the farther pushed; leaves are intersected when reached.
  int stack[BR_BVH_STACK];
  int top = 0;
  int ref = params.tlasRoot;
  const vec3 of = vec3(o), df = vec3(d);
  const vec3 invD = safeInverse(df);
  while (true) {
    if (ref >= 0) {
      int later;
      ref = visitNode(ref, of, invD, float(hit.t), later);
      if (later != kNoRef) stack[top++] = later;
      if (ref != kNoRef) continue;
    } else {
      const int first = (-ref - 1) >> 2, count = ((-ref - 1) & 3) + 1;
      for (int k = first; k < first + count; ++k) {
        const GpuInstance inst = instances[k];
        rvec3 lo = o, ld = d;
        if (inst.identity == 0) {
          lo = rvec3(inst.worldToObject * vec4(vec3(o), 1.0));
          ld = rvec3(mat3(inst.worldToObject) * vec3(d));
#ifndef BR_FP32
          const dmat4 w2o = dmat4(inst.worldToObject);
          lo = (w2o * dvec4(o, 1.0LF)).xyz;
          ld = dmat3(w2o) * d;
#endif
        }
        if (intersectMesh(inst.blasRoot, lo, ld, hit)) {
          hit.object = inst.object;
          hit.material = inst.material;
          if (inst.identity == 0) hit.normal = normalize(rvec3(mat3(inst.normalToWorld) * vec3(hit.normal)));
          found = true;
        }
      }
    }
    if (top == 0) break;
    ref = stack[--top];
  }
  return found;
}

// ---------------------------------------------------------------------------------------
// States of rays that do not start at the camera.

// g_{mu nu} at x: exact for one Kerr-Schild mass (eta + f l l), the inverse of the
// superposed g^{mu nu} otherwise (KerrSchildSpacetime::metric).
void kerrSchildVector(int i, rvec3 pos, out real f, out rvec4 lLower) {
  const rvec3 xl = toLocal(i, pos - massCenter(i));
  const real a = massA(i);
  const real r = kerrSchildRadius(xl, a);
  const real s = r * r + a * a;
  const rvec3 lLocal = rvec3((r * xl.x + a * xl.y) / s, (r * xl.y - a * xl.x) / s, xl.z / r);
  f = R(2.0) * massM(i) * r * r * r / (r * r * r * r + a * a * xl.z * xl.z);
  lLower = rvec4(R(1.0), toWorld(i, lLocal));
}

#ifdef BR_FP32
#define rmat4 mat4
#else
#define rmat4 dmat4
#endif

rmat4 inverseMetricAt(rvec3 pos) {
  rmat4 g = rmat4(R(0.0));
  g[0][0] = R(-1.0);
  g[1][1] = R(1.0);
  g[2][2] = R(1.0);
  g[3][3] = R(1.0);
  for (int i = 0; i < params.massCount; ++i) {
    real f;
    rvec4 l;
    kerrSchildVector(i, pos, f, l);
    const rvec4 lUp = rvec4(-l.x, l.yzw);
    g -= f * outerProduct(lUp, lUp);
  }
  return g;
}

rmat4 metricAt(rvec3 pos) {
  if (params.massCount != 1) return inverse(inverseMetricAt(pos));
  real f;
  rvec4 l;
  kerrSchildVector(0, pos, f, l);
  rmat4 g = f * outerProduct(l, l);
  g[0][0] -= R(1.0);
  g[1][1] += R(1.0);
  g[2][2] += R(1.0);
  g[3][3] += R(1.0);
  return g;
}

real inner4(rmat4 g, rvec4 a, rvec4 b) { return dot(a, g * b); }

// rayFromPoint (camera.cpp): the backward-traced state leaving pos along the world
// direction dir, projected onto the rest space of the static observer there (a ZAMO in
// an ergoregion). False inside a horizon (no such observer).
bool launchState(rvec3 pos, rvec3 dir, out rvec4 x, out rvec4 p) {
  x = rvec4(R(0.0), pos);
  const rvec3 d = normalize(dir);
  p = rvec4(R(0.0), d);
  if (params.model == BR_MODEL_NEWTONIAN) return true;
  if (params.model == BR_MODEL_FLAT) {
    p = rvec4(R(1.0), d);
    return true;
  }
  for (int i = 0; i < params.massCount; ++i) {
    if (real(masses[i].spin.z) <= R(0.0)) continue;
    if (massRadius(i, pos) <= real(masses[i].radii.w)) return false;
  }
  const rmat4 g = metricAt(pos);
  rvec4 u;
  if (g[0][0] < R(0.0)) {
    u = rvec4(R(1.0) / sqrt(-g[0][0]), R(0.0), R(0.0), R(0.0));
  } else {
    const rmat4 gi = inverseMetricAt(pos);
    const real alpha = R(1.0) / sqrt(-gi[0][0]);
    u = -alpha * rvec4(gi[0][0], gi[0][1], gi[0][2], gi[0][3]);
  }
  const rvec4 v = rvec4(R(0.0), d);
  rvec4 e = v + inner4(g, u, v) * u;
  e /= sqrt(inner4(g, e, e));
  p = g * (-u + e);
  return true;
}

// A state at pos whose coordinate velocity points exactly along the unit direction d,
// with the same p_t and H = 0: where a straight stretch enters an influence region.
// The velocity is linear in the spatial momentum, v = A p + p_t w with
// A = 1 - sum f l l^T and w = sum f l (kerr_schild.h), so p = k A^-1 d - p_t A^-1 w and
// H(k) is a quadratic in k; the root with k > 0 is taken.
void relaunch(rvec3 pos, rvec3 d, inout rvec4 x, inout rvec4 p) {
  x = rvec4(x.x, pos);
  if (params.model == BR_MODEL_NEWTONIAN) {
    p = rvec4(R(0.0), d);
    return;
  }
  if (params.model == BR_MODEL_FLAT) {
    p = rvec4(p.x, abs(p.x) * d);
    return;
  }
  const real pt = p.x;
#ifdef BR_FP32
  mat3 a = mat3(1.0);
#else
  dmat3 a = dmat3(1.0LF);
#endif
  rvec3 w = rvec3(R(0.0));
  for (int i = 0; i < params.massCount; ++i) {
    real f;
    rvec4 l;
    kerrSchildVector(i, pos, f, l);
    a -= f * outerProduct(l.yzw, l.yzw);
    w += f * l.yzw;
  }
  const rvec3 dirPart = inverse(a) * d;
  const rvec3 offset = -pt * (inverse(a) * w);
  const real h0 = hamiltonian(x, rvec4(pt, offset));
  const real hPlus = hamiltonian(x, rvec4(pt, offset + dirPart));
  const real hMinus = hamiltonian(x, rvec4(pt, offset - dirPart));
  const real qa = R(0.5) * (hPlus + hMinus) - h0;
  const real qb = R(0.5) * (hPlus - hMinus);
  const real disc = max(qb * qb - R(4.0) * qa * h0, R(0.0));
  const real k = qa != R(0.0) ? (-qb + sqrt(disc)) / (R(2.0) * qa) : -h0 / qb;
  p = rvec4(pt, offset + k * dirPart);
}

// ---------------------------------------------------------------------------------------
// Tracing.

struct Trace {
  int fate;
  int object;
  int material;
  int steps;
  int stepsInside;  // steps that start inside an influence region (uniform mode counts them)
  int rejected;     // attempts rejected by dopri5's error test or the sagitta test
  rvec3 point;
  rvec3 normal;
  rvec3 direction;  // unit, of travel at the end
  rvec3 escape;     // asymptotic direction (escaped)
  real constraint;  // max |H| / p_t^2
};

// Sum over masses of the first-order turn still to come at (pos, d), as a rotation of d.
rvec3 applyTail(rvec3 pos, rvec3 d) {
  rvec3 turned = d;
  for (int i = 0; i < params.massCount; ++i) {
    rvec3 toward;
    const real turn = straightTail(pos - massCenter(i), d, massM(i), params.model == BR_MODEL_NEWTONIAN, toward);
    turned += turn * toward;
  }
  return normalize(turned);
}

// The bending a straight stretch a -> b (direction d) ignores, to first order: the tail
// at a minus the tail at b, for each mass.
rvec3 bendStretch(rvec3 a, rvec3 b, rvec3 d) {
  rvec3 turned = d;
  for (int i = 0; i < params.massCount; ++i) {
    rvec3 towardA, towardB;
    const bool newtonian = params.model == BR_MODEL_NEWTONIAN;
    const real ta = straightTail(a - massCenter(i), d, massM(i), newtonian, towardA);
    const real tb = straightTail(b - massCenter(i), d, massM(i), newtonian, towardB);
    turned += (ta - tb) * towardA;
  }
  return normalize(turned);
}

int insideRegion(rvec3 pos) {
  for (int i = 0; i < params.massCount; ++i) {
    const rvec3 rel = pos - massCenter(i);
    const real radius = real(masses[i].radii.z);
    if (dot(rel, rel) < radius * radius) return i;
  }
  return -1;
}

// Distance along d (unit) from pos to where it next enters an influence region, or kInf.
real nextRegionEntry(rvec3 pos, rvec3 d) {
  real best = kInf;
  for (int i = 0; i < params.massCount; ++i) {
    real t0, t1;
    if (!sphereRoots(pos, d, massCenter(i), real(masses[i].radii.z), t0, t1)) continue;
    if (t1 <= R(0.0)) continue;  // behind
    best = min(best, max(t0, R(0.0)));
  }
  return best;
}

void finishHit(inout Trace tr, Hit h, rvec3 o, rvec3 d) {
  tr.fate = kHit;
  tr.object = h.object;
  tr.material = h.material;
  tr.point = o + h.t * d;
  tr.normal = h.normal;
  tr.direction = d;
}

// The most chords a step near geometry is cut into before it is retried shorter.
const int kMaxPieces = 8;

#ifdef BR_FP32
const real kStepFloor = R(1e-6);
#else
const real kStepFloor = R(1e-13);
#endif

// The step controller's logarithms need no more than float (GLSL has no double log/exp).
real controlLog(real v) { return real(log(float(v))); }
real controlExp(real v) { return real(exp(float(v))); }

// Whether the box around the chord a -> b, widened by margin, can touch any geometry
// (the box of the finite geometry; always with a plane).
bool nearGeometry(rvec3 a, rvec3 b, real margin) {
  if (params.geometryLower.w == 0.0) return false;
  if (params.geometryUpper.w != 0.0) return true;
  const vec3 lo = vec3(min(a, b) - margin), hi = vec3(max(a, b) + margin);
  return all(lessThanEqual(lo, params.geometryUpper.xyz)) && all(greaterThanEqual(hi, params.geometryLower.xyz));
}

// Traces one ray from (x, p) to its fate. maxPath: stop as escaped after this coordinate
// path length (shadow rays toward a light).
Trace traceRay(rvec4 x, rvec4 p, real maxPath) {
  Trace tr;
  tr.fate = kFailure;
  tr.object = -1;
  tr.material = 0;
  tr.steps = 0;
  tr.stepsInside = 0;
  tr.rejected = 0;
  tr.point = x.yzw;
  tr.normal = rvec3(R(0.0), R(0.0), R(1.0));
  tr.direction = rvec3(R(0.0), R(0.0), R(1.0));
  tr.escape = rvec3(R(0.0));
  tr.constraint = R(0.0);
  const bool metric = params.model != BR_MODEL_NEWTONIAN;
  if (metric && p.x != R(0.0)) tr.constraint = abs(hamiltonian(x, p)) / (p.x * p.x);
  if (params.model == BR_MODEL_NEWTONIAN) tr.constraint = abs(hamiltonian(x, p));
  const bool uniformMode = params.mode == BR_MODE_UNIFORM;
  const rvec3 worldCenter = rvec3(params.world.xyz);
  const real worldRadius = real(params.world.w);
  real path = R(0.0);
  bool marching = params.massCount > 0 && (uniformMode || insideRegion(x.yzw) >= 0);
  rvec4 fx, fp;
  real ham;
  geodesicRhsH(x, p, fx, fp, ham);
  // dopri5 inside regions (params.control.x > 0), with the CPU tracer's error norm and PI
  // controller; otherwise fixed rk4 steps. The controller's step memory is the step's
  // coordinate length relative to the local scale (stepScale), as tracer.cpp: a
  // Sundman-type time transformation (Hairer, Lubich & Wanner 2006, sec. VIII.2) under
  // which a step's error changes slowly along the ray, where the affine step carried over
  // made rays falling inward fail the next (smaller-scale) test about every other step.
  // relativeStep = 0: start from the fixed-step rule.
  const real tolerance = real(params.control.x);
  const bool adaptiveSteps = tolerance > R(0.0) && !uniformMode;
  const real segmentTolerance = real(params.control.y);
  real relativeStep = R(0.0);
  real logErrPrev = controlLog(R(1e-4));
  bool lastRejected = false;
  real hRetry = R(0.0);  // > 0: the length of the next attempt after a rejection
  int attempts = 0;       // rejections of the step being attempted

  for (int guard = 0; guard < 1000000; ++guard) {
    const rvec3 x0 = x.yzw;
    const real speed = length(fx.yzw);
    if (!(speed > R(0.0)) || isinf(speed) || isnan(speed)) {
      tr.fate = kFailure;
      return tr;
    }
    const rvec3 d0 = fx.yzw / speed;
    if (!marching) {
      // Straight: to the next region (or infinity), one query.
      const real entry = params.massCount > 0 ? nextRegionEntry(x0, d0) : kInf;
      const real remaining = maxPath - path;
      const real reach = min(entry, remaining);
      Hit h;
      if (intersectScene(x0, d0, reach, h)) {
        finishHit(tr, h, x0, d0);
        return tr;
      }
      if (entry >= remaining) {
        tr.fate = kEscaped;
        tr.direction = d0;
        tr.escape = reach >= kInf ? applyTail(x0, d0) : d0;
        return tr;
      }
      const rvec3 x1 = x0 + entry * d0;
      const rvec3 d1 = bendStretch(x0, x1, d0);
      relaunch(x1, d1, x, p);
      x.x += entry;
      path += entry;
      geodesicRhsH(x, p, fx, fp, ham);
      marching = true;
      relativeStep = R(0.0);
      lastRejected = false;
      hRetry = R(0.0);
      attempts = 0;
      continue;
    }
    if (uniformMode) {
      // Uniform mode leaves the march only beyond everything, moving outward.
      const rvec3 rel = x0 - worldCenter;
      if (dot(rel, rel) > worldRadius * worldRadius && dot(rel, d0) > R(0.0)) {
        marching = false;
        continue;
      }
    }
    if (tr.steps >= params.maxSteps) {
      tr.fate = kBudget;
      tr.direction = d0;
      return tr;
    }
    // Fixed steps: h = step * stepScale in coordinate length (tracer.cpp), or the uniform
    // mode's step length; dopri5 starts from the same rule. A step whose chord strays
    // more than the segment tolerance from the curve near geometry is retried shorter
    // (tracer.cpp's sagitta control; here the sagitta is the cubic Hermite midpoint's
    // offset from the chord, |h (f0 - f1)| / 8, from the end points' velocities).
    // A rejected attempt (dopri5's error test or the sagitta test) goes round the main
    // loop again with hRetry rather than through a nested retry loop, which would spend
    // lavapipe's loop cap (the probe at the end of main) on passes that step nowhere.
    const real scale = max(stepScale(x0), R(1e-12));
    real h = uniformMode ? real(params.limits.y) / speed : real(params.limits.x) * scale / speed;
    if (adaptiveSteps && relativeStep > R(0.0)) h = relativeStep * scale / speed;
    if (hRetry > R(0.0)) h = hRetry;
    if (!(h * speed > kStepFloor * max(scale, R(1.0))) || attempts >= 60) {  // step underflow
      tr.fate = kFailure;
      return tr;
    }
    rvec4 xn = x, pn = p, kx = fx, kp = fp;
    real relativeNext = relativeStep, logErrNext = logErrPrev;
    BR_CLOCK_START(stepStart);
    if (adaptiveSteps) {
      rvec4 ex, ep;
      dopri5Step(xn, pn, kx, kp, h, ex, ep, ham);
      BR_CLOCK_ADD(gStepCycles, stepStart);
      // Error norm: positions relative to the local length scale, momenta to |p|.
      const rvec3 qx = ex.yzw / (tolerance * scale);
      const rvec3 qp = ep.yzw / (tolerance * max(abs(p.x), length(p.yzw)));
      real err = sqrt((dot(qx, qx) + dot(qp, qp)) / R(6.0));
      if (isnan(err) || isinf(err)) err = R(1e10);
      if (err > R(1.0)) {
        hRetry = h * max(R(0.2), R(0.9) / sqrt(sqrt(sqrt(err))));
        lastRejected = true;
        ++attempts;
        ++tr.rejected;
        continue;
      }
      // PI control (Gustafsson; Hairer & Wanner II.4), beta = 0.04, as tracer.cpp.
      const real beta = R(0.04), alpha = R(0.2) - R(0.75) * beta;
      const real logErr = controlLog(max(err, R(1e-10)));
      const real fac = clamp(R(0.9) * controlExp(-alpha * logErr + beta * logErrPrev), R(0.2), lastRejected ? R(1.0) : R(10.0));
      relativeNext = min(h * fac * speed / scale, R(1.0));  // never past the nearest mass
      logErrNext = logErr;
    } else {
      rk4Step(xn, pn, kx, kp, h);
      geodesicRhsH(xn, pn, kx, kp, ham);
      BR_CLOCK_ADD(gStepCycles, stepStart);
    }
    // Near geometry a step whose chord strays more than the segment tolerance from the
    // curve is cut into `pieces` chords of its cubic Hermite interpolant (each piece's
    // sagitta about sag / pieces^2), queried in order below, as tracer.cpp cuts the
    // step's dense output: a few multiply-adds a piece instead of whole integration steps
    // retried shorter. Only a step that would need more than kMaxPieces is retried.
    int pieces = 1;
    if (!uniformMode && segmentTolerance > R(0.0)) {
      const real sag = R(0.125) * length(h * (fx.yzw - kx.yzw));
      if (sag > segmentTolerance && nearGeometry(x0, xn.yzw, sag)) {
        const real needed = ceil(sqrt(sag / segmentTolerance));
        if (needed > real(kMaxPieces)) {
          hRetry = h * clamp(R(0.9) * sqrt(real(kMaxPieces) * real(kMaxPieces) * segmentTolerance / sag), R(0.05), R(0.7));
          ++attempts;
          ++tr.rejected;
          continue;
        }
        pieces = int(needed);
      }
    }
    const rvec3 v0 = h * fx.yzw;  // the step's end velocities, for the Hermite pieces
    hRetry = R(0.0);
    attempts = 0;
    if (adaptiveSteps) {
      relativeStep = relativeNext;
      logErrPrev = logErrNext;
      lastRejected = false;
    }
    x = xn;
    p = pn;
    fx = kx;
    fp = kp;
    ++tr.steps;
    // Adaptive mode marches only inside regions; uniform mode marches everywhere.
    if (!uniformMode || insideRegion(x0) >= 0) ++tr.stepsInside;
    const rvec3 x1 = x.yzw;
    if (any(isnan(x)) || any(isinf(x)) || any(isnan(p)) || any(isinf(p)) || any(isnan(fx))) {
      tr.fate = kFailure;
      return tr;
    }
    // The step's chords (one, or its Hermite pieces), one query each, in order.
    const rvec3 v1 = h * fx.yzw;
    rvec3 a = x0;
    real chord = R(0.0);
    for (int k = 1; k <= pieces; ++k) {
      const real s = real(k) / real(pieces), s2 = s * s, s3 = s2 * s;
      const rvec3 b = k == pieces ? x1
                                  : (R(2.0) * s3 - R(3.0) * s2 + R(1.0)) * x0 + (s3 - R(2.0) * s2 + s) * v0 +
                                        (R(3.0) * s2 - R(2.0) * s3) * x1 + (s3 - s2) * v1;
      const real len = length(b - a);
      if (len > R(0.0)) {
        Hit hit;
        const rvec3 dc = (b - a) / len;
        if (intersectScene(a, dc, len, hit) && path + chord + hit.t <= maxPath) {
          finishHit(tr, hit, a, dc);
          return tr;
        }
      }
      chord += len;
      a = b;
    }
    path += chord;
    if (path >= maxPath) {
      tr.fate = kEscaped;
      tr.direction = normalize(fx.yzw);
      tr.escape = tr.direction;
      return tr;
    }
    if (metric) {
      const real hv = abs(ham);
      tr.constraint = max(tr.constraint, hv / (p.x * p.x));
      const real scaled = hv / max(p.x * p.x, dot(p.yzw, p.yzw));
      if (!(scaled <= real(params.limits.z))) {
        tr.fate = kFailure;
        return tr;
      }
    } else {
      tr.constraint = max(tr.constraint, abs(ham));
    }
    if (capturedBy(x1, x0) >= 0) {
      tr.fate = kCaptured;
      tr.direction = normalize(fx.yzw);
      return tr;
    }
    if (!uniformMode && insideRegion(x1) < 0) marching = false;
  }
  tr.fate = kBudget;
  return tr;
}

// ---------------------------------------------------------------------------------------
// Backgrounds (src/image/background.cpp), in float.

float squareWave(float x, float size) {
  const float index = floor(x / size);
  return index - 2.0 * floor(index / 2.0);
}
float antiderivative(float x, float size) {
  const float period = 2.0 * size;
  const float periods = floor(x / period);
  return periods * size + max(0.0, x - periods * period - size);
}
float meanSquareWave(float x, float h, float size) {
  if (floor((x - h) / size) == floor((x + h) / size)) return squareWave(x, size);
  return (antiderivative(x + h, size) - antiderivative(x - h, size)) / (2.0 * h);
}

vec3 skyTexel(int i, int j) {
  i = ((i % params.skyWidth) + params.skyWidth) % params.skyWidth;
  j = clamp(j, 0, params.skyHeight - 1);
  return texelFetch(skyImage, ivec2(i, j), 0).xyz;
}

// The procedural star field (src/image/star_field.cpp), uploaded by the renderer: sky[c]
// .x is the first star of cube-map cell c (kCellCount + 1 entries), then two texels per
// star, its direction and its tint x flux. params.skyWidth: cells per face edge;
// params.skyHeight: stars.
const vec3 kFaceNormal[6] = vec3[6](vec3(1, 0, 0), vec3(-1, 0, 0), vec3(0, 1, 0), vec3(0, -1, 0), vec3(0, 0, 1), vec3(0, 0, -1));
const vec3 kFaceU[6] = vec3[6](vec3(0, 0, -1), vec3(0, 0, 1), vec3(1, 0, 0), vec3(1, 0, 0), vec3(1, 0, 0), vec3(-1, 0, 0));
const vec3 kFaceV[6] = vec3[6](vec3(0, 1, 0), vec3(0, 1, 0), vec3(0, 0, -1), vec3(0, 0, 1), vec3(0, 1, 0), vec3(0, 1, 0));
const float kStarAngularSigma = 0.02 * 3.14159265358979323846 / 180.0;  // StarField::kStarAngularSigma
const float kStarCutoff = 10.0;                                           // star_field.cpp kCutoff
const int kMaxStarCells = 81;

void starFace(vec3 d, out int face, out float u, out float v) {
  const vec3 a = abs(d);
  if (a.x >= a.y && a.x >= a.z) face = d.x >= 0.0 ? 0 : 1;
  else if (a.y >= a.z) face = d.y >= 0.0 ? 2 : 3;
  else face = d.z >= 0.0 ? 4 : 5;
  const float n = dot(d, kFaceNormal[face]);
  u = dot(d, kFaceU[face]) / n;
  v = dot(d, kFaceV[face]) / n;
}

int starCellIndex(float x, int cells) { return clamp(int(floor((x + 1.0) * 0.5 * float(cells))), 0, cells - 1); }

int starCellOf(vec3 d) {
  int face;
  float u, v;
  starFace(d, face, u, v);
  const int n = params.skyWidth;
  return (face * n + starCellIndex(v, n)) * n + starCellIndex(u, n);
}

vec3 starCellSum(int cell, vec3 d, float kappa, float normalization) {
  vec3 sum = vec3(0.0);
  const int cellCount = 6 * params.skyWidth * params.skyWidth;
  const int first = int(sky[cell].x), last = int(sky[cell + 1].x);
  for (int s = first; s < last; ++s) {
    const vec3 chord = d - sky[cellCount + 1 + 2 * s].xyz;
    const float exponent = kappa * 0.5 * dot(chord, chord);
    if (exponent <= kStarCutoff) sum += sky[cellCount + 2 + 2 * s].xyz * (normalization * exp(-exponent));
  }
  return sum;
}

// StarField::radiance: every star's von Mises-Fisher spot of width
// sqrt(sigma_star^2 + footprint^2), over the cells that can hold a star within the kernel's
// cut-off. Angle never exceeds the gnomonic (u, v) distance and is at least a third of
// it (the projection's scale is 1/(1 + u^2 + v^2) >= 1/3), so a star within the cut-off
// angle rho lies within 3 rho in (u, v): the window of cells around d covers that,
// neighbours beyond a face edge found by stepping off the face's plane, as the CPU does.
vec3 starField(vec3 d, float footprint) {
  const float kappa = 1.0 / (kStarAngularSigma * kStarAngularSigma + footprint * footprint);
  const float chord = sqrt(2.0 * kStarCutoff / kappa);
  const float radius = chord >= 2.0 ? kPi : 2.0 * asin(chord / 2.0);
  const float normalization = kappa / (2.0 * kPi * (1.0 - exp(-2.0 * kappa)));
  const int n = params.skyWidth;
  const float width = 2.0 / float(n);
  int face;
  float u, v;
  starFace(d, face, u, v);
  const int i0 = starCellIndex(u, n), j0 = starCellIndex(v, n);
  const float reach = 3.0 * radius;
  const float u0 = -1.0 + width * float(i0), v0 = -1.0 + width * float(j0);
  if (min(min(u - u0, u0 + width - u), min(v - v0, v0 + width - v)) > reach)
    return starCellSum((face * n + j0) * n + i0, d, kappa, normalization);
  const int k = clamp(int(ceil(reach / width)), 1, 4);
  int seen[kMaxStarCells];
  int count = 0;
  vec3 sum = vec3(0.0);
  for (int dj = -k; dj <= k; ++dj)
    for (int di = -k; di <= k; ++di) {
      const int i = i0 + di, j = j0 + dj;
      int cell;
      if (i >= 0 && i < n && j >= 0 && j < n) {
        cell = (face * n + j) * n + i;
      } else {
        const float uc = -1.0 + width * (float(i) + 0.5), vc = -1.0 + width * (float(j) + 0.5);
        cell = starCellOf(kFaceNormal[face] + uc * kFaceU[face] + vc * kFaceV[face]);
      }
      bool duplicate = false;
      for (int q = 0; q < count; ++q) duplicate = duplicate || seen[q] == cell;
      if (duplicate) continue;
      seen[count++] = cell;
      sum += starCellSum(cell, d, kappa, normalization);
    }
  return sum;
}

vec3 background(rvec3 direction) {
  const vec3 d = normalize(vec3(direction));
  if (params.backgroundKind == BR_BACKGROUND_STARS) return starField(d, max(params.footprint.x, 0.0)) * params.background1.w;
  if (params.backgroundKind == BR_BACKGROUND_COLOR) return params.background0.xyz;
  if (params.backgroundKind == BR_BACKGROUND_CHECKER) {
    const float kDegrees = 180.0 / kPi;
    const float size = params.background0.w;
    const float latitude = atan(d.y, length(d.xz)) * kDegrees;
    const float longitude = atan(d.x, d.z) * kDegrees;
    const float halfWidth = max(params.footprint.x, 0.0) * kDegrees;
    const float cosLatitude = cos(latitude / kDegrees);
    const float lonHalfWidth = cosLatitude * 180.0 > halfWidth ? halfWidth / cosLatitude : 180.0;
    const float a = meanSquareWave(longitude, lonHalfWidth, size), b = meanSquareWave(latitude, halfWidth, size);
    const float odd = a + b - 2.0 * a * b;
    return params.background0.xyz * (1.0 - odd) + params.background1.xyz * odd;
  }
  // Equirectangular image (environment_map.h): longitude 2 pi (0.5 - s), latitude
  // pi (0.5 - t); bilinear between texel centres, wrapping in longitude.
  const vec3 m = normalize(mat3(params.worldToSky) * d);
  const float longitude = atan(m.x, m.z);
  const float latitude = asin(clamp(m.y, -1.0, 1.0));
  const float s = 0.5 - longitude / (2.0 * kPi), t = 0.5 - latitude / kPi;
  const float fx = s * float(params.skyWidth) - 0.5, fy = t * float(params.skyHeight) - 0.5;
  const int x0 = int(floor(fx)), y0 = int(floor(fy));
  const float ax = fx - float(x0), ay = fy - float(y0);
  const vec3 c = mix(mix(skyTexel(x0, y0), skyTexel(x0 + 1, y0), ax), mix(skyTexel(x0, y0 + 1), skyTexel(x0 + 1, y0 + 1), ax), ay);
  return c * params.background1.w;
}

// ---------------------------------------------------------------------------------------
// Shading (cpu_renderer.cpp shade and lightVisible).

real surfaceOffset(rvec3 point) { return R(1e-6) * max(R(1.0), length(point)) + R(1e-9); }

// The next shadow ray of a diffuse hit that needs a geodesic (lightVisible in
// cpu_renderer.cpp).
struct ShadowRay {
  int light;          // -1: none left
  rvec4 x, p;         // its state at the surface
  real dist;          // its length (to the light)
  vec3 contribution;  // the light's radiance if it is visible
  vec3 straight;      // the lights passed over that needed no geodesic and are unblocked
};

// Shadow rays from light k on: lights that need no geodesic (straight where the bending is
// below 1e-9, as on the CPU) are tested at once and summed into `straight`; the first light
// that needs one is returned (light = -1 when none is left).
ShadowRay nextShadowRay(int k, rvec3 point, rvec3 n, vec3 albedo, vec3 throughput) {
  ShadowRay s;
  s.light = -1;
  s.x = rvec4(R(0.0));
  s.p = rvec4(R(0.0));
  s.dist = R(0.0);
  s.contribution = vec3(0.0);
  s.straight = vec3(0.0);
  for (; k < params.lightCount; ++k) {
    const rvec3 lightPos = rvec3(lights[k].position.xyz);
    const rvec3 toLight = lightPos - point;
    const real d2 = dot(toLight, toLight);
    const real cosTheta = dot(n, toLight) / sqrt(d2);
    if (cosTheta <= R(0.0)) continue;
    // Lambertian: (albedo / pi) I cos(theta) / d^2.
    const vec3 c = throughput * (albedo / kPi * lights[k].intensity.xyz * float(cosTheta / d2));
    const real distance = sqrt(d2);
    const rvec3 dir = toLight / distance;
    const real eps = surfaceOffset(point);
    const rvec3 origin = point + n * (dot(n, dir) >= R(0.0) ? eps : -eps);
    real bending = R(0.0);
    for (int i = 0; i < params.massCount; ++i) {
      rvec3 toward;
      bending += abs(straightTail(origin - massCenter(i), dir, massM(i), params.model == BR_MODEL_NEWTONIAN, toward));
    }
    if (params.massCount == 0 || bending < R(1e-9)) {
      Hit h;
      if (!intersectScene(origin, dir, distance * (R(1.0) - R(1e-9)), h)) s.straight += c;
      continue;
    }
    rvec4 x, p;
    if (!launchState(origin, dir, x, p)) continue;  // inside a horizon: not visible
    s.light = k;
    s.x = x;
    s.p = p;
    s.dist = distance;
    s.contribution = c;
    break;
  }
  return s;
}

// Radiance along the camera ray (x, p) (cpu_renderer.cpp shade): the traced path with
// mirrors followed up to render.max_bounces and, at a diffuse hit, one shadow geodesic
// per light. Every ray goes through the one traceRay call below, so the kernel holds one
// copy of the tracer. `first`: the camera ray's trace (the pixel's fate and AOVs).
vec3 radiance(rvec4 x, rvec4 p, out Trace first) {
  vec3 throughput = vec3(1.0);
  vec3 sum = vec3(0.0);
  real maxPath = kInf;
  int depth = 0;
  int light = -1;  // >= 0: the ray in flight is the shadow ray toward this light
  vec3 contribution = vec3(0.0);
  rvec3 surfacePoint = rvec3(R(0.0)), surfaceNormal = rvec3(R(0.0));
  vec3 albedo = vec3(0.0);
  for (int ray = 0;; ++ray) {
    const Trace tr = traceRay(x, p, maxPath);
    if (ray == 0) first = tr;
    if (light >= 0) {
      if (tr.fate == kEscaped) sum += contribution;
      const ShadowRay next = nextShadowRay(light + 1, surfacePoint, surfaceNormal, albedo, throughput);
      sum += next.straight;
      if (next.light < 0) return sum;
      x = next.x;
      p = next.p;
      maxPath = next.dist;
      light = next.light;
      contribution = next.contribution;
      continue;
    }
    if (tr.fate == kEscaped) return throughput * background(tr.escape);
    if (tr.fate == kCaptured) return vec3(0.0);
    if (tr.fate == kBudget) return throughput * vec3(0.0, 1.0, 1.0);
    if (tr.fate == kFailure) return throughput * vec3(1.0, 0.0, 1.0);
    const GpuMaterial mat = materials[tr.material];
    rvec3 n = tr.normal;
    if (dot(n, tr.direction) > R(0.0)) n = -n;
    const rvec3 point = tr.point;
    if (mat.type == BR_MAT_EMISSIVE) return throughput * mat.color.xyz * mat.color.w;
    if (mat.type == BR_MAT_DIFFUSE) {
      surfacePoint = point;
      surfaceNormal = n;
      albedo = mat.color.xyz;
      const ShadowRay next = nextShadowRay(0, point, n, albedo, throughput);
      sum += next.straight;
      if (next.light < 0) return sum;
      x = next.x;
      p = next.p;
      maxPath = next.dist;
      light = next.light;
      contribution = next.contribution;
      continue;
    }
    // Mirror.
    if (depth >= params.maxBounces) return vec3(0.0);
    ++depth;
    const rvec3 d = tr.direction;
    const rvec3 refl = d - R(2.0) * dot(d, n) * n;
    if (!launchState(point + n * surfaceOffset(point), refl, x, p)) return vec3(0.0);
    throughput *= mat.color.xyz;
    maxPath = kInf;
  }
  return sum;
}

// ---------------------------------------------------------------------------------------

// splitmix64 (Steele, Lea & Flood 2014), as cpu_renderer.cpp, for the sample jitter.
uint64_t mixHash(uint64_t x) {
  x += 0x9E3779B97F4A7C15ul;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ul;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBul;
  return x ^ (x >> 31);
}
#ifdef BR_FP32
float toUnit(uint64_t x) { return float(uint(x >> 40)) * (1.0 / 16777216.0); }
#else
double toUnit(uint64_t x) { return double(x >> 11) * (1.0LF / 9007199254740992.0LF); }
#endif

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
