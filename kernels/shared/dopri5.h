// The Dormand-Prince 5(4) step both renderers take (Dormand & Prince 1980, "A family of
// embedded Runge-Kutta formulae", J. Comput. Appl. Math. 6(1); coefficients as in Hairer,
// Norsett & Wanner, "Solving Ordinary Differential Equations I", 2nd ed., sec. II.5,
// table 5.2): its tableau, the combination of earlier stages each stage starts from, the
// 5th-order result, the embedded error estimate y5 - y4 (FSAL: the seventh stage is
// f(y5), the next step's first), the error norm, and the 4th-order dense output of
// Shampine 1986 (Hairer, Norsett & Wanner, sec. II.6, code DOPRI5).
//
// The combinations are written for any state (compat.h, BR_STATE_TEMPLATE): a
// GeodesicState or a block of rays in C++ (geodesic/integrators.h dopri5Stages), one
// rvec4 at a time in GLSL (kernels/geodesic.glsl dopri5Step). Each is evaluated left to
// right, each coefficient times its stage, y + h * (sum); the step is scaled first in the
// second stage, (h a21) k1. The lanes (src/geodesic/dopri5_lanes.cpp) run the same
// operations from the same constants.
#ifndef BENDRAY_SHARED_DOPRI5_H
#define BENDRAY_SHARED_DOPRI5_H

#include "shared/compat.h"

BR_NAMESPACE_BEGIN

// Butcher tableau a_ij (row i: the stage; Hairer, Norsett & Wanner, table 5.2).
BR_CONST real kDp21 = R(1.0) / R(5.0);
BR_CONST real kDp31 = R(3.0) / R(40.0), kDp32 = R(9.0) / R(40.0);
BR_CONST real kDp41 = R(44.0) / R(45.0), kDp42 = R(-56.0) / R(15.0), kDp43 = R(32.0) / R(9.0);
BR_CONST real kDp51 = R(19372.0) / R(6561.0), kDp52 = R(-25360.0) / R(2187.0),
              kDp53 = R(64448.0) / R(6561.0), kDp54 = R(-212.0) / R(729.0);
BR_CONST real kDp61 = R(9017.0) / R(3168.0), kDp62 = R(-355.0) / R(33.0),
              kDp63 = R(46732.0) / R(5247.0), kDp64 = R(49.0) / R(176.0),
              kDp65 = R(-5103.0) / R(18656.0);
// 5th-order weights b_i (b_2 = 0); also row 7 of the tableau (FSAL).
BR_CONST real kDpB1 = R(35.0) / R(384.0), kDpB3 = R(500.0) / R(1113.0), kDpB4 = R(125.0) / R(192.0),
              kDpB5 = R(-2187.0) / R(6784.0), kDpB6 = R(11.0) / R(84.0);
// Error weights e_i = b_i - b*_i (the 4th-order b*), so that err = y5 - y4 (e_2 = 0).
BR_CONST real kDpE1 = R(71.0) / R(57600.0), kDpE3 = R(-71.0) / R(16695.0),
              kDpE4 = R(71.0) / R(1920.0), kDpE5 = R(-17253.0) / R(339200.0),
              kDpE6 = R(22.0) / R(525.0), kDpE7 = R(-1.0) / R(40.0);
// Dense output d_i (Shampine 1986; Hairer, Norsett & Wanner, sec. II.6, DOPRI5's d1..d7,
// d_2 = 0).
BR_CONST real kDpD1 = R(-12715105075.0) / R(11282082432.0),
              kDpD3 = R(87487479700.0) / R(32700410799.0),
              kDpD4 = R(-10690763975.0) / R(1880347072.0),
              kDpD5 = R(701980252875.0) / R(199316789632.0),
              kDpD6 = R(-1453857185.0) / R(822651844.0), kDpD7 = R(69997945.0) / R(29380423.0);

