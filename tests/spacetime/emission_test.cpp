// Light from matter (kernels/shared/emission.h, cie.h) against references computed
// another way: the Page-Thorne flux against its defining integral over the orbits'
// energy and angular momentum, its luminosity against the binding energy at the ISCO,
// the orbit's 4-velocity against the Boyer-Lindquist closed form, and the blackbody's
// chromaticity against CIE illuminant A.
#include "spacetime/orbits.h"

#include <gtest/gtest.h>
#include <shared/cie.h>
#include <shared/emission.h>

#include <cmath>
#include <functional>

using namespace bendray;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Specific energy, angular momentum and angular velocity of prograde circular equatorial
// orbits in Boyer-Lindquist terms (Bardeen, Press & Teukolsky 1972, eqs. 2.12, 2.13,
// 2.16), a retrograde orbit being the prograde one of spin -a; M = 1.
struct Orbit {
  double e, l, omega;
};
Orbit circularOrbit(double r, double a) {
  const double sr = std::sqrt(r), r34 = std::pow(r, 0.75);
  const double den = r34 * std::sqrt(r * sr - 3.0 * sr + 2.0 * a);
  return {(r * sr - 2.0 * sr + a) / den, (r * r - 2.0 * a * sr + a * a) / den, 1.0 / (r * sr + a)};
}

// Simpson's rule with n (even) intervals.
double simpson(const std::function<double(double)>& f, double lo, double hi, int n) {
  const double h = (hi - lo) / n;
  double sum = f(lo) + f(hi);
  for (int i = 1; i < n; ++i) sum += (i % 2 ? 4.0 : 2.0) * f(lo + i * h);
  return sum * h / 3.0;
}

// Page & Thorne 1974, eq. 12 (per unit rest mass, Mdot = 1):
//   F = (1 / 4 pi r) (-Omega_,r) / (E - Omega L)^2 int_{r0}^{r} (E - Omega L) L_,r dr.
double fluxFromDefinition(double r, double r0, double a) {
  const auto d = [a](double x, auto field) {
    const double h = 1e-5 * x;
    return (field(circularOrbit(x + h, a)) - field(circularOrbit(x - h, a))) / (2.0 * h);
  };
  const auto lOf = [](const Orbit& o) { return o.l; };
  const auto omegaOf = [](const Orbit& o) { return o.omega; };
  const double integral = simpson(
      [&](double x) {
        const Orbit o = circularOrbit(x, a);
        return (o.e - o.omega * o.l) * d(x, lOf);
      },
      r0, r, 4000);
  const Orbit o = circularOrbit(r, a);
  const double w = o.e - o.omega * o.l;
  return -d(r, omegaOf) / (w * w) * integral / (4.0 * kPi * r);
}

}  // namespace

TEST(Emission, PageThorneFluxMatchesItsDefiningIntegral) {
  for (const double a : {0.0, 0.5, 0.9, 0.998, -0.7}) {
    const double r0 = iscoRadius(1.0, std::abs(a), a >= 0);
    for (const double r : {1.05 * r0, 1.5 * r0, 3.0 * r0, 40.0}) {
      const double closed = shared::pageThorneFlux(r, r0, 1.0, a);
      const double reference = fluxFromDefinition(r, r0, a);
      EXPECT_NEAR(closed, reference, 1e-6 * std::abs(reference)) << "a* " << a << " r " << r;
    }
  }
}

TEST(Emission, PageThorneFluxIsZeroAtTheInnerEdgeAndNewtonianFarOut) {
  const double r0 = iscoRadius(1.0, 0.9, true);
  EXPECT_EQ(shared::pageThorneFlux(r0, r0, 1.0, 0.9), 0.0);
  EXPECT_EQ(shared::pageThorneFlux(0.9 * r0, r0, 1.0, 0.9), 0.0);
  // Far out the Newtonian thin disk, 3 M Mdot / (8 pi r^3) (Shakura & Sunyaev 1973), to
  // relative order (r0 / r)^{1/2} and a* ln(r / r0) (M / r)^{1/2}: 3e-5 at r = 1e10 M.
  const double r = 1e10;
  const double newtonian = 3.0 / (8.0 * kPi * r * r * r);
  EXPECT_NEAR(shared::pageThorneFlux(r, r0, 1.0, 0.9), newtonian, 5e-4 * newtonian);
}

// The disk radiates the binding energy of the ISCO (Page & Thorne 1974, eq. 34 with
// zero torque at the inner edge): int_{r_isco}^inf 2 F E 2 pi r dr = 1 - E_isco per
// unit accreted rest mass.
TEST(Emission, PageThorneLuminosityIsTheBindingEnergyAtTheIsco) {
  for (const double a : {0.0, 0.9, -0.5}) {
    const double r0 = iscoRadius(1.0, std::abs(a), a >= 0);
    // In u = ln r, dr = r du, over [r0, R]; the rest is 3 / (2 R) to order (r0 / R)^{1/2}.
    const double big = 1e8;
    const double luminosity = simpson(
        [&](double u) {
          const double r = std::exp(u);
          return 4.0 * kPi * r * shared::pageThorneFlux(r, r0, 1.0, a) * circularOrbit(r, a).e * r;
        },
        std::log(r0), std::log(big), 200000);
    const double tail = 1.5 / big - std::sqrt(r0) * std::pow(big, -1.5);
    const double binding = 1.0 - circularOrbit(r0, a).e;
    EXPECT_NEAR(luminosity + tail, binding, 2e-6) << "a* " << a;
  }
}

