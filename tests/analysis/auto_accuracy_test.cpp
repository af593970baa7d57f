// spacetime.model = "auto" meets its target (docs/accuracy.md): small renders with the auto
// choice against a converged reference (all masses, kerr model, dopri5 1e-12, a tight
// segment tolerance), escape and hit-point errors in pixels from the analysis code
// (compareFilms), for dopri5 (auto's method) and for rk4 (auto's step).
#include "analysis/compare.h"
#include "cpu/cpu_renderer.h"
#include "loader/scene_loader.h"
#include "spacetime/model_choice.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace bendray {
namespace {

struct Measured {
  ModelKind model;
  double p99 = 0, mean = 0, fateDisagreement = 0;
  std::int64_t hits = 0;  // pixels that hit the same object in both
  double hitP99 = 0, hitMean = 0;
  double stepsPerPixel = 0;
  IntegratorSettings integrator;  // what auto chose
};

const char* kHeader = R"(
[render]
width = 48
height = 27
[camera]
position = [0, 2, -30]
look_at = [0, 0, 0]
up = [0, 1, 0]
fov = 40
[background]
type = "checker"
color = [0.05, 0.05, 0.08]
color2 = [0.6, 0.6, 0.7]
size = 10
)";

Scene load(const std::string& body, const std::vector<std::string>& overrides) {
  return parseScene(std::string(kHeader) + body, "auto_accuracy.toml", overrides);
}

Film renderFilm(const Scene& scene, RenderStats* stats = nullptr) {
  CpuRenderer renderer(scene);
  RenderOptions opt;
  opt.quiet = true;
  return renderer.render(opt, stats);
}

Measured measure(const std::string& body, double accuracy, const Film& reference,
                 std::vector<std::string> extra = {}) {
  extra.push_back("spacetime.model=\"auto\"");
  extra.push_back("render.accuracy=" + std::to_string(accuracy));
  const Scene scene = load(body, extra);
  RenderStats stats;
  const Film film = renderFilm(scene, &stats);
  const CompareResult r = compareFilms(reference, film);
  EXPECT_TRUE(r.hitMeasured) << r.hitNote;
  Measured m;
  m.model = resolveModel(scene);
  m.p99 = r.escapeErrorPixels.p99;
  m.mean = r.escapeErrorPixels.mean;
  m.fateDisagreement = r.fateDisagreement;
  m.hits = r.hitErrorPixels.count;
  m.hitP99 = r.hitErrorPixels.p99;
  m.hitMean = r.hitErrorPixels.mean;
  m.stepsPerPixel = static_cast<double>(stats.steps) / (scene.render.width * scene.render.height);
  m.integrator = applyAutoChoice(scene).integrator;
  return m;
}

Film referenceFilm(const std::string& body) {
  return renderFilm(load(body, {"spacetime.model=\"kerr\"", "integrator.method=\"dopri5\"",
                                "integrator.tolerance=1e-12", "integrator.max_steps=100000",
                                "integrator.segment_tolerance=1e-5"}));
}

// A hole in view that spins fast, and a mass that is only far off frame.
const char* kStrong = R"(
[spacetime]
model = "kerr"
[[spacetime.masses]]
position = [0, 0, 0]
mass = 1
spin = 0.9
)";
const char* kWeak = R"(
[spacetime]
model = "kerr"
[[spacetime.masses]]
position = [20000, 0, -30]
mass = 1
spin = 0.5
)";
const char* kDistantKerr = R"(
[spacetime]
model = "kerr"
[[spacetime.masses]]
position = [0, 0, 0]
mass = 1
[[spacetime.masses]]
position = [2000, 0, -30]
mass = 1
spin = 0.9
)";

// Geometry near a mass: a thin disk around a spinning hole in view and a lit sphere 6.4 M
// beside it, seen partly through the hole's lensing.
const char* kNearGeometry = R"(
[spacetime]
model = "kerr"
[[spacetime.masses]]
position = [0, 0, 0]
mass = 1
spin = 0.9
axis = [0, 1, 0]
[[materials]]
name = "hot"
type = "emissive"
color = [1.0, 0.6, 0.2]
emission = 2
[[materials]]
name = "white"
type = "diffuse"
color = [0.8, 0.8, 0.8]
[[lights]]
type = "point"
position = [10, 15, -20]
intensity = 600
[[objects]]
type = "disk"
around = 0
inner = 6
outer = 12
material = "hot"
[[objects]]
type = "sphere"
center = [5, 1, 4]
radius = 1.5
material = "white"
)";

