// The physics both renderers integrate: Hamiltonian right-hand sides of null geodesics
// in Cartesian Kerr-Schild form, and the seed paper's Newtonian model.
//
// Kerr in Cartesian Kerr-Schild coordinates (Kerr 1963; Visser 2007, "The Kerr spacetime:
// a brief introduction", arXiv:0706.0622, eq. 21 ff.), in a mass's local frame (spin
// along +z), mass M, a = J/M:
//   r^2 = (rho^2 - a^2)/2 + sqrt((rho^2 - a^2)^2/4 + a^2 z^2),   rho^2 = x^2 + y^2 + z^2
//   f   = 2 M r^3 / (r^4 + a^2 z^2)
//   l_mu = (1, (r x + a y)/(r^2 + a^2), (r y - a x)/(r^2 + a^2), z / r)
//   g^{mu nu} = eta^{mu nu} - f l^mu l^nu,   l^mu = (-1, l_x, l_y, l_z)
// Null geodesics in Hamiltonian form, H = 1/2 g^{mu nu} p_mu p_nu = 0:
//   dx^mu/dlambda = eta^{mu nu} p_nu - f (l.p) l^mu
//   dp_i/dlambda  = 1/2 (d_i f)(l.p)^2 + f (l.p) d_i(l.p)
// Several masses superpose their terms in the INVERSE metric (g^{mu nu} = eta - sum f l l):
// exact for one mass, an approximation (not a vacuum solution) for more.
//
// Units: G = c = 1; lengths in units of the scene, M in the same units.
#ifndef BENDRAY_SHARED_KERR_SCHILD_H
#define BENDRAY_SHARED_KERR_SCHILD_H

#include "shared/compat.h"

BR_NAMESPACE_BEGIN

// One mass's contribution, in that mass's local frame.
struct KerrSchildTerm {
  rvec3 velocity;  // added to dx^i/dlambda
  real dtdl;       // added to dt/dlambda
  rvec3 force;     // added to dp_i/dlambda = -dH/dx^i
  real fLp2;       // f (l.p)^2: H = 1/2 (eta p p - sum fLp2)
};

// The outer horizon r+ = M + sqrt(M^2 - a^2) of a mass M with spin a/M (a = spin * M).
BR_INLINE real kerrHorizonRadius(real mass, real spin) {
  const real a = spin * mass;
  return mass + sqrt(mass * mass - a * a);
}

// Boyer-Lindquist / Kerr-Schild radius r of a local point (see the header comment).
BR_INLINE real kerrSchildRadius(BR_IN(rvec3) x, real a) {
  const real a2 = a * a;
  const real w = dot(x, x) - a2;
  return sqrt(R(0.5) * w + sqrt(R(0.25) * w * w + a2 * x.z * x.z));
}

// f = 2 M r^3 / (r^4 + a^2 z^2) of one mass at a local point (2M/r for a = 0).
BR_INLINE real kerrSchildF(BR_IN(rvec3) x, real mass, real a) {
  const real r = kerrSchildRadius(x, a);
  return R(2.0) * mass * r * r * r / (r * r * r * r + a * a * x.z * x.z);
}

// The null vector of one mass at a local point x: f (returned through f) and the
// spatial covariant components l_i in the local frame (l_t = 1), as in the header
// comment; the metric is g_{mu nu} = eta_{mu nu} + f l_mu l_nu, its inverse
// eta^{mu nu} - f l^mu l^nu (l^t = -1).
BR_INLINE rvec3 kerrSchildNullVector(BR_IN(rvec3) x, real mass, real a, BR_OUT(real) f) {
  const real r = kerrSchildRadius(x, a);
  const real s = r * r + a * a;
  f = R(2.0) * mass * r * r * r / (r * r * r * r + a * a * x.z * x.z);
  return rvec3((r * x.x + a * x.y) / s, (r * x.y - a * x.x) / s, x.z / r);
}

