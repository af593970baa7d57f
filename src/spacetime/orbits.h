// Closed-form orbit radii of a Kerr hole (geometric units, radii in the same unit as M).
#pragma once

#include <shared/emission.h>
#include <shared/kerr_schild.h>

#include <algorithm>
#include <cmath>

namespace bendray {

// Outer horizon r+ = M + sqrt(M^2 - a^2); a = spin * M (kernels/shared/kerr_schild.h,
// the kernels' too).
inline double horizonRadius(double mass, double spin) {
  return shared::kerrHorizonRadius(mass, spin);
}

// Equatorial circular photon orbit (Bardeen, Press & Teukolsky 1972, eq. 2.18):
// r = 2M (1 + cos(2/3 arccos(-+a/M))), upper sign prograde.
inline double photonOrbitRadius(double mass, double spin, bool prograde) {
  const double s = prograde ? -spin : spin;
  return 2.0 * mass * (1.0 + std::cos(2.0 / 3.0 * std::acos(s)));
}

// Innermost stable circular orbit (Bardeen, Press & Teukolsky 1972, eq. 2.21).
inline double iscoRadius(double mass, double spin, bool prograde = true) {
  const double a = spin;
  const double z1 = 1.0 + std::cbrt(1.0 - a * a) * (std::cbrt(1.0 + a) + std::cbrt(1.0 - a));
  const double z2 = std::sqrt(3.0 * a * a + z1 * z1);
  const double root = std::sqrt((3.0 - z1) * (3.0 + z1 + 2.0 * z2));
  return mass * (3.0 + z2 + (prograde ? -root : root));
}

// The equatorial ISCO as a Cartesian (Kerr-Schild) radius rho = sqrt(x^2 + y^2): in the
// equatorial plane of Kerr-Schild coordinates x^2 + y^2 = r^2 + a^2 with r the
// Boyer-Lindquist radius ((x^2 + y^2)/(r^2 + a^2) + z^2/r^2 = 1 at z = 0; Visser,
// "The Kerr spacetime: a brief introduction", arXiv:0706.0622, eq. 21 ff.), a = spin *
// mass. Disks are annuli in rho, so this is where a disk ending at the ISCO begins.
inline double iscoCartesianRadius(double mass, double spin, bool prograde = true) {
  const double r = iscoRadius(mass, spin, prograde), a = spin * mass;
  return std::sqrt(r * r + a * a);
}

// The Boyer-Lindquist radius of an equatorial point at Cartesian (Kerr-Schild) radius rho:
// r = sqrt(rho^2 - a^2), the inverse of iscoCartesianRadius's relation (0 inside rho = a).
inline double equatorialRadius(double rho, double a) {
  return std::sqrt(std::max(0.0, rho * rho - a * a));
}

// The largest Page-Thorne flux (kernels/shared/emission.h pageThorneFlux) of a disk from
// Boyer-Lindquist r0 to rOuter, by golden-section search: F rises from 0 at r0 to one
// maximum and falls as r^-3 (Page & Thorne 1974). spin = orbit * a / M.
inline double pageThorneFluxPeak(double r0, double rOuter, double mass, double spin) {
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = r0, hi = rOuter;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double m1 = hi - phi * (hi - lo), m2 = lo + phi * (hi - lo);
    if (shared::pageThorneFlux(m1, r0, mass, spin) < shared::pageThorneFlux(m2, r0, mass, spin))
      lo = m1;
    else hi = m2;
  }
  return shared::pageThorneFlux(0.5 * (lo + hi), r0, mass, spin);
}

}  // namespace bendray
