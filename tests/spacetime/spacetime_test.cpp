// Spacetime tests: analytic vs automatic derivatives, limits, tetrads.
#include "core/error.h"
#include "physics_helpers.h"
#include "spacetime/kerr_schild_lanes.h"
#include "spacetime/metric_spacetime.h"
#include "spacetime/observer.h"
#include "spacetime/orbits.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <utility>
#include <vector>

using namespace bendray;
using bendray::testing::holeAtOrigin;

namespace {

double maxRelDiff(const GeodesicState& a, const GeodesicState& b) {
  double scale = 0, diff = 0;
  for (int i = 0; i < 4; ++i) {
    scale = std::max({scale, std::abs(a.x[i]), std::abs(a.p[i])});
    diff = std::max({diff, std::abs(a.x[i] - b.x[i]), std::abs(a.p[i] - b.p[i])});
  }
  return diff / scale;
}

GeodesicState randomState(std::mt19937& rng, double rMin, double rMax) {
  std::uniform_real_distribution<double> u(-1, 1), rad(rMin, rMax);
  dvec3 dir;
  do dir = dvec3(u(rng), u(rng), u(rng));
  while (glm::length(dir) < 0.1 || glm::length(dir) > 1);
  GeodesicState s;
  s.x = dvec4(u(rng), rad(rng) * glm::normalize(dir));
  s.p = dvec4(0.3 + std::abs(u(rng)), u(rng), u(rng), u(rng));
  return s;
}

}  // namespace

TEST(Spacetime, AnalyticKerrDerivativesMatchAutomaticDifferentiation) {
  std::mt19937 rng(7);
  for (double spin : {0.0, 0.5, 0.9, 0.999}) {
    for (dvec3 axis : {dvec3(0, 0, 1), dvec3(0, 1, 0), glm::normalize(dvec3(1, -2, 0.5))}) {
      std::vector<MassSpec> masses = {holeAtOrigin(1.3, spin, axis)};
      masses[0].position = dvec3(0.5, -0.25, 2.0);
      KerrSchildSpacetime analytic(masses, true);
      MetricSpacetime generic(kerrSchildMetricFunction(masses, true), ModelKind::Kerr, masses);
      for (int k = 0; k < 50; ++k) {
        GeodesicState s = randomState(rng, 3.0, 40.0);
        s.x += dvec4(0.0, masses[0].position);
        GeodesicState da, dg;
        analytic.derivatives(s, da);
        generic.derivatives(s, dg);
        ASSERT_LT(maxRelDiff(da, dg), 1e-12) << "spin " << spin << " sample " << k;
        ASSERT_NEAR(analytic.hamiltonian(s), generic.hamiltonian(s), 1e-12 * glm::dot(s.p, s.p));
      }
    }
  }
}

TEST(Spacetime, KerrRightHandSideMatchesAutomaticDifferentiationCloseToTheHole) {
  // Where the terms of the Kerr right-hand side are largest and its simplifications
  // (f = 2 M r / d with d = 2 r^2 - rho^2 + a^2, from the defining equation of r) matter
  // most: from just outside the horizon to r = 3, near the equatorial plane (the disk) and
  // near the axis, against the metric differentiated automatically. An f or a gradient
  // off by a term of relative size 1e-10 fails this.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1), unit(0, 1);
  for (double spin : {0.5, 0.9, 0.999}) {
    std::vector<MassSpec> masses = {holeAtOrigin(1.0, spin, glm::normalize(dvec3(0.3, 1, -0.2)))};
    KerrSchildSpacetime analytic(masses, true);
    MetricSpacetime generic(kerrSchildMetricFunction(masses, true), ModelKind::Kerr, masses);
    const Frame frame = Frame::fromAxis(masses[0].axis);
    const double rPlus = 1.0 + std::sqrt(1.0 - spin * spin);
    for (int k = 0; k < 300; ++k) {
      // Boyer-Lindquist-like r in (r+ + 0.05, 3), polar angle near the plane, the axis, or
      // anywhere.
      const double r = rPlus + 0.05 + (3.0 - rPlus - 0.05) * unit(rng);
      const double cosTheta = k % 3 == 0   ? 1e-3 * u(rng)
                              : k % 3 == 1 ? std::copysign(1 - 1e-3 * unit(rng), u(rng))
                                           : u(rng);
      const double sinTheta = std::sqrt(1 - cosTheta * cosTheta), phi = 3.2 * u(rng);
      const double a = spin;
      const dvec3 local(std::sqrt(r * r + a * a) * sinTheta * std::cos(phi),
                        std::sqrt(r * r + a * a) * sinTheta * std::sin(phi), r * cosTheta);
      GeodesicState s;
      s.x = dvec4(u(rng), frame.toWorld(local));
      s.p = dvec4(-1.0 + 0.2 * u(rng), 3 * u(rng), 3 * u(rng), 3 * u(rng));
      ASSERT_NEAR(analytic.massRadius(0, dvec3(s.x.y, s.x.z, s.x.w)), r, 1e-12);
      GeodesicState da, dg;
      analytic.derivatives(s, da);
      generic.derivatives(s, dg);
      ASSERT_LT(maxRelDiff(da, dg), 1e-11) << "spin " << spin << " sample " << k << " r " << r;
    }
  }
}

