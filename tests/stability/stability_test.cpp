// Stability of the integrators in the regimes where they break (docs/stability.md):
// large fixed steps near the photon sphere, the Kerr spin axis at a = 0.999, cameras at
// r = 2.2 M (static) and in the ergoregion (ZAMO), several close masses, chords skimming
// geometry near a hole. What these tests hold:
//  * no ray hangs: a tiny step budget finishes fast and every pixel gets a fate 0-4;
//  * no AOV is ever NaN or infinite;
//  * a known failure is classified (fate 3 or 4, or a constraint AOV above 1e-6) instead
//    of a plausible colour with the wrong fate;
//  * the safe defaults (dopri5, tolerance 1e-8) stay healthy on the shipped scenes.
// Images are tiny (the test module runs in well under a minute on two cores).
#include "cpu/cpu_renderer.h"
#include "loader/scene_loader.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

using namespace bendray;

namespace {

constexpr const char* kSchwarzschild15 = R"(
[spacetime]
model = "schwarzschild"
[[spacetime.masses]]
position = [0, 0, 0]
mass = 1
[camera]
position = [0, 0, -15]
look_at = [0, 0, 0]
fov = 50
)";

constexpr const char* kNewtonian = R"(
[spacetime]
model = "newtonian"
[[spacetime.masses]]
position = [0, 0, 0]
mass = 1
[[spacetime.masses]]
position = [6, 0, 0]
mass = -0.5
[camera]
position = [0, 0, -15]
look_at = [1.5, 0, 0]
fov = 50
)";

// Looking straight down the spin axis; with an odd resolution the central pixel's ray
// runs exactly along it.
constexpr const char* kKerrPoleOn = R"(
[spacetime]
model = "kerr"
[[spacetime.masses]]
position = [0, 0, 0]
mass = 1
spin = 0.999
axis = [0, 1, 0]
[camera]
position = [0, 20, 0]
look_at = [0, 0, 0]
up = [0, 0, 1]
fov = 40
)";

constexpr const char* kKerrEdgeOn = R"(
[spacetime]
model = "kerr"
[[spacetime.masses]]
position = [0, 0, 0]
mass = 1
spin = 0.999
axis = [0, 1, 0]
[camera]
position = [0, 0, -15]
look_at = [0, 0, 0]
fov = 40
)";

// Static observer at r = 2.2 M looking along the orbit.
constexpr const char* kNearHorizon = R"(
[spacetime]
model = "schwarzschild"
[[spacetime.masses]]
position = [0, 0, 0]
mass = 1
[camera]
position = [0, 0, -2.2]
look_at = [5, 0, -2.2]
fov = 90
)";

// Equatorial ZAMO at r = 1.8 M of a = 0.9 (ergosphere at 2 M, r+ = 1.436 M); on the
// equator the Kerr-Schild distance is sqrt(r^2 + a^2) = 2.01246.
constexpr const char* kErgoregion = R"(
[spacetime]
model = "kerr"
[[spacetime.masses]]
position = [0, 0, 0]
mass = 1
spin = 0.9
axis = [0, 1, 0]
[camera]
position = [0, 0, -2.0124611797498106]
look_at = [5, 0, -2.0124611797498106]
fov = 90
)";

constexpr const char* kCloseMasses = R"(
[spacetime]
model = "schwarzschild"
[[spacetime.masses]]
position = [-3, 0, 0]
[[spacetime.masses]]
position = [3, 0, 0]
[[spacetime.masses]]
position = [0, 5.2, 0]
[camera]
position = [0, 1.7, -25]
look_at = [0, 1.7, 0]
fov = 45
)";

