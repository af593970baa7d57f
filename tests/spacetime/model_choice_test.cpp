// spacetime.model = "auto": the per-mass decisions and the integrator settings they imply
// (src/spacetime/model_choice.h, docs/accuracy.md). Rendering checks are in
// tests/analysis/auto_accuracy_test.cpp.
#include "spacetime/model_choice.h"
#include "loader/scene_loader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace bendray {
namespace {

// Camera at the origin looking along +z, 64x36, fov 40; `masses` and `extra` appended.
Scene sceneWith(const std::string& model, const std::string& masses,
                const std::string& extra = "") {
  const std::string text = R"(
[render]
width = 64
height = 36
[camera]
position = [0, 0, 0]
look_at = [0, 0, 1]
up = [0, 1, 0]
fov = 40
[spacetime]
model = ")" + model + "\"\n" +
                           masses + extra;
  return parseScene(text, "auto_test.toml");
}

std::string mass(const std::string& position, double m, double spin = 0) {
  return "[[spacetime.masses]]\nposition = " + position + "\nmass = " + std::to_string(m) +
         "\nspin = " + std::to_string(spin) + "\n";
}

double pixelAngle() { return 2 * std::atan(std::tan(20 * kPi / 180) / 36); }
// The view cone's half-angle widened by a pixel (as chooseAuto).
double cone() {
  const double t = std::tan(20 * kPi / 180);
  return std::atan(t * std::sqrt((64.0 / 36) * (64.0 / 36) + 1)) + pixelAngle();
}

TEST(ModelChoice, ExplicitModelIsUsedExactlyAsGiven) {
  Scene s = sceneWith("kerr", mass("[9000, 0, 0]", 1, 0.5) + "[integrator]\ntolerance = 1e-8\n");
  const Scene out = applyAutoChoice(s);
  EXPECT_EQ(out.spacetime.model, ModelKind::Kerr);
  ASSERT_EQ(out.spacetime.masses.size(), 1u);
  EXPECT_EQ(out.spacetime.masses[0].spin, 0.5);
  EXPECT_EQ(out.integrator.tolerance, 1e-8);
  EXPECT_EQ(out.integrator.maxSteps, 20000);
  EXPECT_EQ(resolveModel(s), ModelKind::Kerr);
}

TEST(ModelChoice, FarOffFrameMassIsIgnoredAndItsBendingBoundIsEinsteinsAtTheConeEdge) {
  // A mass 90 degrees off the view axis at distance D: the closest straight ray of the
  // cone passes at b = D sin(90 deg - cone'), cone' also widened by 2M/D.
  const double D = 20000;
  const Scene s = sceneWith("auto", mass("[20000, 0, 0]", 1));
  const AutoChoice c = chooseAuto(s);
  ASSERT_EQ(c.masses.size(), 1u);
  const double b = D * std::sin(kPi / 2 - (cone() + 2 / D));
  EXPECT_NEAR(c.masses[0].closestApproach, b, 1e-9 * b);
  const double bending = 4 / b + 15 * kPi / 4 / (b * b) + 2 / D;
  EXPECT_NEAR(c.masses[0].bending, bending, 1e-12);
  EXPECT_NEAR(c.pixelAngle, pixelAngle(), 1e-15);
  EXPECT_NEAR(c.target, 0.25 * pixelAngle(), 1e-15);
  EXPECT_LT(bending, kIgnoreShare * c.target);
  EXPECT_EQ(c.masses[0].action, MassAction::Ignore);
  EXPECT_EQ(c.model, ModelKind::Flat);
  EXPECT_TRUE(applyAutoChoice(s).spacetime.masses.empty());

  // Ten times closer, its bending exceeds the share: kept (no spin: schwarzschild).
  const AutoChoice near = chooseAuto(sceneWith("auto", mass("[2000, 0, 0]", 1)));
  EXPECT_GT(near.masses[0].bending, kIgnoreShare * near.target);
  EXPECT_EQ(near.masses[0].action, MassAction::Schwarzschild);
  EXPECT_EQ(near.model, ModelKind::Schwarzschild);
  // A coarser target (accuracy 2 px) lets it go again.
  Scene coarse = sceneWith("auto", mass("[2000, 0, 0]", 1), "[integrator]\n");
  coarse.render.accuracy = 2;
  EXPECT_EQ(chooseAuto(coarse).model, ModelKind::Flat);
}

TEST(ModelChoice, AMassInViewOrWithin100MOfARayIsNeverIgnored) {
  // A tiny mass straight ahead: in view, kept whatever its bending elsewhere.
  const AutoChoice ahead = chooseAuto(sceneWith("auto", mass("[0, 0, 50000]", 1e-6)));
  EXPECT_TRUE(ahead.masses[0].inView);
  EXPECT_EQ(ahead.masses[0].closestApproach, 0);
  EXPECT_EQ(ahead.masses[0].action, MassAction::Schwarzschild);
  // A tiny mass beside the frame with rays passing within 100 M of it.
  const double b = 50 * 1e-6;  // 50 M
  const double D = b / std::sin(kPi / 2 - cone());
  std::string position = "[";
  position += std::to_string(D);
  position += ", 0, 0]";
  Scene s = sceneWith("auto", mass(position, 1e-6));
  s.render.accuracy = 1e6;  // its bending fits any share
  const AutoChoice c = chooseAuto(s);
  EXPECT_LT(c.masses[0].closestApproach, kNeverIgnoreWithin * 1e-6);
  EXPECT_EQ(c.masses[0].action, MassAction::Schwarzschild);
}

TEST(ModelChoice, DistantKerrHoleLosesItsSpinAVisibleOneKeepsIt) {
  // Off frame at b ~ 1300 M: 4 a M / b^2 = 2e-6 rad, far below the spin share; its mass
  // still bends by ~3e-3 rad, above the ignore share.
  const AutoChoice far = chooseAuto(sceneWith("auto", mass("[2000, 0, 0]", 1, 0.9)));
  const double b = far.masses[0].closestApproach;
  EXPECT_NEAR(far.masses[0].spinEffect, 4 * 0.9 / (b * b), 1e-15);
  EXPECT_EQ(far.masses[0].action, MassAction::Schwarzschild);
  EXPECT_EQ(far.model, ModelKind::Schwarzschild);
  const Scene applied = applyAutoChoice(sceneWith("auto", mass("[2000, 0, 0]", 1, 0.9)));
  ASSERT_EQ(applied.spacetime.masses.size(), 1u);
  EXPECT_EQ(applied.spacetime.masses[0].spin, 0);
  EXPECT_EQ(applied.spacetime.model, ModelKind::Schwarzschild);
  // In view, spin 0.05: its effect, bounded by spin rad at b = 2M, is ~10 pixels.
  const AutoChoice seen = chooseAuto(sceneWith("auto", mass("[0, 0, 30]", 1, 0.05)));
  EXPECT_NEAR(seen.masses[0].spinEffect, 0.05, 1e-15);
  EXPECT_EQ(seen.masses[0].action, MassAction::Kerr);
  EXPECT_EQ(seen.model, ModelKind::Kerr);
}

TEST(ModelChoice, DroppingAMassKeepsDiskLinksAndNeverDropsADisksMass) {
  const std::string masses =
      mass("[-30000, 0, 0]", 1e-3) + mass("[0, 0, 40000]", 1e-3) + mass("[30000, 0, 0]", 1);
  const std::string extra = R"(
[[materials]]
name = "hot"
type = "emissive"
[[objects]]
type = "disk"
around = 2
inner = 6
outer = 10
material = "hot"
)";
  // mass 2 lies off frame far enough to be ignored, but a disk lies around it.
  const Scene s = sceneWith("auto", masses, extra);
  const AutoChoice c = chooseAuto(s);
  EXPECT_EQ(c.masses[0].action, MassAction::Ignore);
  EXPECT_EQ(c.masses[1].action, MassAction::Schwarzschild);  // in view
  EXPECT_TRUE(c.masses[2].holdsDisk);
  EXPECT_EQ(c.masses[2].action, MassAction::Schwarzschild);
  const Scene out = applyAutoChoice(s);
  ASSERT_EQ(out.spacetime.masses.size(), 2u);
  EXPECT_EQ(out.objects[0].around, 1);
  EXPECT_EQ(out.spacetime.masses[1].position.x, 30000);
}

