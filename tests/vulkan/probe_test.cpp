// The probe kernel (kernels/probe.comp) against the C++: every function of
// kernels/shared/, and the kernels' spacetime built on them (geodesic.glsl), evaluated by
// the GPU in fp64 for a table of inputs and held to the C++ instantiation at 1e-12
// relative (and the launch state of a ray leaving a point, render/launch.glsl, to the
// CPU's rayFromPoint), on a tilted spin axis, with two masses (one spinning, one not),
// with the newtonian model, and near the horizon. The light from matter's flux and
// colour, float in the kernels, are held to float's precision.
//
// "Relative" is to the size of the terms a value is made of: a quantity that comes out
// of cancellation (the error estimate y5 - y4, the Hamiltonian of a null state) is held
// to 1e-12 of its terms (|h| max|k|, p_t^2), everything else to 1e-12 of itself (of its
// vector's largest component for a vector).
#include "core/error.h"
#include "geodesic/camera.h"
#include "geodesic/integrators.h"
#include "loader/scene_loader.h"
#include "spacetime/orbits.h"
#include "vulkan/context.h"
#include "vulkan/kernel_probe.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <shared/cie.h>
#include <shared/dopri5.h>
#include <shared/emission.h>
#include <shared/hash.h>
#include <shared/kerr_schild.h>
#include <shared/mass_rules.h>
#include <shared/primitives.h>
#include <shared/sky.h>
#include <shared/step_control.h>
#include <shared/straight_tail.h>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <string>
#include <vector>

