// Scene queries (src/cpu/embree_scene.cpp semantics for the analytic primitives): the
// analytic primitives, the two-level BVH over mesh instances, and intersectScene, the
// one query every chord and straight stretch of the walk makes.

struct Hit {
  real t;
  int object;
  int material;
  rvec3 normal;  // unit, world, as stored (flipped toward the ray by the shader)
};

// sphereRoots, planeCrossing and sdfDisk: shared/primitives.h (embree_scene.cpp calls them too).

bool intersectPrimitive(int k, rvec3 o, rvec3 d, real tNear, real tFar, out real tHit, out rvec3 normal) {
  const GpuPrimitive prim = primitives[k];
  const rvec3 center = rvec3(prim.center);
  const real radius = real(prim.radius);
  const rvec3 axis = rvec3(prim.axis);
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
    const real extent = real(params.planeExtent);
    if (abs(x.x) > extent || abs(x.y) > extent || abs(x.z) > extent) return false;
    tHit = t;
    return true;
  }
  const real inner = real(prim.innerRadius);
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
  const rvec3 e1 = rvec3(prim.e1), e2 = rvec3(prim.e2);
  const real h = real(prim.halfThickness);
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
  const real tolerance = real(params.sdfTolerance) * radius;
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
  const rvec3 p0 = rvec3(tri.v0), e1 = rvec3(tri.v1) - p0, e2 = rvec3(tri.v2) - p0;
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
  const bool hit0 = hitsBoxAt(node.child0Lower, node.child0Upper, o, invD, tFar, enter0);
  const bool hit1 = hitsBoxAt(node.child1Lower, node.child1Upper, o, invD, tFar, enter1);
  const int ref0 = node.child0, ref1 = node.child1;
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
  const rvec3 face = cross(rvec3(tri.v1 - tri.v0), rvec3(tri.v2 - tri.v0));
  rvec3 n = face;
  const int normals = tri.normalRecord;
  if (normals >= 0) {
    const GpuTriangle rec = triangleAt(normals);
    n = (R(1.0) - bestU - bestV) * rvec3(rec.v0) + bestU * rvec3(rec.v1) + bestV * rvec3(rec.v2);
    if (dot(n, n) == R(0.0)) n = face;
  }
  hit.normal = normalize(n);
  return true;
}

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

// Whether the box around the chord a -> b, widened by margin, can touch any geometry
// (the box of the finite geometry; always with a plane).
bool nearGeometry(rvec3 a, rvec3 b, real margin) {
  if (params.hasGeometry == 0) return false;
  if (params.unboundedGeometry != 0) return true;
  const vec3 lo = vec3(min(a, b) - margin), hi = vec3(max(a, b) + margin);
  return all(lessThanEqual(lo, params.geometryUpper)) && all(greaterThanEqual(hi, params.geometryLower));
}
