// Shared helpers for the physics tests: analytic references and ray set-up.
#pragma once

#include "spacetime/spacetime.h"

#include <algorithm>
#include <cmath>

namespace bendray::testing {

inline MassSpec holeAtOrigin(double mass = 1.0, double spin = 0.0, dvec3 axis = {0, 0, 1}) {
  MassSpec m;
  m.position = dvec3(0.0);
  m.mass = mass;
  m.spin = spin;
  m.axis = axis;
  return m;
}

// A backward-traced state with p_t = 1 at position x moving along unit d, null: solves
// H(lambda d) = 0 for the spatial covariant momentum p = lambda d (largest root).
inline GeodesicState nullState(const Spacetime& st, const dvec3& x, const dvec3& d) {
  GeodesicState s;
  s.x = dvec4(0.0, x);
  if (st.isNewtonian()) {
    s.p = dvec4(0.0, glm::normalize(d));
    return s;
  }
  // H is quadratic in lambda: H(l) = A l^2 + B l + C with pt fixed.
  auto h = [&](double lam) {
    GeodesicState t = s;
    t.p = dvec4(1.0, lam * d);
    return st.hamiltonian(t);
  };
  const double c = h(0), hp = h(1), hm = h(-1);
  const double a = 0.5 * (hp + hm) - c, b = 0.5 * (hp - hm);
  const double lam = (-b + std::sqrt(b * b - 4 * a * c)) / (2 * a);
  s.p = dvec4(1.0, lam * d);
  return s;
}

// Exact Schwarzschild deflection (Darwin 1959) for impact parameter b:
// docs/physics.md "Reference formulas".
inline double darwinDeflection(double mass, double b) {
  // Roots of 2M u^3 - u^2 + 1/b^2 = 0 (trigonometric method for three real roots).
  const double a3 = 2 * mass, a2 = -1.0, a0 = 1.0 / (b * b);
  const double p = -a2 * a2 / (3 * a3 * a3);
  const double q = (2 * a2 * a2 * a2) / (27 * a3 * a3 * a3) + a0 / a3;
  const double shift = -a2 / (3 * a3);
  const double rr = 2 * std::sqrt(-p / 3);
  const double phi = std::acos(3 * q / (p * rr)) / 3;
  double u[3];
  for (int k = 0; k < 3; ++k) u[k] = rr * std::cos(phi - 2 * M_PI * k / 3) + shift;
  std::sort(u, u + 3);
  const double u1 = u[0], u2 = u[1], u3 = u[2];
  const double m = (u2 - u1) / (u3 - u1);
  const double phi0 = std::asin(std::sqrt(-u1 / (u2 - u1)));
  const double k = std::sqrt(m);
  return 2 * std::sqrt(2 / (mass * (u3 - u1))) * (std::comp_ellint_1(k) - std::ellint_1(k, phi0)) -
         M_PI;
}

}  // namespace bendray::testing