namespace bendray {
namespace {

constexpr double kTolerance = 1e-12;

// A spacetime to probe: the model and the masses.
struct ProbeSetup {
  std::string name;
  ModelKind model;
  std::vector<MassSpec> masses;
};

MassSpec mass(const dvec3& position, double m, double spin, const dvec3& axis) {
  MassSpec s;
  s.position = position;
  s.mass = m;
  s.spin = spin;
  s.axis = glm::normalize(axis);
  return s;
}

std::vector<ProbeSetup> setups() {
  const dvec3 tilted(0.3, -0.5, 0.8);
  return {
      {"kerr, tilted axis", ModelKind::Kerr, {mass(dvec3(0.5, -0.25, 1.0), 1.0, 0.9, tilted)}},
      {"kerr and schwarzschild, two masses",
       ModelKind::Kerr,
       {mass(dvec3(0, 0, 0), 1.0, 0.6, tilted),
        mass(dvec3(7.0, 2.0, -1.0), 0.5, 0.0, dvec3(0, 1, 0))}},
      {"schwarzschild", ModelKind::Schwarzschild, {mass(dvec3(0, 0, 0), 1.0, 0.0, dvec3(0, 1, 0))}},
      {"newtonian, two masses",
       ModelKind::Newtonian,
       {mass(dvec3(0, 0, 0), 1.0, 0.0, dvec3(0, 1, 0)),
        mass(dvec3(-6.0, 1.0, 3.0), 0.7, 0.0, dvec3(0, 1, 0))}},
  };
}

std::unique_ptr<VulkanRenderer> rendererFor(const ProbeSetup& setup) {
  Scene scene = loadScene(test::sourceDir() + "/scenes/validation/schwarzschild_checker.toml");
  scene.render.width = 8;
  scene.render.height = 8;
  scene.vulkan.precision = VulkanPrecision::Fp64;
  scene.spacetime.model = setup.model;
  scene.spacetime.masses = setup.masses;
  VulkanOptions options;
  options.validation = true;
  return std::make_unique<VulkanRenderer>(scene, options);
}

void put(ProbeRow& row, int at, const dvec3& v) {
  for (int c = 0; c < 3; ++c) row[at + c] = v[c];
}
void put(ProbeRow& row, int at, const dvec4& v) {
  for (int c = 0; c < 4; ++c) row[at + c] = v[c];
}
dvec3 get3(const ProbeRow& row, int at) { return {row[at], row[at + 1], row[at + 2]}; }

// Launch positions and directions around the first mass: far (weak field), at a few
// gravitational radii, off the equatorial plane, and just outside the horizon (the
// Kerr-Schild radius 1.02 r+, moving in and along).
struct Launch {
  dvec3 position, direction;
};

std::vector<Launch> launches(const Spacetime& st) {
  const MassTerm& m = st.masses()[0];
  const Frame& f = m.frame;
  std::vector<Launch> out = {
      {m.center + f.toWorld(dvec3(-2000.0, 40.0, 15.0)), f.toWorld(dvec3(1.0, 0.01, 0.0))},
      {m.center + f.toWorld(dvec3(6.0, 1.0, 1.5)), f.toWorld(dvec3(-0.3, 0.5, -0.8))},
      {m.center + f.toWorld(dvec3(3.0, -2.0, 4.5)), f.toWorld(dvec3(0.2, 0.9, 0.1))},
      {m.center + f.toWorld(dvec3(-4.0, 5.0, -2.0)), f.toWorld(dvec3(0.7, -0.1, 0.6))},
  };
  if (st.hasMetric() && m.captureRadius > 0) {
    // Near the horizon: the local point at Kerr-Schild radius r = 1.02 r+ off the axis
    // (inside the capture radius, r+ + (r_photon - r+) / 2, also at spin 0.9),
    // |x|^2 = r^2 + a^2 (1 - z^2 / r^2).
    const double rPlus = horizonRadius(m.mass, m.a / m.mass);
    const double r = 1.02 * rPlus, z = 0.4 * r;
    const double rho = std::sqrt((r * r + m.a * m.a) * (1 - z * z / (r * r)));
    const dvec3 local(rho * std::cos(0.7), rho * std::sin(0.7), z);
    out.push_back({m.center + f.toWorld(local), f.toWorld(dvec3(0.1, 0.9, -0.3))});  // skimming
    out.push_back({m.center + f.toWorld(local), f.toWorld(-local)});                 // falling in
    out.push_back({m.center + f.toWorld(0.995 * local),
                   f.toWorld(dvec3(0.2, 0.1, 1.0))});  // inside the capture radius
  }
  return out;
}

// The rows of one setup: one a launch, each with its own inputs for the functions that
// do not read the scene.
std::vector<ProbeRow> probeRows(const Spacetime& st, std::vector<GeodesicState>& states) {
  std::vector<ProbeRow> rows;
  int k = 0;
  for (const Launch& launch : launches(st)) {
    ProbeRow row{};
    const GeodesicState y = rayFromPoint(st, launch.position, launch.direction);
    states.push_back(y);
    put(row, BR_PROBE_X, y.x);
    put(row, BR_PROBE_P, y.p);
    GeodesicState f;
    visitSpacetime(st, [&](const auto& s) { f = evalRhs(s, y); });
    const double speed = glm::length(dvec3(f.x.y, f.x.z, f.x.w));
    const dvec3 pos(y.x.y, y.x.z, y.x.w);
    // A step of a fifth of the local scale: large enough that every stage matters.
    row[BR_PROBE_H] = 0.2 * st.stepScale(pos) / speed;
    row[BR_PROBE_THETA] = 0.3 + 0.1 * k;
    // Pieces of the step on either side of its middle, across it and the whole step.
    const double pieces[][2] = {{0.0, 1.0}, {0.0, 0.25}, {0.3, 0.45}, {0.4, 0.9}, {0.75, 1.0}};
    row[BR_PROBE_PIECE_A] = pieces[k % 5][0];
    row[BR_PROBE_PIECE_B] = pieces[k % 5][1];
    put(row, BR_PROBE_PREV, pos - 0.01 * (1 + k) * launch.direction);  // where the ray came from
    put(row, BR_PROBE_EX, dvec3(3e-9, -1e-9, 2e-10) * (1.0 + k));
    put(row, BR_PROBE_EP, dvec3(-4e-10, 7e-10, 1e-9) / (1.0 + k));
    row[BR_PROBE_TOL] = 1e-8;
    row[BR_PROBE_SCALE] = 0.5 + k;
    row[BR_PROBE_ERR] = std::pow(10.0, -12.0 + 2.5 * k);  // accepted and rejected norms
    row[BR_PROBE_LOG_ERR] = std::log(std::max(row[BR_PROBE_ERR], 1e-10));
    row[BR_PROBE_LOG_PREV] = std::log(1e-4) + 0.3 * k;
    row[BR_PROBE_EXP] = std::exp(-0.7 + 0.9 * k);
    row[BR_PROBE_REJECTED] = k % 2;
    row[BR_PROBE_SPEED] = speed;
    row[BR_PROBE_STEP_SCALE] = 0.8 + 0.5 * k;
    put(row, BR_PROBE_O, dvec3(-10.0, 0.3 * k, 0.5));
    put(row, BR_PROBE_D, dvec3(1.0, 0.02 * k - 0.05, -0.04));
    put(row, BR_PROBE_C, dvec3(2.0, 0.1, 0.2 - 0.1 * k));
    row[BR_PROBE_RADIUS] = 0.5 + 0.4 * k;
    put(row, BR_PROBE_NORMAL, glm::normalize(dvec3(0.9, 0.2 * k, -0.3)));
    row[BR_PROBE_T_NEAR] = 1e-6;
    row[BR_PROBE_T_FAR] = k == 3 ? 5.0 : 1e30;
    const dvec3 q[] = {{3.0, 1.0, 0.05},   {0.5, -0.2, 0.01}, {0.0, 0.0, 0.3}, {-2.0, 6.0, -0.02},
                       {8.0, -1.0, 0.001}, {0.3, 0.4, 0.0},   {1.0, 1.0, 1.0}};
    put(row, BR_PROBE_Q, q[k % 7]);
    row[BR_PROBE_OUTER] = 6.0;
    row[BR_PROBE_INNER] = k == 2 ? 0.0 : 1.2;
    row[BR_PROBE_HALF] = 0.04;
    row[BR_PROBE_WAVE_X] = -173.25 + 71.5 * k;
    row[BR_PROBE_WAVE_H] = 0.6 + 3.1 * k;
    row[BR_PROBE_WAVE_SIZE] = 10.0;
    row[BR_PROBE_SRGB] = 0.01 + 0.16 * k;
    row[BR_PROBE_HASH] =
        std::bit_cast<double>(std::uint64_t(0x0123456789ABCDEFull) * std::uint64_t(k + 3));
    row[BR_PROBE_TAIL_MASS] = 1.0 + 0.5 * k;
    row[BR_PROBE_TAIL_NEWTON] = k % 2;
    put(row, BR_PROBE_LAUNCH_POS, launch.position);
    put(row, BR_PROBE_LAUNCH_DIR, launch.direction);
    // Light from matter: an equatorial disk point at Boyer-Lindquist r (x + i y = (r - i a)
    // e^{i phi}) of a Kerr hole of spin 0.9 or 0, prograde and retrograde.
    const double a = k % 3 == 2 ? 0.0 : 0.9, r = 4.0 + 3.0 * k, phi = 0.4 + 1.1 * k;
    put(row, BR_PROBE_EMIT_X,
        dvec3(r * std::cos(phi) + a * std::sin(phi), r * std::sin(phi) - a * std::cos(phi), 0.0));
    put(row, BR_PROBE_EMIT_P, dvec4(-1.0, 0.3 - 0.2 * k, -0.7 + 0.1 * k, 0.5));
    row[BR_PROBE_EMIT_MASS] = 1.0;
    row[BR_PROBE_EMIT_A] = a;
    row[BR_PROBE_EMIT_ORBIT] = k % 2 ? -1.0 : 1.0;
    const double r0 = iscoRadius(1.0, a, k % 2 == 0);
    row[BR_PROBE_EMIT_R0] = r0;
    row[BR_PROBE_EMIT_R] = r0 * (1.3 + 0.7 * k);
    row[BR_PROBE_EMIT_SPIN] = (k % 2 ? -1.0 : 1.0) * a;
    row[BR_PROBE_EMIT_KELVIN] = 1500.0 + 2500.0 * k;
    row[BR_PROBE_EMIT_REF] = 6000.0;
    row[BR_PROBE_EMIT_GTT] = -1.0 + 2.0 / r;
    rows.push_back(row);
    ++k;
  }
  return rows;
}

class Expect {
 public:
  explicit Expect(std::string where) : where_(std::move(where)) {}
  // |gpu - cpu| <= 1e-12 scale.
  void near(const char* what, double gpu, double cpu, double scale) {
    EXPECT_LE(std::abs(gpu - cpu), kTolerance * scale)
        << where_ << ": " << what << " gpu " << fmt::format("{:.17g}", gpu) << " cpu "
        << fmt::format("{:.17g}", cpu);
  }
  void relative(const char* what, double gpu, double cpu) { near(what, gpu, cpu, std::abs(cpu)); }
  template <int N, class V>
  void vector(const char* what, const ProbeRow& row, int at, const V& cpu, double scale = 0) {
    for (int c = 0; c < N; ++c) scale = std::max(scale, std::abs(cpu[c]));
    for (int c = 0; c < N; ++c) near(what, row[at + c], cpu[c], scale);
  }
  void exact(const char* what, double gpu, double cpu) {
    EXPECT_EQ(gpu, cpu) << where_ << ": " << what;
  }