// Inputs of stages 2..6, from y and the stages before.
BR_STATE_TEMPLATE
BR_INLINE BrState dopri5Stage2(BR_IN(BrState) y, BR_IN(BrScalar) h, BR_IN(BrState) k1) {
  return y + (h * kDp21) * k1;
}
BR_STATE_TEMPLATE
BR_INLINE BrState dopri5Stage3(BR_IN(BrState) y, BR_IN(BrScalar) h, BR_IN(BrState) k1,
                               BR_IN(BrState) k2) {
  return y + h * (kDp31 * k1 + kDp32 * k2);
}
BR_STATE_TEMPLATE
BR_INLINE BrState dopri5Stage4(BR_IN(BrState) y, BR_IN(BrScalar) h, BR_IN(BrState) k1,
                               BR_IN(BrState) k2, BR_IN(BrState) k3) {
  return y + h * (kDp41 * k1 + kDp42 * k2 + kDp43 * k3);
}
BR_STATE_TEMPLATE
BR_INLINE BrState dopri5Stage5(BR_IN(BrState) y, BR_IN(BrScalar) h, BR_IN(BrState) k1,
                               BR_IN(BrState) k2, BR_IN(BrState) k3, BR_IN(BrState) k4) {
  return y + h * (kDp51 * k1 + kDp52 * k2 + kDp53 * k3 + kDp54 * k4);
}
BR_STATE_TEMPLATE
BR_INLINE BrState dopri5Stage6(BR_IN(BrState) y, BR_IN(BrScalar) h, BR_IN(BrState) k1,
                               BR_IN(BrState) k2, BR_IN(BrState) k3, BR_IN(BrState) k4,
                               BR_IN(BrState) k5) {
  return y + h * (kDp61 * k1 + kDp62 * k2 + kDp63 * k3 + kDp64 * k4 + kDp65 * k5);
}
// The 5th-order result y5 (the propagated solution, local extrapolation).
BR_STATE_TEMPLATE
BR_INLINE BrState dopri5Solution(BR_IN(BrState) y, BR_IN(BrScalar) h, BR_IN(BrState) k1,
                                 BR_IN(BrState) k3, BR_IN(BrState) k4, BR_IN(BrState) k5,
                                 BR_IN(BrState) k6) {
  return y + h * (kDpB1 * k1 + kDpB3 * k3 + kDpB4 * k4 + kDpB5 * k5 + kDpB6 * k6);
}
// The embedded error estimate y5 - y4, k7 = f(y5).
BR_STATE_TEMPLATE
BR_INLINE BrState dopri5Error(BR_IN(BrScalar) h, BR_IN(BrState) k1, BR_IN(BrState) k3,
                              BR_IN(BrState) k4, BR_IN(BrState) k5, BR_IN(BrState) k6,
                              BR_IN(BrState) k7) {
  return h * (kDpE1 * k1 + kDpE3 * k3 + kDpE4 * k4 + kDpE5 * k5 + kDpE6 * k6 + kDpE7 * k7);
}

// Dense output, the "rcont" coefficients of DOPRI5 (Hairer, Norsett & Wanner, sec. II.6):
// c1 = y0, then c2..c5 from the step's end and stages.
BR_STATE_TEMPLATE
BR_INLINE BrState dopri5DenseC2(BR_IN(BrState) y0, BR_IN(BrState) y5) { return y5 + R(-1.0) * y0; }
BR_STATE_TEMPLATE
BR_INLINE BrState dopri5DenseC3(BR_IN(BrScalar) h, BR_IN(BrState) k1, BR_IN(BrState) c2) {
  return h * k1 + R(-1.0) * c2;
}
BR_STATE_TEMPLATE
BR_INLINE BrState dopri5DenseC4(BR_IN(BrScalar) h, BR_IN(BrState) k7, BR_IN(BrState) c2,
                                BR_IN(BrState) c3) {
  return c2 + (-h) * k7 + R(-1.0) * c3;
}
BR_STATE_TEMPLATE
BR_INLINE BrState dopri5DenseC5(BR_IN(BrScalar) h, BR_IN(BrState) k1, BR_IN(BrState) k3,
                                BR_IN(BrState) k4, BR_IN(BrState) k5, BR_IN(BrState) k6,
                                BR_IN(BrState) k7) {
  return h * (kDpD1 * k1 + kDpD3 * k3 + kDpD4 * k4 + kDpD5 * k5 + kDpD6 * k6 + kDpD7 * k7);
}
// The state at theta in [0, 1] of the step: c1 + t (c2 + u (c3 + t (c4 + u c5))), u = 1 - t.
BR_STATE_TEMPLATE
BR_INLINE BrState dopri5Dense(BR_IN(BrState) c1, BR_IN(BrState) c2, BR_IN(BrState) c3,
                              BR_IN(BrState) c4, BR_IN(BrState) c5, BR_IN(BrScalar) theta) {
  const BrScalar u = R(1.0) - theta;
  return c1 + theta * (c2 + u * (c3 + theta * (c4 + u * c5)));
}

// The error norm of a step: the root mean square of err = y5 - y4 over the spatial
// position (ex) and momentum (ep) components, positions relative to tolerance *
// lengthScale (the local length scale) and momenta to tolerance * |p| (the larger of
// |p_t| and the spatial |p| of p0, the step's start momentum); a non-finite norm is 1e10
// (a rejection). The components are summed in order, position then momentum.
BR_INLINE real dopri5ErrorNorm(BR_IN(rvec3) ex, BR_IN(rvec3) ep, BR_IN(rvec4) p0, real tolerance,
                               real lengthScale) {
  const real sx = tolerance * lengthScale;
  const real sp = tolerance * max(abs(p0.x), length(rvec3(p0.y, p0.z, p0.w)));
  real e2 = R(0.0);
  for (int i = 0; i < 3; ++i) {
    e2 += (ex[i] / sx) * (ex[i] / sx);
    e2 += (ep[i] / sp) * (ep[i] / sp);
  }
  const real norm = sqrt(e2 / R(6.0));
  return isFiniteReal(norm) ? norm : R(1e10);
}

BR_NAMESPACE_END

#endif  // BENDRAY_SHARED_DOPRI5_H
