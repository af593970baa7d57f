// The per-mass rules both renderers apply on every step (Spacetime::stepScale,
// Spacetime::capturedBy in src/spacetime/spacetime.cpp; stepScale and capturedBy in
// kernels/geodesic.glsl): each backend loops over its masses, these decide.
#ifndef BENDRAY_SHARED_MASS_RULES_H
#define BENDRAY_SHARED_MASS_RULES_H

#include "shared/compat.h"

BR_NAMESPACE_BEGIN

// Step scale: near a black hole (within twice its capture radius) the distance d to the
// mass is shrunk to 4 (r - r+), r the mass's own radius (Spacetime::massRadius) and r+
// the outer horizon, so that steps slow down as they near the horizon; never below
// 1e-9 M. The shell exists only in general relativity: the newtonian capture radius is
// the 2|M| the shrink would aim at, and steps shrinking toward it would never cross it.
BR_INLINE bool inHorizonShell(real d, real captureRadius) { return d < R(2.0) * captureRadius; }
BR_INLINE real horizonShellScale(real d, real r, real rPlus, real mass) {
  return min(d, R(4.0) * max(r - rPlus, R(1e-9) * mass));
}

// Capture: the cheap reject first, |x|^2 = r^2 + a^2 (1 - z^2/r^2) <= r^2 + a^2 on the
// Kerr-Schild spheroids, so |x|^2 > r_c^2 + a^2 (d = x - centre) means r > r_c.
BR_INLINE bool beyondCaptureSpheroid(BR_IN(rvec3) d, real captureRadius, real a) {
  return dot(d, d) > captureRadius * captureRadius + a * a;
}
// Captured: a step from radius r0 to r1 that ends inside the capture radius moving
// inward (or along). Callers test insideCaptureRadius first and compute r0 (a second
// Kerr-Schild radius) only then: on lavapipe the eager r0 cost 2 % of an adaptive frame.
BR_INLINE bool insideCaptureRadius(real r1, real captureRadius) { return r1 < captureRadius; }
BR_INLINE bool capturedStep(real r1, real r0, real captureRadius) {
  return r1 < captureRadius && r1 <= r0;
}

// Several holes: the common horizon where sum f >= 1. An upper bound of one mass's f
// first, f <= 2M/r and r >= |x| - |a| (dist = |x - centre|); the exact sum only where the
// bounds reach 1.
BR_INLINE real commonHorizonBound(real dist, real mass, real a) {
  return R(2.0) * mass / max(dist - abs(a), R(1e-12) * mass);
}

BR_NAMESPACE_END

#endif  // BENDRAY_SHARED_MASS_RULES_H
