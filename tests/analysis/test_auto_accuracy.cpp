// spacetime.model = "auto" meets its target (docs/accuracy.md): small renders with the auto
// choice against a converged reference (all masses, kerr model, dopri5 1e-12), escape
// errors in pixels from the analysis code (compareFilms).
#include "analysis/compare.h"
#include "cpu/cpu_renderer.h"
#include "scene/scene_loader.h"
#include "spacetime/model_choice.h"

#include <gtest/gtest.h>

#include <string>

namespace bendray {
namespace {

struct Measured {
  ModelKind model;
  double p99 = 0, mean = 0, fateDisagreement = 0;
  double stepsPerPixel = 0;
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

Measured measure(const std::string& body, double accuracy, const Film& reference) {
  const Scene scene = load(body, {"spacetime.model=\"auto\"", "render.accuracy=" + std::to_string(accuracy)});
  RenderStats stats;
  const Film film = renderFilm(scene, &stats);
  const CompareResult r = compareFilms(reference, film);
  Measured m;
  m.model = resolveModel(scene);
  m.p99 = r.escapeErrorPixels.p99;
  m.mean = r.escapeErrorPixels.mean;
  m.fateDisagreement = r.fateDisagreement;
  m.stepsPerPixel = static_cast<double>(stats.steps) / (scene.render.width * scene.render.height);
  return m;
}

Film referenceFilm(const std::string& body) {
  return renderFilm(load(body, {"spacetime.model=\"kerr\"", "integrator.tolerance=1e-12",
                                "integrator.max_steps=100000"}));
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
  std::printf("strong: p99 %.3g px mean %.3g px, %.1f steps/px; weak: p99 %.3g px; distant kerr: p99 %.3g px, "
              "%.1f steps/px\n", strong.p99, strong.mean, strong.stepsPerPixel, weak.p99, distant.p99,
              distant.stepsPerPixel);
}

TEST(AutoAccuracy, TighteningTheTargetNeverMakesTheErrorWorse) {
  const Film reference = referenceFilm(kStrong);
  double previousP99 = 1e300, previousMean = 1e300, previousSteps = 0;
  for (double accuracy : {1.0, 0.25, 0.05}) {
    const Measured m = measure(kStrong, accuracy, reference);
    std::printf("accuracy %.3g px: p99 %.3g px, mean %.3g px, %.1f steps/px\n", accuracy, m.p99, m.mean, m.stepsPerPixel);
    EXPECT_LT(m.p99, accuracy);
    EXPECT_LE(m.p99, previousP99);
    EXPECT_LE(m.mean, previousMean);
    EXPECT_GE(m.stepsPerPixel, previousSteps);  // and it costs more
    previousP99 = m.p99;
    previousMean = m.mean;
    previousSteps = m.stepsPerPixel;
  }
}

}  // namespace
}  // namespace bendray
