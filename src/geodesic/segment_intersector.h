// Scene geometry as the tracer sees it: every integration step's chord is one segment
// query (Gyoto's Astrobj::Impact tests the step from one point to the next the same way).
// Implemented by the CPU reference renderer (cpu/embree_scene.h); the GPU kernel has its
// own traversal (kernels/render/).
#pragma once

#include "core/math.h"

namespace bendray {

struct SegmentHit {
  double t = 0;     // distance along the queried segment or ray
  int object = -1;  // index into Scene::objects
  int primitive = -1;
  dvec3 point{0.0};
  dvec3 normal{0.0};  // geometric or shading normal, unit, world
};

class SegmentIntersector {
 public:
  virtual ~SegmentIntersector() = default;
  // First hit on the straight segment a -> b (0 < t <= |b - a|).
  virtual bool intersectSegment(const dvec3& a, const dvec3& b, SegmentHit& hit) const = 0;
  // First hit on the ray origin + t dir (dir unit), 0 < t <= tMax (tMax may be infinite).
  virtual bool intersectRay(const dvec3& origin, const dvec3& dir, double tMax,
                            SegmentHit& hit) const = 0;
  // Conservative: false only if no geometry lies within `margin` of the segment a -> b.
  virtual bool nearGeometry(const dvec3& a, const dvec3& b, double margin) const = 0;
};

}  // namespace bendray
