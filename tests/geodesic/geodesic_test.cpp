// Geodesic tests against analytic physics: deflection (weak and strong field), the
// integrators' convergence orders, photon orbits and their instability, conservation.
#include "geodesic/camera.h"
#include "geodesic/dopri5_lanes.h"
#include "geodesic/integrators.h"
#include "geodesic/tracer.h"
#include "geodesic/tracer_lanes.h"
#include "physics_helpers.h"
#include "spacetime/observer.h"
#include "spacetime/orbits.h"

#include <gtest/gtest.h>
#include <shared/straight_tail.h>

#include <cmath>
#include <cstring>
#include <random>
#include <utility>
#include <vector>

using namespace bendray;
using bendray::testing::darwinDeflection;
using bendray::testing::holeAtOrigin;
using bendray::testing::nullState;

namespace {

dvec3 xyz(const dvec4& v) { return {v.y, v.z, v.w}; }

struct Scattering {
  double b = 0;           // exact impact parameter L/E of the traced state
  double deflection = 0;  // measured, radians (mod 2 pi folded near the expected value)
  TraceResult result;
};

// A ray coming in along +x at height b0 from x = -start, deflected toward the mass at the
// origin (bending is clockwise about +z).
Scattering scatter(const Spacetime& st, double b0, IntegratorSettings is, double start = 1e4) {
  const dvec3 x0(-start, b0, 0.0);
  GeodesicState s = nullState(st, x0, dvec3(1, 0, 0));
  TraceOptions opt;
  opt.integrator = is;
  Scattering out;
  out.result = traceGeodesic(st, s, opt);
  out.b = st.isNewtonian() ? b0 : -(s.x.y * s.p.z - s.x.z * s.p.y) / s.p.x;
  GeodesicState d0;
  st.derivatives(s, d0);
  const dvec3 v0 = glm::normalize(xyz(d0.x));
  const dvec3 dIn = -applyTail(st, x0, -v0);  // asymptotic incoming direction
  const dvec3 dOut = out.result.escapeDirection;
  out.deflection = -std::atan2(glm::cross(dIn, dOut).z, glm::dot(dIn, dOut));
  return out;
}

double foldNear(double angle, double expected) {
  while (angle < expected - M_PI) angle += 2 * M_PI;
  while (angle > expected + M_PI) angle -= 2 * M_PI;
  return angle;
}

IntegratorSettings dopri(double tol) {
  IntegratorSettings is;
  is.method = IntegratorKind::Dopri5;
  is.tolerance = tol;
  is.maxSteps = 200000;
  is.escapeTolerance = 1e-13;
  return is;
}

}  // namespace

TEST(Deflection, WeakFieldGeneralRelativityIsEinsteins) {
  std::vector<MassSpec> masses = {holeAtOrigin(1.0)};
  KerrSchildSpacetime st(masses, false);
  const Scattering s = scatter(st, 1000.0, dopri(1e-10), 1e6);
  ASSERT_EQ(s.result.fate, Fate::Escaped);
  const double mb = 1.0 / s.b;
  const double expected = 4 * mb + 15 * M_PI / 4 * mb * mb;
  EXPECT_NEAR(s.deflection / expected, 1.0, 5e-3);
  // Much tighter in fact: against the exact value.
  EXPECT_NEAR(s.deflection / darwinDeflection(1.0, s.b), 1.0, 1e-7);
}

TEST(Deflection, WeakFieldNewtonianIsHalfOfEinsteins) {
  std::vector<MassSpec> masses = {holeAtOrigin(1.0)};
  NewtonianSpacetime st(masses);
  const Scattering s = scatter(st, 1000.0, dopri(1e-10), 1e6);
  ASSERT_EQ(s.result.fate, Fate::Escaped);
  const double mb = 1.0 / s.b;
  EXPECT_NEAR(s.deflection / (2 * mb), 1.0, 5e-3);
  // Soldner's hyperbola, to second order: 2M/b + pi (M/b)^2 (docs/physics.md).
  EXPECT_NEAR(s.deflection, 2 * mb + M_PI * mb * mb, 1e-7);
  // White hole: the same bending, away from the mass.
  std::vector<MassSpec> white = {holeAtOrigin(-1.0)};
  NewtonianSpacetime wst(white);
  const Scattering w = scatter(wst, 1000.0, dopri(1e-10), 1e6);
  EXPECT_NEAR(w.deflection / (-2 * mb), 1.0, 5e-3);
}

TEST(Deflection, StrongFieldMatchesDarwinsExactValue) {
  std::vector<MassSpec> masses = {holeAtOrigin(1.0)};
  KerrSchildSpacetime st(masses, false);
  for (double b0 : {5.5, 6.0, 10.0}) {
    const Scattering s = scatter(st, b0, dopri(1e-11));
    ASSERT_EQ(s.result.fate, Fate::Escaped) << b0 << " " << s.result.reason;
    const double exact = darwinDeflection(1.0, s.b);
    const double measured = foldNear(s.deflection, exact);
    EXPECT_NEAR(measured / exact, 1.0, 1e-7) << "b = " << s.b << " exact " << exact;
    std::printf("b = %.6f M: deflection %.12f, exact %.12f, relative error %.2e, %d steps\n", s.b,
                measured, exact, measured / exact - 1.0, s.result.steps);
  }
  // The reference itself: Darwin's formula against the weak-field series.
  const double mb = 1e-3;
  const double series = 4 * mb + 15 * M_PI / 4 * mb * mb + 128.0 / 3 * mb * mb * mb +
                        3465 * M_PI / 64 * mb * mb * mb * mb;
  EXPECT_NEAR(darwinDeflection(1.0, 1000.0), series, 2e-12);
}

