// The observers that carry the camera (docs/physics.md "Moving observers"): each
// 4-velocity unit timelike, against the closed forms of Bardeen, Press & Teukolsky 1972 in
// Boyer-Lindquist terms, and the boost of the tetrad by the camera's velocity.
#include "spacetime/observer.h"
#include "core/error.h"
#include "physics_helpers.h"
#include "spacetime/orbits.h"

#include <gtest/gtest.h>
#include <shared/kerr_schild.h>

#include <cmath>
#include <vector>

using namespace bendray;
using bendray::testing::holeAtOrigin;

namespace {

double dot4(const dmat4& g, const dvec4& a, const dvec4& b) {
  double s = 0;
  for (int mu = 0; mu < 4; ++mu)
    for (int nu = 0; nu < 4; ++nu) s += g[mu][nu] * a[mu] * b[nu];
  return s;
}

ObserverSettings observer(ObserverKind kind, dvec3 velocity = dvec3(0.0)) {
  ObserverSettings o;
  o.kind = kind;
  o.explicitKind = true;
  o.velocity = velocity;
  return o;
}

// Boyer-Lindquist quantities of the hole at the origin with axis +z at Kerr-Schild x.
struct Bl {
  double r, cosTheta, sin2, delta, sigma, bigA;
};
Bl boyerLindquist(const dvec3& x, double m, double a) {
  Bl b;
  b.r = shared::kerrSchildRadius(x, a);
  b.cosTheta = x.z / b.r;
  b.sin2 = 1 - b.cosTheta * b.cosTheta;
  b.delta = b.r * b.r - 2 * m * b.r + a * a;
  b.sigma = b.r * b.r + a * a * b.cosTheta * b.cosTheta;
  b.bigA = (b.r * b.r + a * a) * (b.r * b.r + a * a) - a * a * b.delta * b.sin2;
  return b;
}

// d phi / d tau and d r / d tau of u at x (axis +z): phi = arg(x + i y) at fixed r, theta.
double phiDot(const dvec3& x, const dvec4& u) {
  return (x.x * u.z - x.y * u.y) / (x.x * x.x + x.y * x.y);
}
double rDot(const dvec3& x, double a, const dvec4& u) {
  const double r = shared::kerrSchildRadius(x, a);
  const double sigma = r * r + a * a * x.z * x.z / (r * r);
  const dvec3 grad = dvec3(r * r * x.x, r * r * x.y, (r * r + a * a) * x.z) / (r * sigma);
  return glm::dot(grad, dvec3(u.y, u.z, u.w));
}

const std::vector<dvec3> kPoints = {dvec3(6.0, 2.0, 3.0), dvec3(-2.5, 4.0, -1.5),
                                    dvec3(0.3, -0.2, 5.0), dvec3(3.0, 3.5, 0.0)};

}  // namespace

TEST(Observers, EveryKindIsUnitTimelikeAndItsBoostedTetradOrthonormal) {
  for (double spin : {0.0, 0.6, 0.998}) {
    std::vector<MassSpec> masses = {holeAtOrigin(1.0, spin, dvec3(0, 0, 1))};
    KerrSchildSpacetime st(masses, spin > 0);
    for (const dvec3& x : kPoints)
      for (ObserverKind k : {ObserverKind::Static, ObserverKind::Zamo, ObserverKind::Infall,
                             ObserverKind::Circular}) {
        if (k == ObserverKind::Circular && x.z != 0) continue;
        ObserverSettings o = observer(k, dvec3(0.3, -0.5, 0.6));
        const Tetrad t = observerTetrad(st, x, -x, dvec3(0, 0, 1), o);
        const dmat4 g = st.metric(dvec4(0.0, x));
        EXPECT_NEAR(dot4(g, t.observer, t.observer), -1.0, 1e-12) << spin << " " << int(k);
        const dvec4 e[4] = {t.u, t.right, t.up, t.forward};
        for (int a = 0; a < 4; ++a)
          for (int b = 0; b < 4; ++b)
            EXPECT_NEAR(dot4(g, e[a], e[b]), a != b ? 0.0 : (a == 0 ? -1.0 : 1.0), 1e-12)
                << spin << " kind " << int(k) << " " << a << b;
        EXPECT_GT(t.u.x, 0);  // future pointing
        // The camera moves at |v| relative to the observer: gamma = -g(u, u_obs).
        EXPECT_NEAR(-dot4(g, t.u, t.observer), 1 / std::sqrt(1 - 0.7), 1e-12);
      }
  }
}

