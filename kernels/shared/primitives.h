// The analytic primitives both renderers intersect (spheres, planes, thin and SDF disks):
// the constants that define them, shared by the CPU's Embree user geometry
// (src/cpu/embree_scene.cpp) and the GPU kernel (docs/geometry.md).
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

BR_NAMESPACE_END

#endif  // BENDRAY_SHARED_PRIMITIVES_H