TEST(Spacetime, KerrSchildHamiltonianFromTheRightHandSideEqualsTheHamiltonian) {
  // The tracer takes H at the end of a step from the right-hand side evaluated there
  // (KerrSchildSpacetime::derivatives with the Hamiltonian): the same derivatives bit for
  // bit, and H equal to hamiltonian() to rounding, for one hole and two.
  std::mt19937 rng(5);
  std::vector<MassSpec> two = {holeAtOrigin(1.0, 0.9, glm::normalize(dvec3(0.1, 1, 0.2))),
                               holeAtOrigin(0.5, 0.0)};
  two[1].position = dvec3(8, -3, 1);
  for (const std::vector<MassSpec>& masses : {std::vector<MassSpec>{two[0]}, two}) {
    for (bool withSpin : {true, false}) {
      KerrSchildSpacetime st(masses, withSpin);
      for (int k = 0; k < 200; ++k) {
        const GeodesicState s = randomState(rng, 2.0, 60.0);
        GeodesicState d1, d2;
        double h = 0;
        st.derivatives(s, d1);
        st.derivatives(s, d2, h);
        for (int i = 0; i < 4; ++i) {
          ASSERT_EQ(d1.x[i], d2.x[i]);
          ASSERT_EQ(d1.p[i], d2.p[i]);
        }
        ASSERT_NEAR(h, st.hamiltonian(s), 1e-14 * glm::dot(s.p, s.p)) << k;
      }
    }
  }
}

namespace bendray {
// kerr_lanes_baseline.cpp: the same source built for the baseline target alone.
void kerrSchildDerivativesLanesBaseline(const KerrSchildSpacetime& st, const GeodesicLanes& s,
                                        GeodesicLanes& ds, LaneScalars& hamiltonian);
// kerr_lanes_avx2.cpp: the same source built for AVX2 alone.
void kerrSchildDerivativesLanesAvx2(const KerrSchildSpacetime& st, const GeodesicLanes& s,
                                    GeodesicLanes& ds, LaneScalars& hamiltonian);
}  // namespace bendray

TEST(Spacetime, KerrRightHandSideOverLanesEqualsTheOneRayRightHandSideBitForBit) {
  // The lockstep tracer's right-hand side (kerrSchildDerivativesLanes, kKerrLanes rays
  // side by side) gives each lane exactly KerrSchildSpacetime::derivatives with the
  // Hamiltonian, from just outside the horizon to r = 60, on a tilted spin axis, a = 0.9,
  // 0.999 and 0 (the Schwarzschild term); and a lane's result does not depend on its
  // neighbours (the same ray in every lane). The clone the dispatcher picks here (AVX-512
  // or AVX2 where the CPU has them), the AVX2 build (where the CPU has AVX2) and the
  // baseline build are checked.
  using Lanes =
      void (*)(const KerrSchildSpacetime&, const GeodesicLanes&, GeodesicLanes&, LaneScalars&);
  std::vector<std::pair<Lanes, const char*>> builds = {
      {&kerrSchildDerivativesLanes, "dispatched clone"},
      {&kerrSchildDerivativesLanesBaseline, "baseline build"}};
  if (__builtin_cpu_supports("avx2"))
    builds.emplace_back(&kerrSchildDerivativesLanesAvx2, "AVX2 build");
  for (const auto& [lanesRhs, build] : builds) {
    SCOPED_TRACE(build);
    std::mt19937 rng(17);
    for (const double spin : {0.9, 0.999, 0.0}) {
      const std::vector<MassSpec> hole = {
          holeAtOrigin(1.0, spin, glm::normalize(dvec3(0.1, 1, 0.2)))};
      const KerrSchildSpacetime st(hole, spin > 0);
      ASSERT_TRUE(kerrLanesSupported(st));
      const double rPlus = 1.0 + std::sqrt(1.0 - spin * spin);
      for (int k = 0; k < 200; ++k) {
        GeodesicLanes in, out;
        LaneScalars h;
        GeodesicState one[kKerrLanes];
        for (int l = 0; l < kKerrLanes; ++l) {
          one[l] = randomState(rng, rPlus + 0.05, k % 2 ? 3.0 : 60.0);
          in.setLane(l, one[l]);
        }
        lanesRhs(st, in, out, h);
        GeodesicLanes same, sameOut;
        LaneScalars sameH;
        for (int l = 0; l < kKerrLanes; ++l) same.setLane(l, one[0]);
        lanesRhs(st, same, sameOut, sameH);
        for (int l = 0; l < kKerrLanes; ++l) {
          GeodesicState d;
          double hOne = 0;
          st.derivatives(one[l], d, hOne);
          const GeodesicState lane = out.lane(l);
          ASSERT_EQ(std::memcmp(&lane, &d, sizeof d), 0)
              << "spin " << spin << " sample " << k << " lane " << l;
          ASSERT_EQ(std::memcmp(&h.v[l], &hOne, sizeof hOne), 0)
              << "spin " << spin << " sample " << k << " lane " << l;
          const GeodesicState first = out.lane(0), copy = sameOut.lane(l);
          ASSERT_EQ(std::memcmp(&first, &copy, sizeof d), 0) << "lane " << l;
        }
      }
    }
  }
}