// ZAMO: zero angular momentum, no radial motion, angular velocity
// omega = -g_tphi / g_phiphi = 2 M a r / A (Bardeen, Press & Teukolsky 1972, eq. 2.10).
TEST(Observers, ZamoRotatesWithTheFrameDraggingAngularVelocity) {
  const double a = 0.9;
  std::vector<MassSpec> masses = {holeAtOrigin(1.0, a, dvec3(0, 0, 1))};
  KerrSchildSpacetime st(masses, true);
  for (const dvec3& x : kPoints) {
    const dvec4 u = observerVelocity(st, observer(ObserverKind::Zamo), x);
    const Bl b = boyerLindquist(x, 1.0, a);
    EXPECT_NEAR(phiDot(x, u) / u.x, 2 * a * b.r / b.bigA, 1e-12) << x.x;
    EXPECT_NEAR(rDot(x, a, u), 0.0, 1e-12);
    // Lapse alpha = sqrt(Sigma Delta / A) = 1/u^t (u^t_BL = u^t_KS where u^r = 0).
    EXPECT_NEAR(1 / u.x, std::sqrt(b.sigma * b.delta / b.bigA), 1e-12);
    const dmat4 g = st.metric(dvec4(0.0, x));
    EXPECT_NEAR(dot4(g, u, dvec4(0, -x.y, x.x, 0)), 0.0, 1e-12);  // u_phi = 0
  }
  // Schwarzschild: the ZAMO is the static observer.
  std::vector<MassSpec> one = {holeAtOrigin(1.0)};
  KerrSchildSpacetime schw(one, false);
  const dvec4 z = observerVelocity(schw, observer(ObserverKind::Zamo), kPoints[0]);
  const dvec4 s = observerVelocity(schw, observer(ObserverKind::Static), kPoints[0]);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(z[i], s[i], 1e-12);
}

// Keplerian orbits: Omega = +-sqrt(M)/(r^{3/2} +- a sqrt(M)) (eq. 2.16), energy per unit
// mass (eq. 2.12) and the speed relative to the ZAMO (eq. 3.12 ff.):
// v = sqrt(M) (r^2 -+ 2 a sqrt(M r) + a^2) / (sqrt(Delta) (r^{3/2} +- a sqrt(M))).
TEST(Observers, CircularOrbitsMatchBardeenPressTeukolsky) {
  for (double a : {0.0, 0.5, 0.9})
    for (bool retro : {false, true})
      for (double r : {4.5, 7.0, 20.0}) {
        std::vector<MassSpec> masses = {holeAtOrigin(1.0, a, dvec3(0, 0, 1))};
        KerrSchildSpacetime st(masses, a > 0);
        const double phi = 0.7, rho = std::sqrt(r * r + a * a);
        // x + i y = (r + i a) e^{i phi'} on the equator.
        const dvec3 x(r * std::cos(phi) - a * std::sin(phi), r * std::sin(phi) + a * std::cos(phi),
                      0.0);
        ASSERT_NEAR(glm::length(x), rho, 1e-12);
        ObserverSettings o = observer(ObserverKind::Circular);
        o.retrograde = retro;
        const dvec4 u = observerVelocity(st, o, x);
        const double s = retro ? -1 : 1, sq = std::sqrt(r);
        EXPECT_NEAR(phiDot(x, u) / u.x, s / (r * sq + s * a), 1e-12) << a << " " << r;
        EXPECT_NEAR(rDot(x, a, u), 0.0, 1e-12);
        const dmat4 g = st.metric(dvec4(0.0, x));
        const double energy = -dot4(g, u, dvec4(1, 0, 0, 0));
        const double eRef = (r * sq - 2 * sq + s * a) /
                            (std::pow(r, 0.75) * std::sqrt(r * sq - 3 * sq + s * 2 * a));
        EXPECT_NEAR(energy, eRef, 1e-12) << a << " " << r << " " << retro;
        const dvec4 zamo = observerVelocity(st, observer(ObserverKind::Zamo), x);
        const double gamma = -dot4(g, u, zamo);
        const double delta = r * r - 2 * r + a * a;
        const double vRef =
            (r * r - s * 2 * a * sq + a * a) / (std::sqrt(delta) * (r * sq + s * a));
        EXPECT_NEAR(std::sqrt(1 - 1 / (gamma * gamma)), vRef, 1e-10) << a << " " << r;
      }
}

