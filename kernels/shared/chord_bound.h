// How far a step's curve can stray from a chord: the bound both renderers cut a step into
// chords by near geometry (src/geodesic/tracer.cpp GeodesicWalk::intersectStep,
// kernels/render/walk.glsl cutStep) and take as the margin of the test for geometry near
// a chord (docs/physics.md "Integrators and step control").
//
// A step's position is a polynomial in theta in [0, 1] (dopri5's dense output, and with
// c5 = 0 the cubic Hermite interpolant of the fixed-step methods and of the kernels),
//   x(theta) = c1 + theta (c2 + u (c3 + theta (c4 + u c5))),  u = 1 - theta,
// with second derivative
//   x''(theta) = -2 c3 + (2 - 6 theta) c4 + (2 - 12 theta u) c5.
// On a piece [ta, tb] of the step, in its own parameter s in [0, 1] (theta = ta + s d,
// d = tb - ta), the curve's offset from its chord L(s) = x(ta) + s (x(tb) - x(ta)) is,
// for each component and for any fixed direction, the error of linear interpolation:
//   x(s) - L(s) = -d^2 s (1 - s) / 2 x''(xi)
// (the error of Lagrange interpolation with n = 1: Burden & Faires, "Numerical
// Analysis", 9th ed., 2011, sec. 3.1, theorem 3.3), so that
// |x - L| <= d^2 s (1 - s) / 2 max |x''| <= d^2 / 8 max |x''| over the piece (for the
// vector through the Peano kernel form x - L = -d^2 int G(s, sigma) x''(sigma) dsigma
// with G >= 0, int G dsigma = s (1 - s) / 2). Split along the chord's unit direction e
// and across it: the part along e only moves the point along the chord
// (the coordinate speed changes along a ray near a mass, which bends nothing), and while
// d^2 max |x'' . e| <= 2 |x(tb) - x(ta)| it keeps the point's projection inside the chord
// (s |chord| - s (1 - s) d^2 max |x'' . e| / 2 >= 0 and the same from the other end), so
// the distance from the chord is the part across e, at most d^2 / 8 max |x'' - (x'' . e) e|.
// Otherwise (a curve that may double back within the piece) the whole |x''| bounds it.
// Each maximum is bounded by that of the linear part of x'', a convex function reached at
// an end of the piece, plus |c5| (its part along or across e) times the largest
// |2 - 12 theta u| on the piece (theta u is largest at 1/2, smallest at an end). Unlike
// the deviation at the midpoint, near zero where the curve has an inflection (its bending
// changes sign, as between two masses) while it leaves the chord on both sides, the bound
// holds at every point of the piece; on a curve of constant bending across the chord
// (c4 = c5 = 0) the two are equal, where the bending grows linearly along the piece the
// bound is up to twice the midpoint deviation, and on an inflection at the middle of the
// piece about 8 times the curve's true largest departure, d^2 max |x''| / (36 sqrt(3)).
#ifndef BENDRAY_SHARED_CHORD_BOUND_H
#define BENDRAY_SHARED_CHORD_BOUND_H

#include "shared/compat.h"

BR_NAMESPACE_BEGIN

// The largest distance of x(theta) from the chord x(ta) -> x(tb) for theta in [ta, tb],
// bounded from above; c3, c4, c5: the spatial parts of the curve's coefficients, chord:
// x(tb) - x(ta).
BR_INLINE real chordDepartureBound(BR_IN(rvec3) c3, BR_IN(rvec3) c4, BR_IN(rvec3) c5,
                                   BR_IN(rvec3) chord, real ta, real tb) {
  // x'' at the ends of the piece without its c5 term, and the largest |2 - 12 theta u|.
  const rvec3 a = R(-2.0) * c3 + (R(2.0) - R(6.0) * ta) * c4;
  const rvec3 b = R(-2.0) * c3 + (R(2.0) - R(6.0) * tb) * c4;
  const real wa = ta * (R(1.0) - ta), wb = tb * (R(1.0) - tb);
  const real wMax = ta <= R(0.5) && tb >= R(0.5) ? R(0.25) : max(wa, wb);
  const real w = max(R(2.0) - R(12.0) * min(wa, wb), R(12.0) * wMax - R(2.0));
  const real d2 = (tb - ta) * (tb - ta);
  const real whole = R(0.125) * d2 * (max(length(a), length(b)) + w * length(c5));
  const real len = length(chord);
  if (!(len > R(0.0))) return whole;
  const rvec3 e = chord / len;
  const real aAlong = dot(a, e), bAlong = dot(b, e), c5Along = dot(c5, e);
  const real along = max(abs(aAlong), abs(bAlong)) + w * abs(c5Along);
  if (d2 * along > R(2.0) * len) return whole;
  const real across =
      max(length(a - aAlong * e), length(b - bAlong * e)) + w * length(c5 - c5Along * e);
  return R(0.125) * d2 * across;
}

BR_NAMESPACE_END

#endif  // BENDRAY_SHARED_CHORD_BOUND_H
