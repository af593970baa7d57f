// The analytic primitives both renderers intersect (spheres, planes, thin and SDF disks):
// the constants that define them, shared by the CPU's Embree user geometry
// (src/cpu/embree_scene.cpp) and the GPU kernel (docs/geometry.md), and the formulas
// both evaluate: the sphere's roots, the plane crossing, the SDF disk.
#ifndef BENDRAY_SHARED_PRIMITIVES_H
#define BENDRAY_SHARED_PRIMITIVES_H

#include "shared/compat.h"

BR_NAMESPACE_BEGIN

// Planes are infinite, but bounds are finite: a plane exists only inside the cube
// |x|, |y|, |z| <= kPlaneExtent around the world origin (scene units).
const real kPlaneExtent = R(1e7);
// SDF disks: sphere tracing stops when the SDF is below kSdfTolerance times the outer
// radius, and gives up (a miss) after kSdfMaxSteps evaluations.
const real kSdfTolerance = R(1e-6);
const int kSdfMaxSteps = 512;

// Roots of |o + t d - c|^2 = r^2 (d need not be unit), t0 <= t1; false when the line
// misses (t0 = t1 = 0 then). Discriminant in the form of Haines et al. 2019, "Precision
// Improvements for Ray/Sphere Intersection" (Ray Tracing Gems, ch. 7, eq. 10), and the
// root pair of Numerical Recipes (3rd ed., eq. 5.6.4-5) that avoids cancellation.
BR_INLINE bool sphereRoots(BR_IN(rvec3) o, BR_IN(rvec3) d, BR_IN(rvec3) c, real r, BR_OUT(real) t0,
                           BR_OUT(real) t1) {
  t0 = R(0.0);
  t1 = R(0.0);
  const rvec3 oc = o - c;
  const real a = dot(d, d);
  const real b = dot(oc, d);                   // half the linear coefficient
  const rvec3 chordOffset = oc - (b / a) * d;  // closest point of the line to c
  const real discriminant = a * (r * r - dot(chordOffset, chordOffset));
  if (!(discriminant >= R(0.0))) return false;
  const real q = -(b + copySign(sqrt(discriminant), b));
  const real constant = dot(oc, oc) - r * r;
  if (q == R(0.0)) return constant == R(0.0);  // tangent through the closest point with b == 0
  t0 = constant / q;
  t1 = q / a;
  if (t0 > t1) {
    const real first = t1;
    t1 = t0;
    t0 = first;
  }
  return true;
}

// t where the line o + t d crosses the plane through `point` with unit normal `normal`,
// if tNear < t <= tFar (t = 0 for a line parallel to the plane).
BR_INLINE bool planeCrossing(BR_IN(rvec3) point, BR_IN(rvec3) normal, BR_IN(rvec3) o,
                             BR_IN(rvec3) d, real tNear, real tFar, BR_OUT(real) t) {
  t = R(0.0);
  const real denominator = dot(normal, d);
  if (denominator == R(0.0)) return false;
  t = dot(normal, point - o) / denominator;
  return t > tNear && t <= tFar;
}

// The SDF disk of the seed paper (Marvil 2023, sec. 6): a ball of radius `outer`
// intersected with the slab |z| <= h between two inward-facing planes, here minus the
// cylinder rho < inner. In the mass's frame (z along the axis), at the local point q:
//   f(q) = max(|q| - outer, |z| - h, inner - rho),
// the standard SDF intersection/subtraction (Quilez, "distance functions"); the max of
// exact distances is a lower bound of the distance to the solid, which is what sphere
// tracing needs (Hart 1996, "Sphere tracing", Visual Computer 12(10)). normal: the local
// gradient of the active term (the outward unit normal).
BR_INLINE real sdfDisk(BR_IN(rvec3) q, real outer, real inner, real h, BR_OUT(rvec3) normal) {
  const real radius = length(q);
  real best = radius - outer;
  normal = radius > R(0.0) ? q / radius : rvec3(R(0.0), R(0.0), R(1.0));
  const real slab = abs(q.z) - h;
  if (slab > best) {
    best = slab;
    normal = rvec3(R(0.0), R(0.0), q.z < R(0.0) ? R(-1.0) : R(1.0));
  }
  if (inner > R(0.0)) {
    const real rho = hypotReal(q.x, q.y);
    const real wall = inner - rho;
    if (wall > best) {
      best = wall;
      normal = rho > R(0.0) ? -rvec3(q.x, q.y, R(0.0)) / rho : rvec3(R(1.0), R(0.0), R(0.0));
    }
  }
  return best;
}

BR_NAMESPACE_END

#endif  // BENDRAY_SHARED_PRIMITIVES_H