// Radial free fall: relative to the static observer, v = sqrt(2M/r) from rest at
// infinity and v = sqrt((2M/r - 2M/r0)/(1 - 2M/r0)) from rest at r0 (Schwarzschild);
// in Kerr from infinity on the equator u^r = -sqrt(2 M r (r^2 + a^2)) / r^2 (E = 1, L = Q = 0).
TEST(Observers, InfallMatchesTheFreeFallClosedForms) {
  std::vector<MassSpec> one = {holeAtOrigin(1.0)};
  KerrSchildSpacetime schw(one, false);
  for (const dvec3& x : kPoints) {
    const double r = glm::length(x);
    const dmat4 g = schw.metric(dvec4(0.0, x));
    const dvec4 stat = observerVelocity(schw, observer(ObserverKind::Static), x);
    for (double r0 : {0.0, 12.0, 40.0}) {
      ObserverSettings o = observer(ObserverKind::Infall);
      o.infallFrom = r0;
      const dvec4 u = observerVelocity(schw, o, x);
      const double gamma = -dot4(g, u, stat);
      const double v2 = r0 == 0 ? 2 / r : (2 / r - 2 / r0) / (1 - 2 / r0);
      EXPECT_NEAR(1 - 1 / (gamma * gamma), v2, 1e-12) << r << " from " << r0;
      EXPECT_LT(rDot(x, 0, u), 0);
      // Radial: the spatial velocity points at the centre.
      const dvec3 vs(u.y, u.z, u.w);
      EXPECT_NEAR(glm::length(glm::cross(vs, x)), 0.0, 1e-12 * glm::length(vs) * r);
    }
  }
  const double a = 0.9;
  std::vector<MassSpec> masses = {holeAtOrigin(1.0, a, dvec3(0, 0, 1))};
  KerrSchildSpacetime kerr(masses, true);
  for (const dvec3& x : kPoints) {
    const dvec4 u = observerVelocity(kerr, observer(ObserverKind::Infall), x);
    const dmat4 g = kerr.metric(dvec4(0.0, x));
    EXPECT_NEAR(-dot4(g, u, dvec4(1, 0, 0, 0)), 1.0, 1e-12);      // E = 1
    EXPECT_NEAR(dot4(g, u, dvec4(0, -x.y, x.x, 0)), 0.0, 1e-12);  // L = 0
    const Bl b = boyerLindquist(x, 1.0, a);
    // u^r from R(r) = E^2 (r^2+a^2)^2 - Delta (r^2 + a^2 E^2 + Q), Q = 0: Sigma u^r = -sqrt(R).
    const double rr = b.r * b.r + a * a;
    const double big = rr * rr - b.delta * rr;
    EXPECT_NEAR(rDot(x, a, u), -std::sqrt(big) / b.sigma, 1e-12) << x.x;
  }
}

TEST(Observers, ImpossibleObserversAreRefused) {
  std::vector<MassSpec> masses = {holeAtOrigin(1.0, 0.9, dvec3(0, 0, 1))};
  KerrSchildSpacetime st(masses, true);
  // Inside the ergosphere (equator, r = 1.8 < 2): no static observer; the ZAMO exists.
  const dvec3 ergo(1.8, 0.9, 0.0);
  EXPECT_THROW(observerVelocity(st, observer(ObserverKind::Static), ergo), RuntimeError);
  const dvec4 z = observerVelocity(st, observer(ObserverKind::Zamo), ergo);
  EXPECT_NEAR(dot4(st.metric(dvec4(0.0, ergo)), z, z), -1.0, 1e-12);
  // Prograde photon orbit of a = 0.9: r = 1.5578; retrograde 3.9103. At r = 3 the
  // prograde orbit exists and the retrograde one would be faster than light.
  const double r = 3.0, rp = photonOrbitRadius(1.0, 0.9, false);
  ASSERT_GT(rp, r);
  const dvec3 x(r, 0.9, 0.0);
  EXPECT_NO_THROW(observerVelocity(st, observer(ObserverKind::Circular), x));
  ObserverSettings retro = observer(ObserverKind::Circular);
  retro.retrograde = true;
  EXPECT_THROW(observerVelocity(st, retro, x), RuntimeError);
  EXPECT_THROW(observerVelocity(st, observer(ObserverKind::Circular), dvec3(3, 1, 1)),
               RuntimeError);  // off the equator
  ObserverSettings low = observer(ObserverKind::Infall);
  low.infallFrom = 2.5;
  EXPECT_THROW(observerVelocity(st, low, x), RuntimeError);
  EXPECT_THROW(observerTetrad(st, dvec3(6, 0, 0), dvec3(-1, 0, 0), dvec3(0, 0, 1),
                              observer(ObserverKind::Static, dvec3(0.6, 0.8, 0.0))),
               RuntimeError);  // |v| = 1
  NewtonianSpacetime newton(masses);
  EXPECT_THROW(observerVelocity(newton, observer(ObserverKind::Zamo), dvec3(6, 0, 0)),
               RuntimeError);
}