constexpr const char* kSkimGeometry = R"(
[spacetime]
model = "schwarzschild"
[[spacetime.masses]]
position = [0, 0, 0]
mass = 1
[camera]
position = [0, 1, -20]
look_at = [0, 0, 0]
fov = 40
[[materials]]
name = "white"
color = [0.8, 0.8, 0.8]
[[materials]]
name = "hot"
type = "emissive"
color = [1.0, 0.6, 0.2]
[[lights]]
position = [10, 15, -20]
intensity = 600
[[objects]]
type = "plane"
point = [0, -2.5, 0]
normal = [0, 1, 0]
material = "white"
[[objects]]
type = "sphere"
center = [3.5, 0.3, 0]
radius = 0.6
material = "white"
[[objects]]
type = "disk"
around = 0
inner = 3.05
outer = 8
material = "hot"
)";

struct Regime {
  const char* name;
  const char* toml;
};
const Regime kRegimes[] = {
    {"photon_sphere", kSchwarzschild15}, {"newtonian", kNewtonian},
    {"kerr_pole_on", kKerrPoleOn},       {"kerr_edge_on", kKerrEdgeOn},
    {"near_horizon", kNearHorizon},      {"ergoregion_zamo", kErgoregion},
    {"close_masses", kCloseMasses},      {"skim_geometry", kSkimGeometry},
};

std::vector<std::string> withSize(std::vector<std::string> o, int w, int h) {
  o.push_back("render.width=" + std::to_string(w));
  o.push_back("render.height=" + std::to_string(h));
  o.push_back("background.type=checker");
  return o;
}

Film renderText(const std::string& toml, const std::vector<std::string>& overrides, int w, int h,
                RenderStats* stats = nullptr) {
  const Scene scene = parseScene(toml, "stability.toml", withSize(overrides, w, h));
  CpuRenderer renderer(scene);
  RenderOptions opt;
  opt.quiet = true;
  opt.threads = 2;
  return renderer.render(opt, stats);
}

int fateAt(const Film& f, int i, int j) {
  return static_cast<int>(std::lround(f.at(Aov::Fate, i, j)));
}

// Every AOV finite and every fate one of 0-4, with id -1 exactly when nothing was hit.
void expectWellFormed(const Film& f, const std::string& what) {
  int nonFinite = 0, badFate = 0, badId = 0;
  for (int a = 0; a < kAovCount; ++a)
    for (float v : f.plane(static_cast<Aov>(a))) nonFinite += !std::isfinite(v);
  for (int j = 0; j < f.height(); ++j)
    for (int i = 0; i < f.width(); ++i) {
      const int fate = fateAt(f, i, j);
      badFate +=
          fate < 0 || fate >= kFateCount || f.at(Aov::Fate, i, j) != static_cast<float>(fate);
      badId += (fate == 2) != (f.at(Aov::Id, i, j) >= 0);
    }
  EXPECT_EQ(nonFinite, 0) << what << ": non-finite AOV values";
  EXPECT_EQ(badFate, 0) << what << ": pixels without a fate 0-4";
  EXPECT_EQ(badId, 0) << what << ": id >= 0 must mean fate 2 (hit)";
}

const std::vector<std::pair<const char*, std::vector<std::string>>> kMethods = {
    {"euler", {"integrator.method=euler"}},
    {"rk4", {"integrator.method=rk4"}},
    {"gl4", {"integrator.method=gl4"}},
    {"dopri5", {"integrator.method=dopri5"}},
};

}  // namespace

// A budget of 3 steps: every ray stops at once, and those that needed more are fate 3.
TEST(Budgets, TinyStepBudgetFinishesFastWithAFateForEveryPixel) {
  for (const Regime& r : kRegimes)
    for (const auto& [method, o] : kMethods) {
      auto overrides = o;
      overrides.push_back("integrator.max_steps=3");
      const auto t0 = std::chrono::steady_clock::now();
      RenderStats stats;
      const Film f = renderText(r.toml, overrides, 16, 9, &stats);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const std::string what = std::string(r.name) + " " + method;
      expectWellFormed(f, what);
      EXPECT_LT(seconds, 2.0) << what;
      std::int64_t total = 0;
      for (auto n : stats.fates) total += n;
      EXPECT_EQ(total, 16 * 9) << what;
      // Nothing in these scenes is decided within 3 steps for most rays, except from the
      // camera at r = 2.2 M (inside the 2.5 M capture threshold), where the rays that fall
      // inward are captured at once and the others run out of budget.
      EXPECT_GT(stats.fates[1] + stats.fates[3], 16 * 9 / 2) << what;
      if (std::string(r.name) == "near_horizon") {
        EXPECT_GT(stats.fates[1], 0) << what;
      }
      for (float s : f.plane(Aov::Steps)) EXPECT_LE(s, 3.0f) << what;
    }
}