TEST(Spacetime, KerrAtZeroSpinEqualsSchwarzschild) {
  std::mt19937 rng(11);
  std::vector<MassSpec> masses = {holeAtOrigin(1.0, 0.0, glm::normalize(dvec3(0.3, 1, 0.2)))};
  KerrSchildSpacetime schw(masses, false);
  // Force the general Kerr term with a tiny-but-zero-free path: spin exactly 0 takes the
  // Schwarzschild branch, so compare against the automatic path of the Kerr formula.
  MetricSpacetime kerr(kerrSchildMetricFunction(masses, true), ModelKind::Kerr, masses);
  for (int k = 0; k < 100; ++k) {
    const GeodesicState s = randomState(rng, 2.5, 100.0);
    GeodesicState a, b;
    schw.derivatives(s, a);
    kerr.derivatives(s, b);
    ASSERT_LT(maxRelDiff(a, b), 1e-12);
  }
  // And the Kerr term at a -> 0 converges to the Schwarzschild term.
  const GeodesicState s = randomState(rng, 3.0, 10.0);
  std::vector<MassSpec> tiny = {holeAtOrigin(1.0, 1e-9)};
  KerrSchildSpacetime kerrTiny(tiny, true), schw2(tiny, false);
  GeodesicState a, b;
  kerrTiny.derivatives(s, a);
  schw2.derivatives(s, b);
  EXPECT_LT(maxRelDiff(a, b), 1e-8);
}

TEST(Spacetime, InverseMetricIsTheInverseForOneMass) {
  std::vector<MassSpec> masses = {holeAtOrigin(1.0, 0.9, dvec3(0, 1, 0))};
  KerrSchildSpacetime st(masses, true);
  const dvec4 x(0.0, 3.0, 1.0, -2.0);
  const dmat4 prod = st.metric(x) * st.inverseMetric(x);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) EXPECT_NEAR(prod[i][j], i == j ? 1.0 : 0.0, 1e-13);
}

TEST(Spacetime, CaptureThresholdLiesBetweenHorizonAndPhotonOrbit) {
  for (double spin : {0.0, 0.5, 0.9, 0.99, 0.999}) {
    const double rc = captureRadius(ModelKind::Kerr, 1.0, spin);
    EXPECT_GT(rc, horizonRadius(1.0, spin)) << spin;
    EXPECT_LT(rc, photonOrbitRadius(1.0, spin, true)) << spin;
  }
  EXPECT_DOUBLE_EQ(photonOrbitRadius(1.0, 0.0, true), 3.0);
  EXPECT_NEAR(iscoRadius(1.0, 0.9, true), 2.3209, 1e-4);
  EXPECT_NEAR(iscoRadius(1.0, 0.0, true), 6.0, 1e-12);
}

// A disk is an annulus in the Cartesian radius of its plane; the Kerr-Schild radius r of
// the point at iscoCartesianRadius in the equatorial plane is the Boyer-Lindquist ISCO
// (the spin axis along y, so the plane is x-z).
TEST(Spacetime, IscoCartesianRadiusLiesOnTheIsco) {
  for (double spin : {0.0, 0.5, 0.9, 0.998}) {
    const double mass = 1.5;
    KerrSchildSpacetime st({holeAtOrigin(mass, spin, dvec3(0, 1, 0))}, true);
    const double rho = iscoCartesianRadius(mass, spin, true);
    for (const dvec3 p :
         {dvec3(rho, 0, 0), dvec3(0, 0, rho), rho * glm::normalize(dvec3(1, 0, -1))})
      EXPECT_NEAR(st.massRadius(0, p), iscoRadius(mass, spin, true), 1e-12) << spin;
    if (spin > 0) {
      EXPECT_GT(rho, iscoRadius(mass, spin, true) + 1e-3) << spin;
    }
  }
}

