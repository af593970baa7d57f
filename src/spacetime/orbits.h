// Closed-form orbit radii of a Kerr hole (geometric units, radii in the same unit as M).
#pragma once

#include <shared/kerr_schild.h>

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

}  // namespace bendray