// Every regime, every method at its default step and at the largest step scale allowed
// (1), and dopri5 at a loose tolerance: nothing hangs and no AOV is NaN.
TEST(NoNaN, EveryRegimeAndMethodGivesFiniteAovs) {
  for (const Regime& r : kRegimes)
    for (const auto& [method, o] : kMethods)
      for (const char* knob : {"", "integrator.step=1", "integrator.tolerance=1e-3"}) {
        auto overrides = o;
        if (*knob) overrides.push_back(knob);
        const Film f = renderText(r.toml, overrides, 15, 9);
        expectWellFormed(f, std::string(r.name) + " " + method + " " + knob);
      }
}

// Large fixed steps near the photon sphere: rk4 at step scale 1 blows the constraint on
// its first step (|H|/max(p_t^2,|p|^2) > 1e-2), so every pixel is fate 4 (magenta), never
// a plausible but wrong colour. Measured: all pixels.
TEST(FailureRegimes, HugeFixedStepsNearThePhotonSphereAreNumericalFailures) {
  const Film f =
      renderText(kSchwarzschild15, {"integrator.method=rk4", "integrator.step=1"}, 15, 9);
  int failures = 0;
  for (float v : f.plane(Aov::Fate)) failures += static_cast<int>(v) == 4;
  EXPECT_EQ(failures, 15 * 9);
}

// The fixed-step methods at a large step: every pixel whose fate differs from a tight
// dopri5 reference is flagged, either by its fate (3, 4) or by a constraint AOV above
// 1e-6; a wrong fate with a healthy-looking constraint would be a silent error.
TEST(FailureRegimes, WrongFatesOfLargeFixedStepsAreFlagged) {
  const int w = 31, h = 17;
  for (const Regime& r : kRegimes) {
    const Film ref =
        renderText(r.toml, {"integrator.tolerance=1e-11", "integrator.max_steps=200000"}, w, h);
    for (const char* method : {"euler", "rk4", "gl4"}) {
      const Film f = renderText(
          r.toml, {std::string("integrator.method=") + method, "integrator.step=0.5"}, w, h);
      int differs = 0, flagged = 0;
      for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
          const int fate = fateAt(f, i, j);
          if (fate == fateAt(ref, i, j)) continue;
          ++differs;
          flagged += fate == 3 || fate == 4 || f.at(Aov::Constraint, i, j) > 1e-6f;
        }
      EXPECT_EQ(flagged, differs) << r.name << " " << method << ": wrong fates without a flag";
    }
  }
}

// The Kerr spin axis at a = 0.999: the central ray runs down the axis into the hole and
// is captured with a healthy constraint; dopri5 keeps every escaped pixel's constraint
// below 1e-6 next to the axis.
TEST(KerrAxis, RaysAlongAndNearTheAxisAreCapturedOrEscapeCleanly) {
  const int n = 21;  // odd: the centre pixel looks exactly along -axis
  for (const auto& [method, o] : kMethods) {
    const Film f = renderText(kKerrPoleOn, o, n, n);
    expectWellFormed(f, std::string("pole-on ") + method);
    // Euler's drift blows the constraint on the way down the axis (measured 2.8e-2 in the
    // |H|/p_t^2 AOV): a numerical failure, flagged; the others capture it. (The AOV of a
    // captured ray grows with |p|^2 near the horizon, docs/physics.md, so it is not
    // checked here: measured 2.3e-4 dopri5, 1.0 gl4, 12.9 rk4.)
    const int centre = fateAt(f, n / 2, n / 2);
    if (std::string(method) == "euler") EXPECT_TRUE(centre == 1 || centre == 4) << centre;
    else EXPECT_EQ(centre, 1) << method << ": the on-axis ray falls into the hole";
  }
  const Film f = renderText(kKerrPoleOn, {}, n, n);
  float worst = 0;
  int escaped = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      if (fateAt(f, i, j) == 0) {
        ++escaped;
        worst = std::max(worst, f.at(Aov::Constraint, i, j));
      }
  EXPECT_GT(escaped, n * n / 2);
  EXPECT_LT(worst, 1e-6f);
}