TEST(AutoAccuracy, WeakFieldGetsACheaperModelThanStrongFieldAndBothMeetTheTarget) {
  const double accuracy = 0.25;
  const Measured strong = measure(kStrong, accuracy, referenceFilm(kStrong));
  const Measured weak = measure(kWeak, accuracy, referenceFilm(kWeak));
  const Measured distant = measure(kDistantKerr, accuracy, referenceFilm(kDistantKerr));
  EXPECT_EQ(strong.model, ModelKind::Kerr);
  EXPECT_EQ(weak.model, ModelKind::Flat);
  EXPECT_EQ(distant.model, ModelKind::Schwarzschild);
  // The target: the p99 escape error in pixels below render.accuracy.
  EXPECT_LT(strong.p99, accuracy);
  EXPECT_LT(weak.p99, accuracy);
  EXPECT_LT(distant.p99, accuracy);
  // Fates agree except at a few shadow-edge pixels.
  EXPECT_LT(strong.fateDisagreement, 0.01);
  EXPECT_EQ(weak.fateDisagreement, 0);
  EXPECT_LT(distant.fateDisagreement, 0.01);
  // Flat rays take no integration steps; the strong field takes many.
  EXPECT_LT(weak.stepsPerPixel, 1.0);
  EXPECT_GT(strong.stepsPerPixel, 10.0);
  std::printf(
      "strong: p99 %.3g px mean %.3g px, %.1f steps/px; weak: p99 %.3g px; distant kerr: p99 %.3g px, "
      "%.1f steps/px\n",
      strong.p99, strong.mean, strong.stepsPerPixel, weak.p99, distant.p99, distant.stepsPerPixel);
}

TEST(AutoAccuracy, TighteningTheTargetNeverMakesTheErrorWorse) {
  const Film reference = referenceFilm(kStrong);
  double previousP99 = 1e300, previousMean = 1e300, previousSteps = 0;
  for (double accuracy : {1.0, 0.25, 0.05}) {
    const Measured m = measure(kStrong, accuracy, reference);
    std::printf("accuracy %.3g px: p99 %.3g px, mean %.3g px, %.1f steps/px\n", accuracy, m.p99,
                m.mean, m.stepsPerPixel);
    EXPECT_LT(m.p99, accuracy);
    EXPECT_LE(m.p99, previousP99);
    EXPECT_LE(m.mean, previousMean);
    EXPECT_GE(m.stepsPerPixel, previousSteps);  // and it costs more
    previousP99 = m.p99;
    previousMean = m.mean;
    previousSteps = m.stepsPerPixel;
  }
}

TEST(AutoAccuracy, HitPointsNearAMassMeetTheTarget) {
  // dopri5 with auto's tolerance, on a disk around a hole and a sphere beside it: the hit
  // points (the angle they subtend at the camera against the reference's) meet the
  // target as the escape directions do.
  const Film reference = referenceFilm(kNearGeometry);
  for (double accuracy : {1.0, 0.25}) {
    const Measured m = measure(kNearGeometry, accuracy, reference);
    std::printf(
        "dopri5, accuracy %.3g px: escape p99 %.3g px; hit points over %lld pixels: p99 %.3g px, mean %.3g px; "
        "fates differ %.2f%%\n",
        accuracy, m.p99, static_cast<long long>(m.hits), m.hitP99, m.hitMean,
        100 * m.fateDisagreement);
    EXPECT_EQ(m.model, ModelKind::Kerr);
    EXPECT_GT(m.hits, 100);  // the disk and the sphere cover a good part of the frame
    EXPECT_LT(m.hitP99, accuracy);
    EXPECT_LT(m.p99, accuracy);
    EXPECT_LT(m.fateDisagreement, 0.01);
  }
}

