// One step of each integrator, templated on the concrete spacetime so the right-hand
// side is inlined. State: GeodesicState (spacetime.h); right-hand side:
// Spacetime::derivatives.
//
//  euler   explicit Euler, order 1 (the seed paper's cheap toggle)
//  rk4     classical Runge-Kutta, order 4
//  gl4     2-stage Gauss-Legendre, implicit, symplectic, order 4 (Hairer, Lubich & Wanner,
//          "Geometric Numerical Integration", 2006, sec. II.1.3), solved by fixed-point
//          iteration to round-off
//  dopri5  Dormand & Prince 1980, RK5(4) with FSAL, the 4th-order dense output of
//          Shampine 1986 (coefficients as in Hairer, Norsett & Wanner, "Solving ODEs I",
//          2nd ed., sec. II.6)
#pragma once

#include "spacetime/spacetime.h"

#include <shared/dopri5.h>

#include <algorithm>
#include <cmath>

namespace bendray {

template <class ST>
GeodesicState evalRhs(const ST& st, const GeodesicState& y) {
  GeodesicState d;
  st.derivatives(y, d);
  return d;
}

// f(y) and H(y): from the right-hand side's own terms where the spacetime gives them
// (KerrSchildSpacetime), else Spacetime::hamiltonian.
template <class ST>
GeodesicState evalRhs(const ST& st, const GeodesicState& y, double& hamiltonian) {
  GeodesicState d;
  if constexpr (requires { st.derivatives(y, d, hamiltonian); }) {
    st.derivatives(y, d, hamiltonian);
  } else {
    st.derivatives(y, d);
    hamiltonian = st.hamiltonian(y);
  }
  return d;
}

template <class ST>
GeodesicState eulerStep(const ST&, const GeodesicState& y, const GeodesicState& k1, double h) {
  return y + h * k1;
}

template <class ST>
GeodesicState rk4Step(const ST& st, const GeodesicState& y, const GeodesicState& k1, double h) {
  const GeodesicState k2 = evalRhs(st, y + (0.5 * h) * k1);
  const GeodesicState k3 = evalRhs(st, y + (0.5 * h) * k2);
  const GeodesicState k4 = evalRhs(st, y + h * k3);
  return y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

// Returns false when the implicit stages do not converge.
template <class ST>
bool gl4Step(const ST& st, const GeodesicState& y, const GeodesicState& k1, double h,
             GeodesicState& out) {
  constexpr double s3 = 1.7320508075688772935;  // sqrt(3)
  constexpr double a11 = 0.25, a12 = 0.25 - s3 / 6.0, a21 = 0.25 + s3 / 6.0, a22 = 0.25;
  GeodesicState ka = k1, kb = k1;
  for (int it = 0; it < 60; ++it) {
    const GeodesicState na = evalRhs(st, y + h * (a11 * ka + a12 * kb));
    const GeodesicState nb = evalRhs(st, y + h * (a21 * ka + a22 * kb));
    double change = 0, scale = 0;
    for (int i = 0; i < 4; ++i) {
      change = std::max({change, std::abs(na.x[i] - ka.x[i]), std::abs(na.p[i] - ka.p[i]),
                         std::abs(nb.x[i] - kb.x[i]), std::abs(nb.p[i] - kb.p[i])});
      scale = std::max({scale, std::abs(na.x[i]), std::abs(na.p[i])});
    }
    ka = na;
    kb = nb;
    if (change <= 4e-16 * scale) {
      out = y + (0.5 * h) * (ka + kb);
      return true;
    }
  }
  out = y + (0.5 * h) * (ka + kb);
  return isFinite(out.x) && isFinite(out.p);
}

// Dormand-Prince 5(4): y5 (propagated), err = y5 - y4, and the stages the dense output
// needs. k1 is f(y); k7 = f(y5) becomes the next step's k1 (FSAL), and h5 = H(y5) comes
// with it (evalRhs with the Hamiltonian). State is GeodesicState for one ray, or a block
// of rays side by side (GeodesicLanes, spacetime/kerr_schild_lanes.h) with Scalar one
// number a ray (LaneScalars).
template <class State, class Scalar>
struct Dopri5Stages {
  State y5, err;
  State k1, k3, k4, k5, k6, k7;
  Scalar h5{};
};
using Dopri5Result = Dopri5Stages<GeodesicState, double>;

// One dopri5 step of affine length h from y, k1 = f(y): rhs(in, out, hamiltonian)
// evaluates f (and H where hamiltonian is not null). Written once for both kinds of
// State: a block of rays runs every ray's operations of the one-ray step in the same
// order (its operators act ray by ray), so each ray's result is the one-ray step's bit
// for bit, and the right-hand sides of rays side by side overlap where one ray's stages
// wait for each other.
template <class State, class Scalar, class Rhs>
[[gnu::always_inline]] inline void dopri5Stages(const Rhs& rhs, const State& y, const State& k1,
                                                const Scalar& h, Dopri5Stages<State, Scalar>& r) {
  // The tableau and the stage combinations: kernels/shared/dopri5.h (the GPU's too).
  State k2;
  r.k1 = k1;
  rhs(shared::dopri5Stage2(y, h, k1), k2, static_cast<Scalar*>(nullptr));
  rhs(shared::dopri5Stage3(y, h, k1, k2), r.k3, static_cast<Scalar*>(nullptr));
  rhs(shared::dopri5Stage4(y, h, k1, k2, r.k3), r.k4, static_cast<Scalar*>(nullptr));
  rhs(shared::dopri5Stage5(y, h, k1, k2, r.k3, r.k4), r.k5, static_cast<Scalar*>(nullptr));
  rhs(shared::dopri5Stage6(y, h, k1, k2, r.k3, r.k4, r.k5), r.k6, static_cast<Scalar*>(nullptr));
  r.y5 = shared::dopri5Solution(y, h, k1, r.k3, r.k4, r.k5, r.k6);
  rhs(r.y5, r.k7, &r.h5);
  r.err = shared::dopri5Error(h, k1, r.k3, r.k4, r.k5, r.k6, r.k7);
}

// dopri5's error norm (shared/dopri5.h dopri5ErrorNorm), the root mean square of err
// (y5 - y4) with positions relative to tolerance * lengthScale (the local length scale)
// and momenta to tolerance * |p| (the larger of |p_t| and the spatial |p| of y, the
// step's start); a non-finite norm is 1e10 (a rejection). The lanes' version
// (dopri5LaneErrorNorms) runs the same operations.
inline double dopri5ErrorNorm(const GeodesicState& err, const GeodesicState& y, double tolerance,
                              double lengthScale) {
  return shared::dopri5ErrorNorm(dvec3(err.x.y, err.x.z, err.x.w), dvec3(err.p.y, err.p.z, err.p.w),
                                 y.p, tolerance, lengthScale);
}

template <class ST>
Dopri5Result dopri5Step(const ST& st, const GeodesicState& y, const GeodesicState& k1, double h) {
  Dopri5Result r;
  const auto rhs = [&st](const GeodesicState& in, GeodesicState& out, double* hamiltonian) {
    if (hamiltonian) out = evalRhs(st, in, *hamiltonian);
    else out = evalRhs(st, in);
  };
  dopri5Stages(rhs, y, k1, h, r);
  return r;
}

// Continuous position along one step, theta in [0, 1]: dopri5's own 4th-order dense
// output, or cubic Hermite interpolation from the end points and velocities for the
// fixed-step methods.
class DenseStep {
 public:
  void setHermite(const GeodesicState& y0, const GeodesicState& f0, const GeodesicState& y1,
                  const GeodesicState& f1, double h);
  void setDopri5(const GeodesicState& y0, const Dopri5Result& r, double h);
  // dopri5's curve from coefficients setDopri5 would compute (c1 = y0; the lockstep
  // tracer's come from kerrSchildStepEndLanes, geodesic/tracer_lanes.h).
  void setDopri5(const GeodesicState& c1, const GeodesicState& c2, const GeodesicState& c3,
                 const GeodesicState& c4, const GeodesicState& c5) {
    dopri_ = true;
    c1_ = c1;
    c2_ = c2;
    c3_ = c3;
    c4_ = c4;
    c5_ = c5;
  }
  dvec3 position(double theta) const;
  GeodesicState state(double theta) const;  // dopri5: dense; hermite: positions only + linear p
  // An upper bound on the distance of the curve on [ta, tb] from its chord, chord =
  // position(tb) - position(ta) (kernels/shared/chord_bound.h).
  double chordDepartureBound(double ta, double tb, const dvec3& chord) const;

 private:
  bool dopri_ = false;
  GeodesicState c1_, c2_, c3_, c4_, c5_;  // dopri5 "rcont" coefficients, or Hermite data
};

}  // namespace bendray