// A ray traced exactly along the axis from outside, outward and inward, by every method:
// finite end state, and the inward one captured.
TEST(KerrAxis, ExactlyOnAxisRaysStayFinite) {
  Scene scene = parseScene(kKerrPoleOn, "stability.toml", withSize({}, 8, 8));
  for (IntegratorKind m :
       {IntegratorKind::Euler, IntegratorKind::Rk4, IntegratorKind::Gl4, IntegratorKind::Dopri5}) {
    scene.integrator.method = m;
    CpuRenderer renderer(scene);
    const TraceResult in = renderer.traceFrom(dvec3(0, 20, 0), dvec3(0, -1, 0), false);
    const TraceResult out = renderer.traceFrom(dvec3(0, 3, 0), dvec3(0, 1, 0), false);
    // Euler: flagged as a numerical failure on the way in (constraint blown), never a
    // wrong escape.
    if (m == IntegratorKind::Euler)
      EXPECT_TRUE(in.fate == Fate::Captured || in.fate == Fate::NumericalFailure) << in.reason;
    else EXPECT_EQ(static_cast<int>(in.fate), 1) << static_cast<int>(m) << " " << in.reason;
    EXPECT_EQ(static_cast<int>(out.fate), 0) << static_cast<int>(m) << " " << out.reason;
    for (const TraceResult* t : {&in, &out}) {
      for (int k = 0; k < 4; ++k) {
        EXPECT_TRUE(std::isfinite(t->state.x[k])) << static_cast<int>(m);
        EXPECT_TRUE(std::isfinite(t->state.p[k])) << static_cast<int>(m);
      }
      EXPECT_TRUE(std::isfinite(t->constraintMax));
    }
    EXPECT_LT(out.constraintMax, 1e-6) << static_cast<int>(m);
    EXPECT_NEAR(out.escapeDirection.y, 1.0, 1e-9) << static_cast<int>(m);
  }
}

// The safe defaults stay healthy in the hard regimes too: dopri5 at 1e-8 never fails,
// never runs out of budget, and keeps the constraint below 1e-6 outside captured pixels.
TEST(SafeDefaults, Dopri5IsHealthyInEveryRegime) {
  for (const Regime& r : kRegimes) {
    const Film f =
        renderText(r.toml, {"integrator.method=dopri5", "integrator.tolerance=1e-8"}, 31, 17);
    expectWellFormed(f, r.name);
    int bad = 0;
    float worst = 0;
    for (int j = 0; j < f.height(); ++j)
      for (int i = 0; i < f.width(); ++i) {
        const int fate = fateAt(f, i, j);
        bad += fate == 3 || fate == 4;
        if (fate != 1) worst = std::max(worst, f.at(Aov::Constraint, i, j));
      }
    EXPECT_EQ(bad, 0) << r.name;
    EXPECT_LT(worst, 1e-6f) << r.name;
  }
}