TEST(AutoAccuracy, FixedStepRuleInvertsTheMeasuredBound) {
  // rk4 with the default step: auto takes the largest step whose bound C step^4 meets a
  // sixth of the target, capped at kMaxFixedStep, and the budget that step needs.
  for (double accuracy : {1.0, 0.05, 0.01, 1e-4}) {
    const Scene s = load(kStrong, {"spacetime.model=\"auto\"", "integrator.method=\"rk4\"",
                                   "render.accuracy=" + std::to_string(accuracy)});
    const AutoChoice c = chooseAuto(s);
    const FixedStepFit fit = fixedStepFit(IntegratorKind::Rk4);
    const double free = std::pow(c.target / 6 / fit.scale, 1.0 / fit.power);
    const IntegratorSettings& i = c.integrator.settings;
    EXPECT_EQ(i.method, IntegratorKind::Rk4);
    EXPECT_TRUE(c.integrator.stepChosen);
    EXPECT_NEAR(i.step, std::clamp(free, kMinFixedStep, kMaxFixedStep), 1e-15);
    if (free <= kMaxFixedStep && free >= kMinFixedStep) {
      EXPECT_NEAR(c.integrator.expectedErrorRadians, c.target / 6, 1e-9 * c.target);
    }
    EXPECT_EQ(c.integrator.stepClamped, free < kMinFixedStep);
    EXPECT_EQ(
        i.maxSteps,
        std::max(1000, static_cast<int>(std::ceil(kBudgetSafety * kFixedStepWorstSteps / i.step))));
    const std::string text = explainChoice(c);
    EXPECT_NE(text.find(fmt::format("integrator: rk4 (scene), step {:.4g} (auto)", i.step)),
              std::string::npos)
        << text;
    EXPECT_NE(text.find("step rule: p99 escape and hit error <="), std::string::npos) << text;
  }
  // A step the scene sets is kept, with its budget; so is an explicit model's.
  const Scene kept = load(
      kStrong, {"spacetime.model=\"auto\"", "integrator.method=\"rk4\"", "integrator.step=0.2"});
  EXPECT_EQ(applyAutoChoice(kept).integrator.step, 0.2);
  EXPECT_EQ(applyAutoChoice(kept).integrator.maxSteps, 20000);
  EXPECT_NE(explainChoice(chooseAuto(kept)).find("step 0.2 (scene)"), std::string::npos);
  const Scene explicitModel = load(kStrong, {"integrator.method=\"rk4\""});
  EXPECT_EQ(applyAutoChoice(explicitModel).integrator.step, IntegratorSettings{}.step);
  // gl4 and euler have rules of their own; dopri5 has none. Euler cannot meet a usual
  // target at any affordable step: auto takes the smallest step and says so.
  EXPECT_GT(fixedStepFit(IntegratorKind::Gl4).scale, 0);
  EXPECT_LT(fixedStepFit(IntegratorKind::Gl4).scale, fixedStepFit(IntegratorKind::Rk4).scale);
  EXPECT_EQ(fixedStepFit(IntegratorKind::Euler).power, 1);
  EXPECT_EQ(fixedStepFit(IntegratorKind::Dopri5).scale, 0);
  const AutoChoice euler =
      chooseAuto(load(kStrong, {"spacetime.model=\"auto\"", "integrator.method=\"euler\""}));
  EXPECT_TRUE(euler.integrator.stepClamped);
  EXPECT_EQ(euler.integrator.settings.step, kMinFixedStep);
  EXPECT_NE(explainChoice(euler).find("the target is not met"), std::string::npos)
      << explainChoice(euler);
}

TEST(AutoAccuracy, Rk4StepMeetsTheTargetAndTighteningNeverMakesItWorse) {
  // rk4 with auto's step on geometry near a mass: escape and hit-point p99 below the
  // target at every target, both no worse as the target tightens, and the cost no lower.
  const Film reference = referenceFilm(kNearGeometry);
  double previousP99 = 1e300, previousHit = 1e300, previousSteps = 0, previousStep = 1e300;
  for (double accuracy : {0.25, 0.05, 0.01}) {
    const Measured m = measure(kNearGeometry, accuracy, reference, {"integrator.method=\"rk4\""});
    std::printf(
        "rk4, accuracy %.3g px: step %.4g, escape p99 %.3g px, hit points over %lld pixels: p99 %.3g px; "
        "fates differ %.2f%%, %.1f steps/px\n",
        accuracy, m.integrator.step, m.p99, static_cast<long long>(m.hits), m.hitP99,
        100 * m.fateDisagreement, m.stepsPerPixel);
    EXPECT_EQ(m.integrator.method, IntegratorKind::Rk4);
    EXPECT_LE(m.integrator.step, previousStep);
    EXPECT_GT(m.hits, 100);
    EXPECT_LT(m.p99, accuracy);
    EXPECT_LT(m.hitP99, accuracy);
    EXPECT_LT(m.fateDisagreement, 0.01);
    EXPECT_LE(m.p99, previousP99);
    EXPECT_LE(m.hitP99, previousHit);
    EXPECT_GE(m.stepsPerPixel, previousSteps);
    previousP99 = m.p99;
    previousHit = m.hitP99;
    previousSteps = m.stepsPerPixel;
    previousStep = m.integrator.step;
  }
}

}  // namespace
}  // namespace bendray