 private:
  std::string where_;
};

double largest(const GeodesicState& s) {
  double m = 0;
  for (int c = 0; c < 4; ++c) m = std::max({m, std::abs(s.x[c]), std::abs(s.p[c])});
  return m;
}

// The geodesic outputs of one row against the C++ spacetime.
void checkGeodesic(const Spacetime& st, const GeodesicState& y, const ProbeRow& g, Expect& e) {
  const double h = g[BR_PROBE_H];
  const double pScale =
      std::max(y.p.x * y.p.x, glm::dot(dvec3(y.p.y, y.p.z, y.p.w), dvec3(y.p.y, y.p.z, y.p.w)));
  visitSpacetime(st, [&](const auto& s) {
    double ham = 0;
    const GeodesicState f = evalRhs(s, y, ham);
    e.vector<4>("dx/dlambda", g, BR_PROBE_RHS, f.x);
    e.vector<4>("dp/dlambda", g, BR_PROBE_RHS + 4, f.p);
    e.near("H from the right-hand side", g[BR_PROBE_RHS + 8], ham, pScale);
    e.near("H", g[BR_PROBE_HAMILTONIAN], s.hamiltonian(y), pScale);

    const Dopri5Result r = dopri5Step(s, y, f, h);
    e.vector<4>("dopri5 y5 x", g, BR_PROBE_Y5, r.y5.x);
    e.vector<4>("dopri5 y5 p", g, BR_PROBE_Y5 + 4, r.y5.p);
    // The error estimate cancels terms of size |h| max|k|.
    const double terms = std::abs(h) * std::max({largest(r.k1), largest(r.k3), largest(r.k4),
                                                 largest(r.k5), largest(r.k6), largest(r.k7)});
    e.vector<4>("dopri5 error x", g, BR_PROBE_ERROR, r.err.x, terms);
    e.vector<4>("dopri5 error p", g, BR_PROBE_ERROR + 4, r.err.p, terms);
    e.vector<4>("dopri5 k7 x", g, BR_PROBE_K7, r.k7.x);
    e.vector<4>("dopri5 k7 p", g, BR_PROBE_K7 + 4, r.k7.p);
    const double p5Scale = std::max(
        r.y5.p.x * r.y5.p.x,
        glm::dot(dvec3(r.y5.p.y, r.y5.p.z, r.y5.p.w), dvec3(r.y5.p.y, r.y5.p.z, r.y5.p.w)));
    e.near("dopri5 H(y5)", g[BR_PROBE_H5], r.h5, p5Scale);

    DenseStep dense;
    dense.setDopri5(y, r, h);
    const GeodesicState mid = dense.state(g[BR_PROBE_THETA]);
    e.vector<4>("dense output x", g, BR_PROBE_DENSE, mid.x);
    e.vector<4>("dense output p", g, BR_PROBE_DENSE + 4, mid.p);
    // The bound is a few differences of the dense output's coefficients, each a
    // difference of positions: its rounding is that of the positions.
    const double ta = g[BR_PROBE_PIECE_A], tb = g[BR_PROBE_PIECE_B];
    const double bound = dense.chordDepartureBound(ta, tb, dense.position(tb) - dense.position(ta));
    e.near("chord departure bound", g[BR_PROBE_CHORD_BOUND], bound,
           std::max({bound, glm::length(dense.position(ta)), glm::length(dense.position(tb))}));
  });

  // The launch state of the row's ray (y = rayFromPoint of the same position and
  // direction): the static observer's (or ZAMO's) projection, the kernel's way.
  e.exact("launched", g[BR_PROBE_LAUNCH], 1);
  e.vector<4>("launch x", g, BR_PROBE_LAUNCH + 1, y.x);
  e.vector<4>("launch p", g, BR_PROBE_LAUNCH + 5, y.p);

  const dvec3 pos(y.x.y, y.x.z, y.x.w);
  e.relative("step scale", g[BR_PROBE_STEP_SCALE_OUT], st.stepScale(pos));
  e.exact("captured by", g[BR_PROBE_CAPTURED], st.capturedBy(pos, get3(g, BR_PROBE_PREV)));
  const int count = static_cast<int>(std::min<std::size_t>(st.masses().size(), 2));
  for (int i = 0; i < count; ++i) {
    const MassTerm& m = st.masses()[i];
    e.relative("mass radius", g[BR_PROBE_MASS_RADIUS + i], st.massRadius(i, pos));
    double f = 0;
    const dvec3 l = shared::kerrSchildNullVector(m.frame.toLocal(pos - m.center), m.mass, m.a, f);
    e.relative("null vector f", g[BR_PROBE_NULL + 4 * i], f);
    e.vector<3>("null vector l", g, BR_PROBE_NULL + 4 * i + 1, l);
  }
}

// The outputs that do not read the scene.
void checkFormulas(const ProbeRow& g, Expect& e) {
  const dvec4 p0(g[BR_PROBE_P], g[BR_PROBE_P + 1], g[BR_PROBE_P + 2], g[BR_PROBE_P + 3]);
  e.relative("error norm", g[BR_PROBE_NORM],
             shared::dopri5ErrorNorm(get3(g, BR_PROBE_EX), get3(g, BR_PROBE_EP), p0,
                                     g[BR_PROBE_TOL], g[BR_PROBE_SCALE]));

  const double err = g[BR_PROBE_ERR];
  const double fac = shared::acceptedStepFactor(g[BR_PROBE_EXP], g[BR_PROBE_REJECTED] != 0);
  e.relative("rejected step factor", g[BR_PROBE_CONTROL], shared::rejectedStepFactor(err));
  e.relative("controller's error norm", g[BR_PROBE_CONTROL + 1], shared::controlErrorNorm(err));
  e.relative("controller exponent", g[BR_PROBE_CONTROL + 2],
             shared::controlExponent(g[BR_PROBE_LOG_ERR], g[BR_PROBE_LOG_PREV]));
  e.relative("accepted step factor", g[BR_PROBE_CONTROL + 3], fac);
  e.relative(
      "next relative step", g[BR_PROBE_CONTROL + 4],
      shared::nextRelativeStep(g[BR_PROBE_H], fac, g[BR_PROBE_SPEED], g[BR_PROBE_STEP_SCALE]));

  const dvec3 o = get3(g, BR_PROBE_O), d = get3(g, BR_PROBE_D), c = get3(g, BR_PROBE_C);
  double t0 = 0, t1 = 0, t = 0;
  const bool sphere = shared::sphereRoots(o, d, c, g[BR_PROBE_RADIUS], t0, t1);
  e.exact("sphere hit", g[BR_PROBE_SPHERE], sphere ? 1 : 0);
  const double tScale = std::max({std::abs(t0), std::abs(t1), glm::length(o - c)});
  e.near("sphere t0", g[BR_PROBE_SPHERE + 1], t0, tScale);
  e.near("sphere t1", g[BR_PROBE_SPHERE + 2], t1, tScale);
  const bool plane = shared::planeCrossing(c, get3(g, BR_PROBE_NORMAL), o, d, g[BR_PROBE_T_NEAR],
                                           g[BR_PROBE_T_FAR], t);
  e.exact("plane hit", g[BR_PROBE_PLANE], plane ? 1 : 0);
  e.relative("plane t", g[BR_PROBE_PLANE + 1], t);
  dvec3 normal;
  const dvec3 q = get3(g, BR_PROBE_Q);
  const double sdf =
      shared::sdfDisk(q, g[BR_PROBE_OUTER], g[BR_PROBE_INNER], g[BR_PROBE_HALF], normal);
  // The SDF's terms are lengths of the size of q and the radii.
  e.near("sdf disk", g[BR_PROBE_SDF], sdf,
         std::max({std::abs(sdf), glm::length(q), g[BR_PROBE_OUTER]}));
  e.vector<3>("sdf disk normal", g, BR_PROBE_SDF + 1, normal);

  const double x = g[BR_PROBE_WAVE_X], h = g[BR_PROBE_WAVE_H], size = g[BR_PROBE_WAVE_SIZE];
  e.exact("square wave", g[BR_PROBE_SKY], shared::squareWave(x, size));
  e.near("square wave integral", g[BR_PROBE_SKY + 1], shared::squareWaveIntegral(x, size),
         std::abs(x) + size);
  e.near("mean square wave", g[BR_PROBE_SKY + 2], shared::meanSquareWave(x, h, size), 1.0);
  // sRGB decoding is float on both sides; GLSL's pow is not correctly rounded (the
  // Vulkan spec allows a few ulp), so this one is held to 2^-20 relative.
  const float srgb = shared::srgbDecode(static_cast<float>(g[BR_PROBE_SRGB]));
  EXPECT_NEAR(g[BR_PROBE_SKY + 3], srgb, std::ldexp(std::abs(srgb), -20)) << "sRGB decoding";
  e.relative("star sigma", g[BR_PROBE_SKY + 4], shared::kStarAngularSigma);
  e.relative("star cut-off", g[BR_PROBE_SKY + 5], shared::kStarCutoff);

  const auto word = std::bit_cast<std::uint64_t>(g[BR_PROBE_HASH]);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(g[BR_PROBE_HASH_OUT]), shared::splitmix64(word))
      << "splitmix64";
  e.exact("53-bit unit", g[BR_PROBE_HASH_OUT + 1], shared::unitFromBits53(word));
  e.exact("24-bit unit", g[BR_PROBE_HASH_OUT + 2], shared::unitFromBits24(word));