// And on the shipped scenes (scenes/validation, scenes/demo.toml), at tiny size.
TEST(SafeDefaults, Dopri5IsHealthyOnTheShippedScenes) {
  namespace fs = std::filesystem;
  std::vector<fs::path> files = {fs::path(BENDRAY_SOURCE_DIR) / "scenes/demo.toml"};
  for (const auto& e : fs::directory_iterator(fs::path(BENDRAY_SOURCE_DIR) / "scenes/validation"))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  ASSERT_GE(files.size(), 3u);
  for (const fs::path& file : files) {
    const Scene scene = loadScene(file, {"render.width=48", "render.height=27",
                                         "integrator.method=dopri5", "integrator.tolerance=1e-8"});
    CpuRenderer renderer(scene);
    RenderOptions opt;
    opt.quiet = true;
    opt.threads = 2;
    const Film f = renderer.render(opt);
    expectWellFormed(f, file.filename().string());
    int bad = 0;
    float worst = 0;
    for (int j = 0; j < f.height(); ++j)
      for (int i = 0; i < f.width(); ++i) {
        const int fate = fateAt(f, i, j);
        bad += fate == 3 || fate == 4;
        if (fate != 1) worst = std::max(worst, f.at(Aov::Constraint, i, j));
      }
    EXPECT_EQ(bad, 0) << file.filename();
    EXPECT_LT(worst, 1e-6f) << file.filename();
  }
}

// Three masses 6 M apart: where the superposed Kerr-Schild terms sum past one, the
// superposed metric has a common horizon outside every single capture sphere. Rays
// falling toward it used to freeze there (step size underflow, constraint 1e25-1e34, fate
// 4); the capture test now calls sum f >= 1 a capture (Spacetime::capturedBy), so the
// cluster shows a black common shadow. Every pixel is captured or escaped with a healthy
// constraint.
TEST(FailureRegimes, CloseMassesCommonHorizonCaptures) {
  const int w = 31, h = 17;
  const Film f = renderText(kCloseMasses, {}, w, h);
  int captured = 0, escapedHealthy = 0;
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const int fate = fateAt(f, i, j);
      captured += fate == 1;
      escapedHealthy += fate == 0 && f.at(Aov::Constraint, i, j) < 1e-6f;
    }
  EXPECT_EQ(captured + escapedHealthy, w * h);
  EXPECT_GT(captured, w * h / 3);
  // The ray aimed at the first hole that used to freeze 3.3 M from it (outside its 2.5 M
  // capture sphere, where f0 + f1 + f2 > 1) is captured there.
  const Scene scene = parseScene(kCloseMasses, "stability.toml", withSize({}, 8, 8));
  CpuRenderer renderer(scene);
  const TraceResult t = renderer.traceFrom(dvec3(0, 1.7, -25), dvec3(-3, -1.7, 25), false);
  EXPECT_EQ(static_cast<int>(t.fate), 1) << t.reason;
}

// Bugs the stability maps found, fixed; these hold the fixes.

// A static camera at r = 2.2 M is inside the capture threshold r+ + (r_ph - r+)/2 = 2.5 M,
// so the tracer calls every ray captured after one step, even one sent radially outward,
// which escapes: the whole image is black.
TEST(FixedBugs, CameraInsideTheCaptureThresholdSeesTheSky) {
  const Scene scene = parseScene(kNearHorizon, "stability.toml", withSize({}, 8, 8));
  CpuRenderer renderer(scene);
  const TraceResult out = renderer.traceFrom(dvec3(0, 0, -2.2), dvec3(0, 0, -1), false);
  EXPECT_EQ(static_cast<int>(out.fate), 0);
  const Film f = renderText(kNearHorizon, {}, 15, 9);
  int escaped = 0;
  for (float v : f.plane(Aov::Fate)) escaped += static_cast<int>(v) == 0;
  EXPECT_GT(escaped, 0);
}

// The common horizon of close masses: dopri5 should capture, not fail.
TEST(FixedBugs, CloseMassesAreCapturedNotNumericalFailures) {
  const Film f = renderText(kCloseMasses, {}, 31, 17);
  int failed = 0;
  for (float v : f.plane(Aov::Fate)) failed += static_cast<int>(v) == 4;
  EXPECT_EQ(failed, 0);
}

// Euler there: the blown constraint (> 3.4e38) is written to the float AOV as +inf.
TEST(FixedBugs, CloseMassesKeepTheConstraintAovFinite) {
  for (const auto& [method, o] : kMethods)
    expectWellFormed(renderText(kCloseMasses, o, 15, 9), std::string("close_masses ") + method);
}