TEST(Observer, StaticTetradIsOrthonormal) {
  for (double spin : {0.0, 0.9}) {
    std::vector<MassSpec> masses = {holeAtOrigin(1.0, spin, dvec3(0, 1, 0))};
    KerrSchildSpacetime st(masses, true);
    const Tetrad t =
        observerTetrad(st, dvec3(1.0, 2.0, -7.0), dvec3(-0.1, -0.2, 1.0), dvec3(0, 1, 0));
    EXPECT_EQ(t.kind, ObserverKind::Static);
    const dvec4 e[4] = {t.u, t.right, t.up, t.forward};
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) {
        double s = 0;
        for (int mu = 0; mu < 4; ++mu)
          for (int nu = 0; nu < 4; ++nu) s += t.metric[mu][nu] * e[a][mu] * e[b][nu];
        const double expect = a != b ? 0.0 : (a == 0 ? -1.0 : 1.0);
        EXPECT_NEAR(s, expect, 1e-13) << a << " " << b;
      }
  }
}

TEST(Observer, ZamoInsideErgoregionAndErrorInsideHorizon) {
  std::vector<MassSpec> masses = {holeAtOrigin(1.0, 0.9, dvec3(0, 0, 1))};
  KerrSchildSpacetime st(masses, true);
  // Equatorial ergosurface at r = 2M; r+ = 1.436M. x = r (with y = a) lies at radius ~r.
  const Tetrad t = observerTetrad(st, dvec3(1.8, 0.9, 0.0), dvec3(-1, 0, 0), dvec3(0, 0, 1));
  EXPECT_EQ(t.kind, ObserverKind::Zamo);
  const GeodesicState s = backwardRayState(st, t, dvec3(0, 0, 1));
  EXPECT_LT(st.relativeConstraint(s), 1e-12);
  EXPECT_THROW(observerTetrad(st, dvec3(1.2, 0.0, 0.0), dvec3(-1, 0, 0), dvec3(0, 0, 1)),
               RuntimeError);
}

TEST(Observer, RayMomentumIsNullWithUnitLocalEnergy) {
  std::vector<MassSpec> masses = {holeAtOrigin(1.0, 0.7, glm::normalize(dvec3(0.2, 1, 0)))};
  KerrSchildSpacetime st(masses, true);
  const Tetrad t = observerTetrad(st, dvec3(0, 3, -12), dvec3(0, -3, 12), dvec3(0, 1, 0));
  for (dvec3 n : {dvec3(0, 0, 1), glm::normalize(dvec3(0.3, -0.2, 1))}) {
    const GeodesicState s = backwardRayState(st, t, n);
    EXPECT_LT(st.relativeConstraint(s), 1e-13);
    // -p.u = 1 for the traced momentum p^mu = -u + n... lowered p, contracted with u.
    double pu = 0;
    for (int mu = 0; mu < 4; ++mu) pu += s.p[mu] * t.u[mu];
    EXPECT_NEAR(pu, 1.0, 1e-13);
  }
  // Schwarzschild static observer: the local radial angle psi relates to b by
  // b = r sin(psi)/sqrt(1 - 2M/r) (docs/physics.md "Reference formulas").
  std::vector<MassSpec> one = {holeAtOrigin(1.0)};
  KerrSchildSpacetime schw(one, false);
  const double r0 = 20.0;
  const Tetrad ts = observerTetrad(schw, dvec3(0, 0, -r0), dvec3(0, 0, 1), dvec3(0, 1, 0));
  const double psi = 0.2;  // angle from the inward radial (forward) direction
  const GeodesicState s = backwardRayState(schw, ts, dvec3(std::sin(psi), 0, std::cos(psi)));
  const dvec3 x(s.x.y, s.x.z, s.x.w), p(s.p.y, s.p.z, s.p.w);
  const double b = glm::length(glm::cross(x, p)) / s.p.x;
  EXPECT_NEAR(b, r0 * std::sin(psi) / std::sqrt(1 - 2.0 / r0), 1e-12);
}

TEST(Spacetime, NewtonianKeepsUnitSpeed) {
  std::vector<MassSpec> masses = {holeAtOrigin(1.0)};
  NewtonianSpacetime st(masses);
  GeodesicState s;
  s.x = dvec4(0, 5, 1, 0);
  s.p = dvec4(0, 0, 0.6, 0.8);
  GeodesicState d;
  st.derivatives(s, d);
  EXPECT_NEAR(glm::dot(dvec3(d.p.y, d.p.z, d.p.w), dvec3(s.p.y, s.p.z, s.p.w)), 0.0, 1e-15);
  EXPECT_NEAR(glm::length(dvec3(d.x.y, d.x.z, d.x.w)), 1.0, 1e-15);
}
