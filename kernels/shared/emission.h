// Light from matter, both renderers: the 4-velocity of disk matter on circular equatorial
// Kerr orbits in Kerr-Schild coordinates, the redshift g = nu_obs / nu_em of a traced ray,
// and the Page-Thorne flux of a thin disk (docs/physics.md "Light from matter").
//
// Units: G = c = 1, lengths and M in scene units. Positions and momenta are in a mass's
// local frame (spin along +z, as kerr_schild.h), momenta covariant with p_t apart.
#ifndef BENDRAY_SHARED_EMISSION_H
#define BENDRAY_SHARED_EMISSION_H

#include "shared/compat.h"
#include "shared/kerr_schild.h"

BR_NAMESPACE_BEGIN

// Angular velocity d(phi)/dt of a circular equatorial orbit at Boyer-Lindquist radius r
// (Bardeen, Press & Teukolsky 1972, eq. 2.16): Omega = s sqrt(M) / (r^{3/2} + s a sqrt(M)),
// s = +1 prograde (along the spin), -1 retrograde. The same in Kerr-Schild time and
// angle: t and phi differ from Boyer-Lindquist's by functions of r alone.
BR_INLINE real keplerianOmega(real r, real mass, real a, real orbit) {
  const real sm = sqrt(mass);
  return orbit * sm / (r * sqrt(r) + orbit * a * sm);
}

// u^t of matter at local point x moving with angular velocity omega about the local z
// axis. At fixed r and theta, Cartesian Kerr-Schild x + i y = (r - i a) e^{i phi} sin
// theta turns rigidly with phi, so u = u^t (1, omega (-y, x, 0)); u^t follows from
// g_{mu nu} u^mu u^nu = -1 with g = eta + f l l (kerr_schild.h).
BR_INLINE real circularOrbitUt(BR_IN(rvec3) x, real mass, real a, real omega) {
  real f;
  const rvec3 l = kerrSchildNullVector(x, mass, a, f);
  const rvec3 v = rvec3(-omega * x.y, omega * x.x, R(0.0));
  const real lu = R(1.0) + dot(l, v);  // l_mu u^mu / u^t, l_t = 1
  return R(1.0) / sqrt(R(1.0) - dot(v, v) - f * lu * lu);
}

// p.u of a covariant momentum (pt, p) with the matter of a thin disk at local point x on
// the circular orbit through it (orbit = +1 prograde, -1 retrograde).
BR_INLINE real diskMatterMomentumDot(BR_IN(rvec3) x, real pt, BR_IN(rvec3) p, real mass, real a,
                                     real orbit) {
  const real r = kerrSchildRadius(x, a);
  const real omega = keplerianOmega(r, mass, a, orbit);
  const real ut = circularOrbitUt(x, mass, a, omega);
  return ut * (pt + omega * (x.x * p.y - x.y * p.x));
}

// p.u of a covariant momentum with the static observer u = (1, 0, 0, 0) / sqrt(-g_tt),
// given g_tt there (< 0 outside every ergoregion).
BR_INLINE real staticMomentumDot(real pt, real gtt) { return pt / sqrt(-gtt); }

// The redshift g = nu_obs / nu_em = (p.u_obs) / (p.u_em) of a ray, from its momentum's
// products with the observer's and the emitter's 4-velocities, each divided by p_t where
// it was taken: p_t is conserved in a stationary spacetime, and the traced momentum may be
// rescaled on the way (a walk relaunched at an influence region's edge starts at unit
// energy for the static observer there), so g = (p.u_obs / p_t)_obs / (p.u_em / p_t)_em.
// Either sign of p gives the same g.
BR_INLINE real redshiftFactor(real observerDot, real observerPt, real emitterDot, real emitterPt) {
  return (observerDot / observerPt) / (emitterDot / emitterPt);
}

// The three roots of x^3 - 3 x + 2 a* = 0 (Page & Thorne 1974, eq. 15n):
// x1 = 2 cos((arccos a* - pi)/3), x2 = 2 cos((arccos a* + pi)/3), x3 = -2 cos(arccos a*/3).
BR_INLINE fvec3 pageThorneRoots(freal spin) {
  const freal third = acos(spin) / FR(3.0);
  const freal piThird = FR(1.0471975511965976);
  return fvec3(FR(2.0) * cos(third - piThird), FR(2.0) * cos(third + piThird),
               FR(-2.0) * cos(third));
}

// One log term of the Page-Thorne bracket: 3 (xi - a*)^2 / (xi (xi - xj)(xi - xk))
// ln((x - xi)/(x0 - xi)). At a* = 0 the root x2 is 0 and the term's limit is 0.
BR_INLINE freal pageThorneTerm(freal x, freal x0, freal xi, freal xj, freal xk, freal spin) {
  if (abs(xi) < FR(1e-12)) return FR(0.0);
  const freal c = FR(3.0) * (xi - spin) * (xi - spin) / (xi * (xi - xj) * (xi - xk));
  return c * log((x - xi) / (x0 - xi));
}

// The flux F(r) emitted from each face of a thin disk per unit accretion rate, measured
// in the matter's frame, with zero torque at the inner edge r0 (Boyer-Lindquist radii;
// Page & Thorne 1974, eqs. 11b and 15n; Novikov & Thorne 1973):
//   F = (Mdot / 4 pi r) f,  f = 3 / (2 M) B / (x^2 (x^3 - 3 x + 2 a*)),  x = sqrt(r / M),
//   B = x - x0 - 3/2 a* ln(x / x0) - sum_i 3 (xi - a*)^2 / (xi (xi - xj)(xi - xk))
//       ln((x - xi) / (x0 - xi)),
// for matter on prograde orbits; a retrograde disk is the prograde one of spin -a* (pass
// spin = orbit * a / M). In units of Mdot c^2 / M^2 with Mdot = 1 (flux per unit
// accretion rate, lengths in the scene's units). 0 inside r0. In `freal` (compat.h).
BR_INLINE freal pageThorneFlux(freal r, freal r0, freal mass, freal spin) {
  if (r <= r0) return FR(0.0);
  const freal x = sqrt(r / mass), x0 = sqrt(r0 / mass);
  const fvec3 xs = pageThorneRoots(spin);
  const freal b =
      x - x0 - FR(1.5) * spin * log(x / x0) - pageThorneTerm(x, x0, xs.x, xs.y, xs.z, spin) -
      pageThorneTerm(x, x0, xs.y, xs.x, xs.z, spin) - pageThorneTerm(x, x0, xs.z, xs.x, xs.y, spin);
  const freal f = FR(1.5) / mass * b / (x * x * (x * x * x - FR(3.0) * x + FR(2.0) * spin));
  return f / (FR(4.0) * FR(3.14159265358979323846) * r);
}

BR_NAMESPACE_END

#endif  // BENDRAY_SHARED_EMISSION_H
