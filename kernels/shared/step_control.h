// dopri5's step-size control, the same in both renderers: after a rejected step a
// cautious shrink, after an accepted one the PI controller (Gustafsson; Hairer & Wanner
// II.4: Hairer, Norsett & Wanner, "Solving Ordinary Differential Equations I", 2nd ed.,
// sec. II.4, stabilized step size control, DOPRI5's default beta = 0.04):
//   fac = 0.9 err^-alpha errPrev^beta,  alpha = 0.2 - 0.75 beta,
// with one log and one exp (each backend takes them in its own precision: the kernels
// in float, which GLSL has for log and exp), the factor held in [0.2, 10] (in [0.2, 1]
// right after a rejection). The next step is kept as a length relative to the local
// scale (a Sundman-type time transformation, Hairer, Lubich & Wanner 2006, sec. VIII.2),
// never longer than the distance to the nearest mass.
#ifndef BENDRAY_SHARED_STEP_CONTROL_H
#define BENDRAY_SHARED_STEP_CONTROL_H

#include "shared/compat.h"

BR_NAMESPACE_BEGIN

BR_CONST real kControlBeta = R(0.04);
BR_CONST real kControlAlpha = R(0.2) - R(0.75) * kControlBeta;
// The smallest error norm the controller takes the log of, and the previous norm it
// starts from.
BR_CONST real kControlErrorFloor = R(1e-10);
BR_CONST real kControlFirstErrorNorm = R(1e-4);

// The factor a rejected step (error norm err > 1) is shortened by: ~ err^(-1/8), at
// least 0.2.
BR_INLINE real rejectedStepFactor(real err) { return max(R(0.2), R(0.9) / sqrt(sqrt(sqrt(err)))); }

// The argument of the controller's log for an accepted step's error norm err.
BR_INLINE real controlErrorNorm(real err) { return max(err, kControlErrorFloor); }

// The exponent of fac = 0.9 exp(-alpha log err + beta log errPrev).
BR_INLINE real controlExponent(real logErr, real logErrPrev) {
  return -kControlAlpha * logErr + kControlBeta * logErrPrev;
}

// fac from exp(controlExponent(...)), held in [0.2, 10] (in [0.2, 1] after a rejection).
BR_INLINE real acceptedStepFactor(real expOfExponent, bool lastRejected) {
  return clamp(R(0.9) * expOfExponent, R(0.2), lastRejected ? R(1.0) : R(10.0));
}

// The next step's coordinate length relative to the local length scale: h fac times the
// speed |dx/dlambda|, over the scale, at most 1.
BR_INLINE real nextRelativeStep(real h, real fac, real speed, real scale) {
  return min(h * fac * speed / scale, R(1.0));
}

BR_NAMESPACE_END

#endif  // BENDRAY_SHARED_STEP_CONTROL_H