namespace {

// Fixed uniform affine steps over [0, lambda]: the pure order of each method.
template <class ST>
GeodesicState integrateUniform(const ST& st, GeodesicState y, IntegratorKind method, double lambda,
                               int n) {
  const double h = lambda / n;
  for (int i = 0; i < n; ++i) {
    const GeodesicState f = evalRhs(st, y);
    switch (method) {
      case IntegratorKind::Euler: y = eulerStep(st, y, f, h); break;
      case IntegratorKind::Rk4: y = rk4Step(st, y, f, h); break;
      case IntegratorKind::Gl4: {
        GeodesicState out;
        EXPECT_TRUE(gl4Step(st, y, f, h, out));
        y = out;
        break;
      }
      case IntegratorKind::Dopri5: y = dopri5Step(st, y, f, h).y5; break;
    }
  }
  return y;
}

double stateError(const GeodesicState& a, const GeodesicState& b) {
  return glm::length(xyz(a.x) - xyz(b.x)) + glm::length(xyz(a.p) - xyz(b.p));
}

// Least-squares slope of log(error) against log(h).
double fitOrder(const std::vector<double>& hs, const std::vector<double>& errs) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(hs.size());
  for (std::size_t i = 0; i < hs.size(); ++i) {
    const double lx = std::log(hs[i]), ly = std::log(errs[i]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

}  // namespace

TEST(Integrators, ConvergenceOrdersOnASchwarzschildScatteringOrbit) {
  std::vector<MassSpec> masses = {holeAtOrigin(1.0)};
  KerrSchildSpacetime st(masses, false);
  const GeodesicState y0 = nullState(st, dvec3(-30, 7, 0), dvec3(1, 0, 0));
  const double lambda = 55.0;  // through periapsis (~ r = 5.4 M) and out again
  const GeodesicState ref = integrateUniform(st, y0, IntegratorKind::Dopri5, lambda, 40000);
  // dopri5 is fifth order; on this orbit its principal error terms nearly cancel and the
  // measured slope over the usable range (2.7e-4 down to 1e-11, above round-off) is ~6,
  // so the band is [4.8, 6.8]: a fourth-order slip would fail it.
  struct Case {
    IntegratorKind m;
    int n0;
    double expected;
    double tol;
  };
  for (const Case c :
       {Case{IntegratorKind::Euler, 20000, 1.0, 0.1}, Case{IntegratorKind::Rk4, 200, 4.0, 0.3},
        Case{IntegratorKind::Gl4, 200, 4.0, 0.3}, Case{IntegratorKind::Dopri5, 25, 5.8, 1.0}}) {
    std::vector<double> hs, errs;
    for (int k = 0; k < 4; ++k) {
      const int n = c.n0 << k;
      hs.push_back(lambda / n);
      errs.push_back(stateError(integrateUniform(st, y0, c.m, lambda, n), ref));
    }
    const double order = fitOrder(hs, errs);
    EXPECT_NEAR(order, c.expected, c.tol)
        << toString(c.m) << " errors " << errs[0] << " .. " << errs[3];
    std::printf("%s: measured order %.2f (errors %.2e .. %.2e)\n", toString(c.m), order, errs[0],
                errs[3]);
  }
}

TEST(Integrators, Dopri5DenseOutputIsFourthOrderInsideTheStep) {
  std::vector<MassSpec> masses = {holeAtOrigin(1.0)};
  KerrSchildSpacetime st(masses, false);
  const GeodesicState y0 = nullState(st, dvec3(-8, 5, 0), dvec3(1, 0, 0));
  std::vector<double> hs, errs;
  for (double h : {1.0, 0.5, 0.25}) {
    const GeodesicState f0 = evalRhs(st, y0);
    DenseStep dense;
    dense.setDopri5(y0, dopri5Step(st, y0, f0, h), h);
    const GeodesicState mid = integrateUniform(st, y0, IntegratorKind::Dopri5, 0.4 * h, 200);
    hs.push_back(h);
    errs.push_back(glm::length(dense.position(0.4) - xyz(mid.x)));
  }
  EXPECT_GT(fitOrder(hs, errs), 4.5);  // local error of a 4th-order interpolant: h^5
}

namespace {

// Kerr equatorial circular photon orbit at radius r (prograde or retrograde), E = 1,
// future-directed, in the Kerr-Schild coordinates of a hole with spin along +z.
GeodesicState kerrCircularPhoton(double mass, double spin, bool prograde) {
  const double a = spin * mass;
  const double r = photonOrbitRadius(mass, spin, prograde);
  const double delta = r * r - 2 * mass * r + a * a;
  const double sq = std::sqrt(delta);
  const double sgn = prograde ? 1.0 : -1.0;
  // Radial potential R = (E(r^2+a^2) - aL)^2 - Delta (L - aE)^2 = 0 at the orbit, E = 1.
  const double lz = (r * r + a * a + sgn * a * sq) / (a + sgn * sq);
  const double e = 1.0;
  // Boyer-Lindquist p_r = 0 -> Kerr-Schild p_r = (2 M r E - a L)/Delta.
  const double pr = (2 * mass * r * e - a * lz) / delta;
  GeodesicState s;
  s.x = dvec4(0.0, r, a, 0.0);  // theta = pi/2, phi_KS = 0: x = r, y = a
  s.p = dvec4(-e, pr, (lz + a * pr) / r, 0.0);
  return s;
}

}  // namespace

namespace bendray {
// dopri5_lanes_baseline.cpp: the same source built for the baseline target alone.
void kerrSchildDopri5LanesBaseline(const KerrSchildSpacetime& st, const GeodesicLanes& y,
                                   const GeodesicLanes& k1, const LaneScalars& h, Dopri5Lanes& r);
void dopri5LaneErrorNormsBaseline(const GeodesicLanes& err, const GeodesicLanes& y,
                                  double tolerance, const LaneScalars& lengthScale,
                                  LaneScalars& norm);
// dopri5_lanes_avx2.cpp: the same source built for AVX2 alone.
void kerrSchildDopri5LanesAvx2(const KerrSchildSpacetime& st, const GeodesicLanes& y,
                               const GeodesicLanes& k1, const LaneScalars& h, Dopri5Lanes& r);
void dopri5LaneErrorNormsAvx2(const GeodesicLanes& err, const GeodesicLanes& y, double tolerance,
                              const LaneScalars& lengthScale, LaneScalars& norm);
}  // namespace bendray

TEST(Integrators, Dopri5StepOverLanesEqualsTheOneRayStepBitForBit) {
  // The lockstep tracer's step (kerrSchildDopri5Lanes) gives each lane exactly
  // dopri5Step's stages, end state, error and Hamiltonian, and its error norms
  // (dopri5LaneErrorNorms) dopri5ErrorNorm's, for null rays of random
  // directions from r = 2.2 to 40 with steps from 1e-3 to 3 (some far too long, so
  // errors are large), a = 0.9 on a tilted axis and a = 0; the clone the dispatcher picks
  // here (AVX-512 or AVX2 where the CPU has them), the AVX2 build (where the CPU has AVX2)
  // and the baseline build.
  using Step = void (*)(const KerrSchildSpacetime&, const GeodesicLanes&, const GeodesicLanes&,
                        const LaneScalars&, Dopri5Lanes&);
  using Norms = void (*)(const GeodesicLanes&, const GeodesicLanes&, double, const LaneScalars&,
                         LaneScalars&);
  struct Build {
    Step step;
    Norms norms;
    const char* name;
  };
  std::vector<Build> builds = {
      {&kerrSchildDopri5Lanes, &dopri5LaneErrorNorms, "dispatched clone"},
      {&kerrSchildDopri5LanesBaseline, &dopri5LaneErrorNormsBaseline, "baseline build"}};
  if (__builtin_cpu_supports("avx2"))
    builds.push_back({&kerrSchildDopri5LanesAvx2, &dopri5LaneErrorNormsAvx2, "AVX2 build"});
  for (const auto& [lanesStep, lanesNorms, build] : builds) {
    SCOPED_TRACE(build);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> unit(-1.0, 1.0), radius(2.2, 40.0), logStep(-3.0, 0.5);
    for (const double spin : {0.9, 0.0}) {
      const KerrSchildSpacetime st({holeAtOrigin(1.0, spin, glm::normalize(dvec3(0.1, 1, 0.2)))},
                                   spin > 0);
      for (int k = 0; k < 50; ++k) {
        GeodesicLanes y, f;
        LaneScalars h;
        GeodesicState one[kKerrLanes];
        for (int l = 0; l < kKerrLanes; ++l) {
          dvec3 x(unit(rng), unit(rng), unit(rng)), d(unit(rng), unit(rng), unit(rng));
          if (glm::length(x) < 1e-3) x = dvec3(1, 0, 0);
          if (glm::length(d) < 1e-3) d = dvec3(0, 1, 0);
          one[l] = nullState(st, radius(rng) * glm::normalize(x), glm::normalize(d));
          y.setLane(l, one[l]);
          f.setLane(l, evalRhs(st, one[l]));
          h.v[l] = std::pow(10.0, logStep(rng));
        }
        Dopri5Lanes r;
        lanesStep(st, y, f, h, r);
        LaneScalars lengthScale, norm;
        for (int l = 0; l < kKerrLanes; ++l)
          lengthScale.v[l] = glm::length(xyz(one[l].x)) * (0.5 + 0.1 * l);
        lanesNorms(r.err, y, 1e-8, lengthScale, norm);
        for (int l = 0; l < kKerrLanes; ++l) {
          const Dopri5Result want = dopri5Step(st, one[l], evalRhs(st, one[l]), h.v[l]);
          ASSERT_EQ(norm.v[l], dopri5ErrorNorm(want.err, one[l], 1e-8, lengthScale.v[l]))
              << "lane " << l;
          const GeodesicState got[] = {r.y5.lane(l), r.err.lane(l), r.k1.lane(l), r.k3.lane(l),
                                       r.k4.lane(l), r.k5.lane(l),  r.k6.lane(l), r.k7.lane(l)};
          const GeodesicState expected[] = {want.y5, want.err, want.k1, want.k3,
                                            want.k4, want.k5,  want.k6, want.k7};
          for (int s = 0; s < 8; ++s)
            for (int i = 0; i < 4; ++i) {
              ASSERT_EQ(got[s].x[i], expected[s].x[i])
                  << "state " << s << " lane " << l << " case " << k;
              ASSERT_EQ(got[s].p[i], expected[s].p[i])
                  << "state " << s << " lane " << l << " case " << k;
            }
          ASSERT_EQ(r.h5.v[l], want.h5) << "lane " << l << " case " << k;
        }
      }
    }
  }
}

namespace bendray {
// tracer_lanes_baseline.cpp: the same source built for the baseline target alone.
void kerrSchildStepEndLanesBaseline(const KerrSchildSpacetime& st, const GeodesicLanes& y0,
                                    const LaneScalars& h, const Dopri5Lanes& r,
                                    double escapeTolerance, Dopri5DenseLanes& dense,
                                    StepEndLanes& end);
// tracer_lanes_avx2.cpp: the same source built for AVX2 alone.
void kerrSchildStepEndLanesAvx2(const KerrSchildSpacetime& st, const GeodesicLanes& y0,
                                const LaneScalars& h, const Dopri5Lanes& r, double escapeTolerance,
                                Dopri5DenseLanes& dense, StepEndLanes& end);
}  // namespace bendray

TEST(Integrators, StepEndTestsOverLanesEqualTheOneRayTracersBitForBit) {
  // The lockstep tracer's tests of a step's end (kerrSchildStepEndLanes) give each lane
  // exactly what the one-ray tracer computes: DenseStep::setDopri5's curve, the chord,
  // the curve's midpoint and sagitta, the finiteness test, both constraint measures,
  // Spacetime::capturedBy, the speed and direction, hasEscaped and Spacetime::stepScale.
  // Steps from r = 1.0 M to 1e5 M with random stages (the function reads nothing else),
  // near the horizon moving in and out, far out moving nearly radially (so rays escape
  // and some do not), with non-finite states and a zero velocity mixed in; a hole off
  // the origin at a = 0.9 on a tilted axis and at a = 0, and a gravitating body; the clone
  // the dispatcher picks here (AVX-512 or AVX2 where the CPU has them), the AVX2 build
  // (where the CPU has AVX2) and the baseline build.
  using StepEndFunction =
      void (*)(const KerrSchildSpacetime&, const GeodesicLanes&, const LaneScalars&,
               const Dopri5Lanes&, double, Dopri5DenseLanes&, StepEndLanes&);
  std::vector<std::pair<StepEndFunction, const char*>> builds = {
      {&kerrSchildStepEndLanes, "dispatched clone"},
      {&kerrSchildStepEndLanesBaseline, "baseline build"}};
  if (__builtin_cpu_supports("avx2"))
    builds.emplace_back(&kerrSchildStepEndLanesAvx2, "AVX2 build");
  const auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  const auto sameVec = [&](const dvec3& a, const dvec3& b) {
    return same(a.x, b.x) && same(a.y, b.y) && same(a.z, b.z);
  };
  MassSpec hole;
  hole.position = dvec3(3.0, -2.0, 0.5);
  hole.mass = 1.7;  // not 1, so that a product with the mass reordered rounds differently
  hole.axis = glm::normalize(dvec3(0.1, 1, 0.2));
  MassSpec body = hole;
  body.bodyRadius = 6.8;
  body.object = 0;
  for (const auto& [lanesStepEnd, build] : builds) {
    SCOPED_TRACE(build);
    int captured = 0, escaped = 0, stayed = 0, shrunk = 0, broken = 0, pinned = 0;
    for (const double spin : {0.9, 0.0}) {
      for (const bool isBody : {false, true}) {
        MassSpec m = isBody ? body : hole;
        m.spin = spin;
        const KerrSchildSpacetime st({m}, spin > 0);
        ASSERT_TRUE(kerrLanesSupported(st));
        const MassTerm& term = st.masses().front();
        std::mt19937 rng(11);
        std::uniform_real_distribution<double> unit(-1.0, 1.0), positive(0.0, 1.0);
        const auto direction = [&] {
          dvec3 d(unit(rng), unit(rng), unit(rng));
          return glm::length(d) < 1e-3 ? dvec3(0, 0, 1) : glm::normalize(d);
        };
        const auto state = [&] {
          GeodesicState s;
          for (int i = 0; i < 4; ++i) {
            s.x[i] = unit(rng);
            s.p[i] = unit(rng);
          }
          return s;
        };
        for (int k = 0; k < 400; ++k) {
          GeodesicLanes y0;
          LaneScalars h;
          Dopri5Lanes r;
          for (int l = 0; l < kKerrLanes; ++l) {
            const int kind = (k + l) % 4;  // 0, 1: near the horizon; 2: in between; 3: far out
            const double r0 = kind < 2    ? 1.0 + 2.0 * positive(rng)
                              : kind == 2 ? 3.0 + 40.0 * positive(rng)
                                          : std::pow(10.0, 1.5 + 3.5 * positive(rng));
            const dvec3 radial = direction();
            GeodesicState start = state(), end = state(), rate = state();
            start.x = dvec4(unit(rng), term.center + r0 * term.mass * radial);
            // Inward near the horizon (kind 0), else anywhere; far out nearly radially.
            const double length = r0 * term.mass * std::pow(10.0, -3.0 + 3.0 * positive(rng));
            const dvec3 move = kind == 0 ? glm::normalize(-radial + 0.5 * direction())
                               : kind == 3
                                   ? glm::normalize(radial + 0.02 * positive(rng) * direction())
                                   : direction();
            end.x = dvec4(unit(rng), xyz(start.x) + length * move);
            end.p.x = -std::pow(10.0, unit(rng));
            rate.x = dvec4(unit(rng),
                           (0.5 + positive(rng)) * (kind == 3 && k % 3 == 0 ? move : direction()));
            if (k % 29 == 0 && l == 1) rate.x = dvec4(rate.x.x, 0.0, 0.0, 0.0);  // zero velocity
            if (k % 31 == 0 && l == 2) end.p.z = std::nan("");
            if (k % 37 == 0 && l == 3) rate.x.w = kInfinity;
            if (k % 41 == 0 && l == 4) end.x.x = -kInfinity;
            if (k % 5 == 0 && kind < 2) end.x = dvec4(end.x.x, xyz(start.x));  // no move: r1 == r0
            y0.setLane(l, start);
            h.v[l] = std::pow(10.0, -3.0 + 3.0 * positive(rng));
            r.y5.setLane(l, end);
            r.k7.setLane(l, rate);
            r.h5.v[l] = 1e-9 * unit(rng);
            for (GeodesicLanes* stage : {&r.k1, &r.k3, &r.k4, &r.k5, &r.k6, &r.err})
              stage->setLane(l, state());
          }
          constexpr double kTolerance = 1e-7;
          Dopri5DenseLanes dense;
          StepEndLanes ends;
          lanesStepEnd(st, y0, h, r, kTolerance, dense, ends);
          for (int l = 0; l < kKerrLanes; ++l) {
            SCOPED_TRACE(::testing::Message() << "spin " << spin << " body " << isBody << " case "
                                              << k << " lane " << l);
            const GeodesicState start = y0.lane(l);
            const Dopri5Result one{r.y5.lane(l), r.err.lane(l), r.k1.lane(l),
                                   r.k3.lane(l), r.k4.lane(l),  r.k5.lane(l),
                                   r.k6.lane(l), r.k7.lane(l),  r.h5.v[l]};
            const StepEnd got = ends.lane(l);
            // The curve: DenseStep from the lanes' coefficients against setDopri5's.
            DenseStep want, fromLanes;
            want.setDopri5(start, one, h.v[l]);
            fromLanes.setDopri5(start, dense.c2.lane(l), dense.c3.lane(l), dense.c4.lane(l),
                                dense.c5.lane(l));
            for (const double theta : {0.0, 0.125, 0.5, 0.7, 1.0}) {
              const GeodesicState a = want.state(theta), b = fromLanes.state(theta);
              for (int i = 0; i < 4; ++i) {
                ASSERT_TRUE(same(a.x[i], b.x[i])) << "theta " << theta << " x " << i;
                ASSERT_TRUE(same(a.p[i], b.p[i])) << "theta " << theta << " p " << i;
              }
            }
            const dvec3 x0 = xyz(start.x), x1 = xyz(one.y5.x);
            const bool finite = isFinite(one.y5.x) && isFinite(one.y5.p) && isFinite(one.k7.x);
            ASSERT_EQ(got.finite, finite);
            ASSERT_TRUE(sameVec(got.position, x1));
            broken += !finite;
            ASSERT_TRUE(same(got.chord, glm::length(x1 - x0)));
            const dvec3 mid = want.position(0.5);
            ASSERT_TRUE(sameVec(got.midpoint, mid));
            ASSERT_TRUE(same(got.chordBound, want.chordDepartureBound(0.0, 1.0, x1 - x0)));
            const double hAbs = std::abs(one.h5);
            const dvec3 p(one.y5.p.y, one.y5.p.z, one.y5.p.w);
            ASSERT_TRUE(same(got.relativeConstraint, hAbs / (one.y5.p.x * one.y5.p.x)));
            ASSERT_TRUE(same(got.scaledConstraint,
                             hAbs / std::max(one.y5.p.x * one.y5.p.x, glm::dot(p, p))));
            if (!finite) continue;  // the tracer reads nothing else of a non-finite step
            ASSERT_EQ(got.captured, st.capturedBy(x1, x0) == 0);
            captured += got.captured;
            const double scale = st.stepScale(x1);
            ASSERT_TRUE(same(got.lengthScale, std::max(scale, 1e-12)));
            shrunk += scale < glm::length(x1 - term.center);
            const dvec3 v = xyz(one.k7.x);
            ASSERT_TRUE(same(got.speed, glm::length(v)));
            if (!(got.speed > 0)) continue;  // the tracer reads no direction or escape then
            ASSERT_TRUE(sameVec(got.direction, v / got.speed));
            ASSERT_EQ(got.escaped, hasEscaped(st, x1, v / got.speed, kTolerance));
            escaped += got.escaped;
            // The escape residual bit for bit: the test flips exactly at tolerance = residual.
            const dvec3 rel = x1 - term.center, d = v / got.speed;
            const double dist = glm::length(rel);
            dvec3 toward;
            const double residual =
                0.0 + std::abs(shared::straightTail(rel, d, term.mass, false, toward)) * 4.0 *
                          std::abs(term.mass) / dist;
            if (l == k % kKerrLanes && !(glm::dot(rel, d) < 0.5 * dist) &&
                !(dist < 10.0 * std::abs(term.mass)) && !(dist < 2.0 * term.bodyRadius) &&
                residual > 0 && std::isfinite(residual)) {
              const double above = std::nextafter(residual, kInfinity);
              ASSERT_FALSE(hasEscaped(st, x1, d, residual));
              ASSERT_TRUE(hasEscaped(st, x1, d, above));
              StepEndLanes at, past;
              lanesStepEnd(st, y0, h, r, residual, dense, at);
              lanesStepEnd(st, y0, h, r, above, dense, past);
              ASSERT_FALSE(at.lane(l).escaped);
              ASSERT_TRUE(past.lane(l).escaped);
              ++pinned;
            }
            // Moving outward far out, yet more bending to come than the tolerance.
            stayed +=
                !got.escaped &&
                glm::dot(x1 - term.center, v) > 0.6 * glm::length(x1 - term.center) * got.speed &&
                glm::length(x1 - term.center) > 20.0;
          }
        }
      }
    }
    // Each decision went both ways.
    EXPECT_GT(captured, 500);
    EXPECT_GT(escaped, 500);
    EXPECT_GT(stayed, 200);
    EXPECT_GT(shrunk, 1000);
    EXPECT_GT(broken, 50);
    EXPECT_GT(pinned, 100);
  }
}

TEST(PhotonOrbits, CircularOrbitsStayCircularForOneOrbit) {
  struct Case {
    double spin;
    bool prograde;
  };
  for (const Case c : {Case{0.0, true}, Case{0.9, true}, Case{0.9, false}, Case{0.5, true}}) {
    std::vector<MassSpec> masses = {holeAtOrigin(1.0, c.spin)};
    KerrSchildSpacetime st(masses, true);
    const GeodesicState s = kerrCircularPhoton(1.0, c.spin, c.prograde);
    ASSERT_LT(st.relativeConstraint(s), 1e-14);
    const double r0 = photonOrbitRadius(1.0, c.spin, c.prograde);
    TraceOptions opt;
    opt.integrator = dopri(1e-12);
    opt.recordPath = true;
    const TraceResult res = traceGeodesic(st, s, opt);
    double phi = 0, prev = std::atan2(s.x.z, s.x.y), maxDev = 0;
    for (const GeodesicState& p : res.path) {
      const double ang = std::atan2(p.x.z, p.x.y);
      double d = ang - prev;
      if (d > M_PI) d -= 2 * M_PI;
      if (d < -M_PI) d += 2 * M_PI;
      phi += d;
      prev = ang;
      maxDev = std::max(maxDev, std::abs(st.massRadius(0, xyz(p.x)) - r0));
      if (std::abs(phi) >= 2 * M_PI) break;
    }
    EXPECT_GE(std::abs(phi), 2 * M_PI) << "spin " << c.spin;
    EXPECT_LT(maxDev, 1e-6) << "spin " << c.spin << " prograde " << c.prograde;
    std::printf("photon orbit a = %.1f %s: r = %.6f M, max |r - r_ph| over one orbit %.2e M\n",
                c.spin, c.prograde ? "prograde" : "retrograde", r0, maxDev);
    EXPECT_EQ(phi > 0, c.prograde) << "prograde photons circle counter-clockwise about +z";
  }
}

TEST(PhotonOrbits, InstabilityGrowsAtTheLyapunovRate) {
  std::vector<MassSpec> masses = {holeAtOrigin(1.0)};
  KerrSchildSpacetime st(masses, false);
  GeodesicState s = kerrCircularPhoton(1.0, 0.0, true);
  // Perturb the radius (keeping the state null) and watch |r - 3M| grow.
  s.x.y *= 1.0 + 1e-9;
  {
    // Re-solve the tangential p_y for H = 0 (quadratic); take the root nearest the old one.
    auto h = [&](double py) {
      GeodesicState t = s;
      t.p.z = py;
      return st.hamiltonian(t);
    };
    const double p0 = s.p.z;
    const double c = h(p0), hp = h(p0 + 1), hm = h(p0 - 1);
    const double qa = 0.5 * (hp + hm) - c, qb = 0.5 * (hp - hm);
    const double d1 = (-qb + std::sqrt(qb * qb - 4 * qa * c)) / (2 * qa);
    const double d2 = (-qb - std::sqrt(qb * qb - 4 * qa * c)) / (2 * qa);
    s.p.z = p0 + (std::abs(d1) < std::abs(d2) ? d1 : d2);
    ASSERT_LT(st.relativeConstraint(s), 1e-14);
  }
  TraceOptions opt;
  opt.integrator = dopri(1e-13);
  opt.recordPath = true;
  const TraceResult res = traceGeodesic(st, s, opt);
  std::vector<double> ts, logs;
  for (const GeodesicState& p : res.path) {
    const double dev = std::abs(glm::length(xyz(p.x)) - 3.0);
    if (dev > 1e-7 && dev < 1e-3) {
      ts.push_back(std::abs(p.x.x - s.x.x));
      logs.push_back(std::log(dev));
    }
  }
  ASSERT_GT(ts.size(), 20u);
  double st_ = 0, sl = 0, stt = 0, stl = 0;
  const double n = static_cast<double>(ts.size());
  for (std::size_t i = 0; i < ts.size(); ++i) {
    st_ += ts[i];
    sl += logs[i];
    stt += ts[i] * ts[i];
    stl += ts[i] * logs[i];
  }
  const double rate = (n * stl - st_ * sl) / (n * stt - st_ * st_);
  const double expected = 1.0 / (3.0 * std::sqrt(3.0));  // Cardoso et al. 2009
  EXPECT_NEAR(rate / expected, 1.0, 0.02);
  std::printf("Lyapunov exponent: measured %.6f, analytic %.6f (ratio %.4f)\n", rate, expected,
              rate / expected);
}

TEST(Conservation, CarterConstantAndConstraintAlongStronglyBentKerrRays) {
  std::vector<MassSpec> masses = {holeAtOrigin(1.0, 0.9, glm::normalize(dvec3(0.1, 1, 0.2)))};
  KerrSchildSpacetime st(masses, true);
  const Tetrad cam = observerTetrad(st, dvec3(0, 4, -15), dvec3(0, -4, 15), dvec3(0, 1, 0));
  int bent = 0;
  for (double ux : {-0.35, -0.2, 0.05, 0.2, 0.33}) {
    for (double uy : {-0.3, 0.12, 0.31}) {
      const GeodesicState s0 = backwardRayState(st, cam, glm::normalize(dvec3(ux, uy, 1.0)));
      TraceOptions opt;
      opt.integrator = dopri(1e-11);
      opt.recordPath = true;
      const TraceResult res = traceGeodesic(st, s0, opt);
      const double q0 = carterConstant(st, s0);
      const double l0 = photonAngularMomentum(st, s0, 0);
      const double scale = std::abs(q0) + l0 * l0 + 1.0;
      for (const GeodesicState& p : res.path) {
        if (st.massRadius(0, xyz(p.x)) < 1.7) continue;  // Q's BL form degrades at the horizon
        ASSERT_NEAR(carterConstant(st, p), q0, 1e-9 * scale);
        ASSERT_LT(st.scaledConstraint(p), 1e-9);
        if (st.massRadius(0, xyz(p.x)) > 3.0) {
          ASSERT_LT(st.relativeConstraint(p), 1e-9);
        }
        ASSERT_NEAR(photonAngularMomentum(st, p, 0), l0, 1e-9 * (std::abs(l0) + 1));
        ASSERT_NEAR(p.p.x, s0.p.x, 1e-15);
      }
      if (res.fate == Fate::Escaped &&
          glm::dot(res.escapeDirection, glm::normalize(dvec3(0, -4, 15))) < 0.5)
        ++bent;
    }
  }
  EXPECT_GT(bent, 2);  // the set includes rays bent by more than 60 degrees
}

TEST(Limits, OneMassFarAwayEqualsFlat) {
  std::vector<MassSpec> far = {holeAtOrigin(1.0)};
  far[0].position = dvec3(3e7, 0, 0);
  KerrSchildSpacetime st(far, true);
  FlatSpacetime flat;
  for (dvec3 d : {dvec3(0, 0, 1), glm::normalize(dvec3(0.3, 0.4, -1))}) {
    TraceOptions opt;
    opt.integrator = dopri(1e-9);
    const TraceResult a = traceGeodesic(st, nullState(st, dvec3(0.0), d), opt);
    const TraceResult b = traceGeodesic(flat, nullState(flat, dvec3(0.0), d), opt);
    ASSERT_EQ(a.fate, Fate::Escaped);
    ASSERT_EQ(b.fate, Fate::Escaped);
    EXPECT_LT(glm::length(a.escapeDirection - d), 1e-6);
    EXPECT_LT(glm::length(b.escapeDirection - d), 1e-15);
  }
}

TEST(Fates, CapturedRayAndBudget) {
  std::vector<MassSpec> masses = {holeAtOrigin(1.0, 0.999)};
  KerrSchildSpacetime st(masses, true);
  for (IntegratorKind m :
       {IntegratorKind::Euler, IntegratorKind::Rk4, IntegratorKind::Gl4, IntegratorKind::Dopri5}) {
    TraceOptions opt;
    opt.integrator.method = m;
    opt.integrator.step = 0.02;
    const TraceResult res = traceGeodesic(st, nullState(st, dvec3(0, 0, -20), dvec3(0, 0, 1)), opt);
    EXPECT_EQ(res.fate, Fate::Captured) << toString(m) << " " << res.reason;
    opt.integrator.maxSteps = 5;
    const TraceResult b = traceGeodesic(st, nullState(st, dvec3(0, 0, -20), dvec3(0, 0, 1)), opt);
    EXPECT_EQ(b.fate, Fate::BudgetExhausted);
    EXPECT_EQ(b.steps, 5);
  }
}

TEST(Fates, CaptureOffTheAxisOfFastSpinningHoles) {
  // Rays that fall in near the equator wind toward the past horizon; the capture test
  // must use the Kerr-Schild radius (|x| exceeds r by up to a there).
  for (double spin : {0.9, 0.99, 0.999}) {
    std::vector<MassSpec> masses = {holeAtOrigin(1.0, spin, dvec3(0, 1, 0))};
    KerrSchildSpacetime st(masses, true);
    const Tetrad cam = observerTetrad(st, dvec3(0, 1.5, -25), dvec3(0, -1.5, 25), dvec3(0, 1, 0));
    int captured = 0;
    for (double ux = -0.06; ux <= 0.06; ux += 0.02) {
      TraceOptions opt;
      opt.integrator.maxSteps = 6000;
      const TraceResult r =
          traceGeodesic(st, backwardRayState(st, cam, glm::normalize(dvec3(ux, 0.0, 1.0))), opt);
      ASSERT_NE(r.fate, Fate::BudgetExhausted) << "spin " << spin << " ux " << ux;
      ASSERT_NE(r.fate, Fate::NumericalFailure) << r.reason;
      captured += r.fate == Fate::Captured;
      // Winding toward the horizon of a = 0.999 costs ~2400 dopri5 steps at 1e-8.
      if (r.fate == Fate::Captured) {
        EXPECT_LT(r.steps, spin < 0.99 ? 600 : 4000) << "spin " << spin;
      }
    }
    EXPECT_GE(captured, 5) << "spin " << spin;
  }
}

TEST(Tail, FirstOrderTailMatchesTheIntegratedRemainingBending) {
  // A ray at r = 50 M leaving at angle psi from the outward radial direction turns by the
  // tail before infinity; integrate it and compare (first order: agreement to O(M/b)).
  std::vector<MassSpec> masses = {holeAtOrigin(1.0)};
  KerrSchildSpacetime st(masses, false);
  NewtonianSpacetime nst(masses);
  for (double c : {0.95, 0.8, 0.5, 0.0, -0.5}) {
    for (const Spacetime* s :
         {static_cast<const Spacetime*>(&st), static_cast<const Spacetime*>(&nst)}) {
      const dvec3 x(50.0, 0.0, 0.0);
      const dvec3 d(c, std::sqrt(1 - c * c), 0.0);
      const GeodesicState y0 = nullState(*s, x, d);
      GeodesicState f0;
      s->derivatives(y0, f0);
      const dvec3 v0 = glm::normalize(xyz(f0.x));
      TraceOptions opt;
      opt.integrator = dopri(1e-12);
      opt.integrator.escapeTolerance = 1e-14;
      const TraceResult r = traceGeodesic(*s, y0, opt);
      ASSERT_EQ(r.fate, Fate::Escaped);
      const double turned = std::acos(std::clamp(glm::dot(v0, r.escapeDirection), -1.0, 1.0));
      const double predicted = remainingBending(*s, x, v0);
      const double b = 50.0 * std::sqrt(1 - c * c);
      std::printf("%s c = %5.2f: turned %.6e, first-order tail %.6e (ratio %.4f, M/b = %.3f)\n",
                  s->isNewtonian() ? "newtonian" : "gr", c, turned, predicted, turned / predicted,
                  1.0 / b);
      // Second order adds about (15 pi / 16)(M/b) relative (the weak-field series).
      EXPECT_NEAR(turned / predicted, 1.0, 3.5 / b + 1e-3)
          << (s->isNewtonian() ? "newtonian" : "gr") << " c = " << c << " turned " << turned
          << " predicted " << predicted;
    }
  }
}

TEST(Fates, ACameraBetweenHorizonAndCaptureThresholdSeesOutward) {
  // r = 2.2 M lies inside the capture threshold (2.5 M) but outside the horizon: rays
  // leaving outward escape, rays falling inward are captured.
  std::vector<MassSpec> masses = {holeAtOrigin(1.0)};
  KerrSchildSpacetime st(masses, false);
  TraceOptions opt;
  const TraceResult out =
      traceGeodesic(st, rayFromPoint(st, dvec3(0, 0, -2.2), dvec3(0, 0, -1)), opt);
  EXPECT_EQ(out.fate, Fate::Escaped) << out.reason;
  const TraceResult in =
      traceGeodesic(st, rayFromPoint(st, dvec3(0, 0, -2.2), dvec3(0, 0, 1)), opt);
  EXPECT_EQ(in.fate, Fate::Captured);
  const TraceResult side =
      traceGeodesic(st, rayFromPoint(st, dvec3(0, 0, -2.2), dvec3(1, 0, 0)), opt);
  EXPECT_EQ(side.fate, Fate::Captured) << "tangential at r < 3M falls in";
}

TEST(Fates, CloseHolesCaptureAtTheirCommonHorizonInsteadOfFailing) {
  std::vector<MassSpec> masses = {holeAtOrigin(1.0), holeAtOrigin(1.0), holeAtOrigin(1.0)};
  masses[0].position = dvec3(-3, 0, 0);
  masses[1].position = dvec3(3, 0, 0);
  masses[2].position = dvec3(0, 5.2, 0);
  KerrSchildSpacetime st(masses, false);
  int captured = 0, failed = 0;
  for (double x = -8; x <= 8; x += 1.0)
    for (double y = -6; y <= 10; y += 2.0) {
      TraceOptions opt;
      const dvec3 from(0, 1.7, -25);
      const TraceResult r = traceGeodesic(st, rayFromPoint(st, from, dvec3(x, y, 0) - from), opt);
      captured += r.fate == Fate::Captured;
      failed += r.fate == Fate::NumericalFailure;
    }
  EXPECT_EQ(failed, 0);
  EXPECT_GT(captured, 20);
}

TEST(Fates, NewtonianCaptureIsReachedWithFixedSteps) {
  // The newtonian capture radius is 2|M|; a step rule shrinking toward it would approach
  // it forever (each step a fraction of the gap) and end on the step budget instead.
  std::vector<MassSpec> masses = {holeAtOrigin(1.0)};
  NewtonianSpacetime st(masses);
  for (IntegratorKind m :
       {IntegratorKind::Euler, IntegratorKind::Rk4, IntegratorKind::Gl4, IntegratorKind::Dopri5}) {
    TraceOptions opt;
    opt.integrator.method = m;
    opt.integrator.maxSteps = 2000;
    const TraceResult r = traceGeodesic(st, nullState(st, dvec3(0.3, 0, -20), dvec3(0, 0, 1)), opt);
    EXPECT_EQ(r.fate, Fate::Captured) << toString(m) << " " << r.reason;
    EXPECT_LT(r.steps, 200) << toString(m);
  }
}