// Kerr term. x, p: local position (relative to the mass) and covariant spatial momentum;
// pt: covariant p_t; mass M; a = spin * M.
BR_INLINE KerrSchildTerm kerrTerm(BR_IN(rvec3) x, BR_IN(rvec3) p, real pt, real mass, real a) {
  const real a2 = a * a;
  const real z = x.z;
  const real z2 = z * z;
  const real w = dot(x, x) - a2;
  const real root = sqrt(R(0.25) * w * w + a2 * z2);
  const real r2 = R(0.5) * w + root;
  const real r = sqrt(r2);
  // Four reciprocals serve every quotient below.
  const real invR = R(1.0) / r;
  const real invD = R(0.5) / root;  // 1 / d, d = 2 root = 2 r^2 - rho^2 + a^2
  const real s = r2 + a2;
  const real invS = R(1.0) / s;
  const real r4 = r2 * r2;
  const real invDen = R(1.0) / (r4 + a2 * z2);
  const rvec3 l = rvec3((r * x.x + a * x.y) * invS, (r * x.y - a * x.x) * invS, z * invR);
  const real lp = -pt + dot(l, p);  // l^mu p_mu with l^t = -1
  const real f = R(2.0) * mass * r2 * r * invDen;

  // grad r from r^4 - (rho^2 - a^2) r^2 - a^2 z^2 = 0.
  const real rd = r * invD;
  const rvec3 gradR = rvec3(x.x * rd, x.y * rd, z * s * invR * invD);
  // grad f = 2 M r^2 [grad r (3 a^2 z^2 - r^4) - 2 a^2 z r e_z] / den^2.
  const real gf = R(2.0) * mass * r2 * invDen * invDen;
  rvec3 gradF = gradR * (gf * (R(3.0) * a2 * z2 - r4));
  gradF.z -= gf * R(2.0) * a2 * z * r;
  // grad (l.p): l_x, l_y depend on (x, y, r); l_z on (z, r).
  const real axy = x.x * p.x + x.y * p.y;
  const real lxy = l.x * p.x + l.y * p.y;
  rvec3 gradLp = gradR * ((axy - R(2.0) * r * lxy) * invS - p.z * z * invR * invR);
  gradLp.x += (r * p.x - a * p.y) * invS;
  gradLp.y += (r * p.y + a * p.x) * invS;
  gradLp.z += p.z * invR;

  KerrSchildTerm t;
  const real flp = f * lp;
  t.velocity = -flp * l;
  t.dtdl = flp;
  t.force = (R(0.5) * lp * lp) * gradF + flp * gradLp;
  t.fLp2 = flp * lp;
  return t;
}

// f (l.p)^2 alone (the Kerr term of the Hamiltonian), without derivatives.
BR_INLINE real kerrHamiltonianTerm(BR_IN(rvec3) x, BR_IN(rvec3) p, real pt, real mass, real a) {
  const real a2 = a * a;
  const real z2 = x.z * x.z;
  const real w = dot(x, x) - a2;
  const real r2 = R(0.5) * w + sqrt(R(0.25) * w * w + a2 * z2);
  const real r = sqrt(r2);
  const real invS = R(1.0) / (r2 + a2);
  const rvec3 l = rvec3((r * x.x + a * x.y) * invS, (r * x.y - a * x.x) * invS, x.z / r);
  const real lp = -pt + dot(l, p);
  return R(2.0) * mass * r2 * r / (r2 * r2 + a2 * z2) * lp * lp;
}

// f (l.p)^2 of the Schwarzschild term.
BR_INLINE real schwarzschildHamiltonianTerm(BR_IN(rvec3) x, BR_IN(rvec3) p, real pt, real mass) {
  const real invR = R(1.0) / sqrt(dot(x, x));
  const real lp = -pt + dot(x, p) * invR;
  return R(2.0) * mass * invR * lp * lp;
}

// Schwarzschild term (the a = 0 limit: r = |x|, l = x/r, f = 2M/r), cheaper and
// independent of the axis.
BR_INLINE KerrSchildTerm schwarzschildTerm(BR_IN(rvec3) x, BR_IN(rvec3) p, real pt, real mass) {
  const real r2 = dot(x, x);
  const real invR = R(1.0) / sqrt(r2);
  const rvec3 l = x * invR;
  const real xp = dot(l, p);
  const real lp = -pt + xp;
  const real f = R(2.0) * mass * invR;
  // grad f = -2 M x / r^3; grad(l.p) = (p - (l.p_s) l) / r.
  const rvec3 gradF = -f * invR * l;
  const rvec3 gradLp = (p - xp * l) * invR;

  KerrSchildTerm t;
  t.velocity = -f * lp * l;
  t.dtdl = f * lp;
  t.force = R(0.5) * lp * lp * gradF + f * lp * gradLp;
  t.fLp2 = f * lp * lp;
  return t;
}

// The seed paper's Newtonian model (Marvil 2023, sec. 4): a unit-speed particle whose
// direction d is bent by the Newtonian acceleration a = -M x/|x|^3 (x relative to the
// mass, G = c = 1):  dx/ds = d,  dd/ds = a - (a.d) d. Returns this mass's acceleration.
BR_INLINE rvec3 newtonianAcceleration(BR_IN(rvec3) x, real mass) {
  const real r2 = dot(x, x);
  return -mass / (r2 * sqrt(r2)) * x;
}

BR_NAMESPACE_END

#endif  // BENDRAY_SHARED_KERR_SCHILD_H
