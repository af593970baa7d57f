// The first-order bending a straight ray still has to come from one mass: the "tail"
// the adaptive Vulkan renderer applies outside the influence regions (docs/vulkan.md).
// Shared by the kernels and by the C++ influence-radius code and its tests.
//
// A ray at x (relative to the mass) moving along the unit coordinate direction d, with
// c = cos(psi) = d . x/|x| and impact parameter b = |x| sin(psi), turns toward the mass by
//
//   general relativity (Kerr-Schild / Schwarzschild spatial coordinates):
//     T = (M/b) (1 - c)^2 (2 + c)
//   newtonian model (a unit-speed particle, Soldner):
//     T = (M/b) (1 - c)
//
// before it reaches infinity, to first order in M/b, for every c in [-1, 1] (rays that
// pass the mass as well as rays that leave it). Derivation (GR), two ways that agree:
// (1) the orbit equation dphi/du = (1/b^2 - u^2 + 2 M u^3)^(-1/2) (docs/physics.md) expanded
//     to first order in M, minus the change of the tangent's angle to the radial
//     direction, sin(psi) = u b (1 + 2 M u^3 b^2)^(-1/2);
// (2) the Born approximation: the impulse of the Kerr-Schild force
//     F_perp = -(M b / r^3)(1 + c)(1 + 3c) integrated along the straight line,
//     (M/b)(4 - c - 2c^2 - c^3), minus the first-order angle between the coordinate
//     velocity and the covariant momentum, (2M/b)(1 - c^2)(1 + c).
// At c = -1 (from infinity) T = 4M/b, Einstein's deflection; the newtonian one is 2M/b.
// The second-order remainder is below (15 pi / 4)(M/b)^2 (the weak-field series of
// docs/physics.md "Reference formulas"); spin adds at most 4 |a| M / b^2.
//
// Written as M s^3 (2 + c) / (r (1 + c)^2) for c >= 0 (s = sin psi), which stays exact
// in floating point as psi -> 0 (it falls as M b^3 / r^4 there).
#ifndef BENDRAY_SHARED_STRAIGHT_TAIL_H
#define BENDRAY_SHARED_STRAIGHT_TAIL_H

#include "shared/compat.h"

BR_NAMESPACE_BEGIN

// Remaining turn (radians, >= 0 for an attracting mass) of the ray at rel = x - centre
// along the unit direction d; `toward` is the unit vector perpendicular to d pointing to
// the mass (zero for a radial ray, whose turn is zero).
BR_INLINE real straightTail(BR_IN(rvec3) rel, BR_IN(rvec3) d, real mass, bool newtonian,
                            BR_OUT(rvec3) toward) {
  const real r = length(rel);
  const rvec3 n = rel / r;
  const real c = dot(n, d);
  const rvec3 perp = n - c * d;  // away from the mass, perpendicular to d
  const real s = length(perp);
  if (!(s > R(1e-30))) {
    toward = rvec3(R(0.0), R(0.0), R(0.0));
    return R(0.0);
  }
  toward = -perp / s;
  const real b = r * s;
  if (newtonian) return mass / b * (R(1.0) - c);
  if (c >= R(0.0)) return mass * s * s * s * (R(2.0) + c) / (r * (R(1.0) + c) * (R(1.0) + c));
  return mass / b * (R(1.0) - c) * (R(1.0) - c) * (R(2.0) + c);
}

BR_NAMESPACE_END

#endif  // BENDRAY_SHARED_STRAIGHT_TAIL_H