  dvec3 toward;
  const double turn = shared::straightTail(o, glm::normalize(d), g[BR_PROBE_TAIL_MASS],
                                           g[BR_PROBE_TAIL_NEWTON] != 0, toward);
  e.relative("straight tail", g[BR_PROBE_TAIL], turn);
  e.vector<3>("straight tail direction", g, BR_PROBE_TAIL + 1, toward);
}

// Light from matter (emission.h, cie.h).
void checkEmission(const ProbeRow& g, Expect& e) {
  const dvec3 x = get3(g, BR_PROBE_EMIT_X);
  const dvec4 p(g[BR_PROBE_EMIT_P], g[BR_PROBE_EMIT_P + 1], g[BR_PROBE_EMIT_P + 2],
                g[BR_PROBE_EMIT_P + 3]);
  const double mass = g[BR_PROBE_EMIT_MASS], a = g[BR_PROBE_EMIT_A], orbit = g[BR_PROBE_EMIT_ORBIT];
  const double omega = shared::keplerianOmega(shared::kerrSchildRadius(x, a), mass, a, orbit);
  const double disk = shared::diskMatterMomentumDot(x, p.x, dvec3(p.y, p.z, p.w), mass, a, orbit);
  e.relative("Keplerian omega", g[BR_PROBE_EMISSION], omega);
  e.relative("circular orbit u^t", g[BR_PROBE_EMISSION + 1],
             shared::circularOrbitUt(x, mass, a, omega));
  // p.u sums p_t u^t and p_phi u^phi: held to the size of those terms.
  e.near("disk matter p.u", g[BR_PROBE_EMISSION + 2], disk,
         shared::circularOrbitUt(x, mass, a, omega) * (1 + std::abs(omega) * glm::length(x)));
  e.relative("static p.u", g[BR_PROBE_EMISSION + 3],
             shared::staticMomentumDot(p.x, g[BR_PROBE_EMIT_GTT]));
  e.relative("redshift", g[BR_PROBE_EMISSION + 4], shared::redshiftFactor(1.0, p.x, disk, p.x));
  // The flux and the colour are float in the kernels (GLSL has log, cos and exp in float
  // only): held to float's precision through a few transcendental functions.
  const double flux =
      shared::pageThorneFlux(g[BR_PROBE_EMIT_R], g[BR_PROBE_EMIT_R0], mass, g[BR_PROBE_EMIT_SPIN]);
  EXPECT_NEAR(g[BR_PROBE_FLUX], flux, 3e-5 * flux) << "Page-Thorne flux";
  const dvec3 color = shared::blackbodyColor(g[BR_PROBE_EMIT_KELVIN], g[BR_PROBE_EMIT_REF]);
  const dvec3 xyz = shared::blackbodyXyz(g[BR_PROBE_EMIT_KELVIN]);
  for (int c = 0; c < 3; ++c) {
    const double colorScale = std::max({std::abs(color.x), std::abs(color.y), std::abs(color.z)});
    EXPECT_NEAR(g[BR_PROBE_COLOR + c], color[c], 3e-5 * colorScale) << "blackbody colour " << c;
    EXPECT_NEAR(g[BR_PROBE_COLOR + 3 + c], xyz[c], 3e-5 * xyz.y) << "blackbody XYZ " << c;
  }
}

TEST(KernelProbe, EverySharedFunctionMatchesTheCpuInFp64) {
  REQUIRE_DEVICE();
  for (const ProbeSetup& setup : setups()) {
    auto renderer = rendererFor(setup);
    const Spacetime& st = renderer->spacetime();
    std::vector<GeodesicState> states;
    const std::vector<ProbeRow> rows = probeRows(st, states);
    const std::vector<ProbeRow> gpu = runKernelProbe(*renderer, rows);
    ASSERT_EQ(gpu.size(), rows.size());
    int captured = 0;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      Expect e(fmt::format("{}, row {}", setup.name, k));
      // The inputs come back as they went.
      for (int c = 0; c < BR_PROBE_INPUTS; ++c)
        ASSERT_EQ(std::bit_cast<std::uint64_t>(gpu[k][c]),
                  std::bit_cast<std::uint64_t>(rows[k][c]));
      checkGeodesic(st, states[k], gpu[k], e);
      checkFormulas(gpu[k], e);
      checkEmission(gpu[k], e);
      captured += gpu[k][BR_PROBE_CAPTURED] >= 0;
    }
    // The near-horizon rows reach the capture test's inside: both of its answers are
    // held, not only "none".
    if (st.hasMetric()) {
      EXPECT_GE(captured, 1) << setup.name;
    }
    EXPECT_EQ(renderer->context().validationErrors() + renderer->context().validationWarnings(), 0);
  }
}

TEST(KernelProbe, RejectsFp32) {
  REQUIRE_DEVICE();
  Scene scene = loadScene(test::sourceDir() + "/scenes/validation/schwarzschild_checker.toml");
  scene.render.width = 8;
  scene.render.height = 8;
  scene.vulkan.precision = VulkanPrecision::Fp32;
  VulkanRenderer renderer(scene);
  EXPECT_THROW(runKernelProbe(renderer, std::vector<ProbeRow>(1)), RuntimeError);
}

}  // namespace
}  // namespace bendray