TEST(Emission, PageThorneFluxPeakIsTheMaximumOverTheDisk) {
  const double r0 = iscoRadius(1.0, 0.9, true);
  const double peak = pageThorneFluxPeak(r0, 20.0, 1.0, 0.9);
  double scanned = 0;
  for (int i = 1; i < 20000; ++i)
    scanned =
        std::max(scanned, shared::pageThorneFlux(r0 + (20.0 - r0) * i / 20000.0, r0, 1.0, 0.9));
  EXPECT_GE(peak, scanned * (1 - 1e-12));
  EXPECT_NEAR(peak, scanned, 1e-7 * peak);
}

// u^t of a circular orbit in Kerr-Schild terms equals Boyer-Lindquist's
// u^t = 1 / (r^{3/4} sqrt(r^{3/2} - 3 M r^{1/2} + 2 a M^{1/2})) (r^{3/2} + a M^{1/2}):
// the two times differ by a function of r alone.
TEST(Emission, CircularOrbitUtMatchesBoyerLindquist) {
  for (const double a : {0.0, 0.6, 0.95}) {
    for (const double orbit : {1.0, -1.0}) {
      for (const double r : {iscoRadius(1.0, a, orbit > 0), 8.0, 30.0}) {
        for (const double phi : {0.0, 1.0, 4.0}) {
          // Equatorial point at Boyer-Lindquist r: x + i y = (r - i a) e^{i phi}.
          const shared::rvec3 x(r * std::cos(phi) + a * std::sin(phi),
                                r * std::sin(phi) - a * std::cos(phi), 0.0);
          const double omega = shared::keplerianOmega(r, 1.0, a, orbit);
          const double sa = orbit * a, sr = std::sqrt(r);
          const double reference =
              (r * sr + sa) / (std::pow(r, 0.75) * std::sqrt(r * sr - 3.0 * sr + 2.0 * sa));
          EXPECT_NEAR(shared::circularOrbitUt(x, 1.0, a, omega), reference, 1e-12 * reference)
              << "a " << a << " orbit " << orbit << " r " << r << " phi " << phi;
        }
      }
    }
  }
}

// The matter of a disk seen by a static observer at infinity along its spin axis: a
// photon reaching the axis has L_z = 0, so p.u = u^t p_t and g = 1 / u^t, the closed form
// sqrt(1 - 3M/r + 2 a sqrt(M) / r^{3/2}) / (1 + a sqrt(M) / r^{3/2}).
TEST(Emission, DiskRedshiftOfAPhotonWithoutAngularMomentumIsTheFaceOnClosedForm) {
  const double a = 0.9, r = 7.0;
  const shared::rvec3 x(r, -a, 0.0);  // phi = 0
  // A photon with p_t = -1 and L_z = x p_y - y p_x = 0 (radial in the equatorial plane
  // plus vertical).
  const shared::rvec3 p = shared::rvec3(x.x, x.y, 0.0) * 0.3 + shared::rvec3(0, 0, 0.8);
  const double g =
      shared::redshiftFactor(1.0, 1.0, shared::diskMatterMomentumDot(x, -1.0, p, 1.0, a, 1), -1.0);
  const double s = std::pow(r, -1.5);
  EXPECT_NEAR(g, std::sqrt(1.0 - 3.0 / r + 2.0 * a * s) / (1.0 + a * s), 1e-14);
}

// CIE standard illuminant A is a Planckian radiator at 2856 K (c2 = 1.4388e-2 m K), of
// chromaticity x = 0.44758, y = 0.40745 for the 1931 observer (CIE 015:2004, Table T.3);
// the Planckian locus at 6500 K is near (0.3135, 0.3237).
TEST(Emission, BlackbodyChromaticityMatchesCieIlluminantA) {
  const auto chroma = [](double kelvin) {
    const shared::fvec3 c = shared::blackbodyXyz(kelvin);
    const double sum = c.x + c.y + c.z;
    return std::pair{c.x / sum, c.y / sum};
  };
  const auto [xa, ya] = chroma(2856.0 * 14387.77 / 14388.0);
  EXPECT_NEAR(xa, 0.44758, 2e-4);
  EXPECT_NEAR(ya, 0.40745, 2e-4);
  const auto [x65, y65] = chroma(6500.0);
  EXPECT_NEAR(x65, 0.3135, 5e-4);
  EXPECT_NEAR(y65, 0.3237, 5e-4);
}

TEST(Emission, BlackbodyColorHasUnitLuminanceAtItsReferenceAndBluesWithG) {
  for (const double t : {1500.0, 4000.0, 10000.0}) {
    const shared::fvec3 c = shared::blackbodyColor(t, t);
    // Rec. 709 luminance of linear sRGB (IEC 61966-2-1).
    EXPECT_NEAR(0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z, 1.0, 2e-4) << t;
  }
  const shared::fvec3 warm = shared::blackbodyColor(3000.0, 6000.0);
  const shared::fvec3 hot = shared::blackbodyColor(12000.0, 6000.0);
  EXPECT_GT(warm.x, warm.z);
  EXPECT_LT(hot.x, hot.z);
  // Luminance grows with temperature: a blueshifted emitter is brighter.
  EXPECT_GT(hot.y, 1.0);
  EXPECT_LT(warm.y, 1.0);
}