TEST(ModelChoice, MirrorsPutEveryMassInView) {
  const std::string extra = R"(
[[materials]]
name = "m"
type = "mirror"
[[objects]]
type = "sphere"
center = [0, 0, 10]
radius = 1
material = "m"
)";
  const AutoChoice c = chooseAuto(sceneWith("auto", mass("[20000, 0, 0]", 1), extra));
  EXPECT_TRUE(c.masses[0].inView);
  EXPECT_EQ(c.masses[0].action, MassAction::Schwarzschild);
}

TEST(ModelChoice, IntegratorDefaultsAreFilledFromTheTargetExplicitValuesWin) {
  Scene s = sceneWith("auto", mass("[0, 0, 30]", 1));
  double previous = 1;
  for (double accuracy : {1.0, 0.25, 0.05}) {
    s.render.accuracy = accuracy;
    const AutoChoice c = chooseAuto(s);
    const IntegratorSettings& i = c.integrator.settings;
    EXPECT_TRUE(c.integrator.toleranceChosen);
    EXPECT_EQ(i.method, IntegratorKind::Dopri5);
    const double expected =
        std::pow(kIntegrationShare * accuracy * pixelAngle() / kToleranceErrorScale,
                 1 / kToleranceErrorPower);
    EXPECT_NEAR(i.tolerance, expected, 1e-12 * expected);
    EXPECT_LT(i.tolerance, previous);
    previous = i.tolerance;
    // The predicted integration error is a sixth of the target.
    EXPECT_NEAR(c.integrator.expectedErrorRadians, c.target / 6, 1e-9 * c.target);
    // Segment tolerance: the target's footprint at the hole's distance, 30.
    EXPECT_NEAR(i.segmentTolerance, c.target * 30, 1e-12);
    // Budget: four times the worst ray's fitted steps, at least 1000.
    EXPECT_EQ(i.maxSteps,
              std::max(1000, static_cast<int>(std::ceil(kBudgetSafety * kBudgetScale *
                                                        std::pow(i.tolerance, -kBudgetPower)))));
  }
  // Values the scene sets (other than the built-in defaults) are kept.
  Scene explicitSettings = sceneWith("auto", mass("[0, 0, 30]", 1),
                                     "[integrator]\ntolerance = 1e-9\nmax_steps = 5000\n");
  const IntegratorSettings i = applyAutoChoice(explicitSettings).integrator;
  EXPECT_EQ(i.tolerance, 1e-9);
  EXPECT_EQ(i.maxSteps, 5000);
  Scene rk4 =
      sceneWith("auto", mass("[0, 0, 30]", 1), "[integrator]\nmethod = \"rk4\"\nstep = 0.1\n");
  const IntegratorSettings j = applyAutoChoice(rk4).integrator;
  EXPECT_EQ(j.method, IntegratorKind::Rk4);
  EXPECT_EQ(j.step, 0.1);
  EXPECT_EQ(j.maxSteps, 20000);
  // The Vulkan backend takes the model part only.
  EXPECT_EQ(applyAutoChoice(s, false).integrator.tolerance, 1e-8);
}

TEST(ModelChoice, ExplainNamesEveryDecision) {
  const std::string text = explainChoice(
      chooseAuto(sceneWith("auto", mass("[0, 0, 30]", 1, 0.9) + mass("[2000, 0, 0]", 1, 0.9) +
                                       mass("[0, 30000, 0]", 1e-3))));
  EXPECT_NE(text.find("model: auto -> kerr"), std::string::npos) << text;
  EXPECT_NE(text.find("-> kerr (in view"), std::string::npos) << text;
  EXPECT_NE(text.find("-> schwarzschild ("), std::string::npos) << text;
  EXPECT_NE(text.find("-> ignore ("), std::string::npos) << text;
  EXPECT_NE(text.find("tolerance"), std::string::npos) << text;
}

}  // namespace
}  // namespace bendray
