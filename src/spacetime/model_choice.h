// Resolving `spacetime.model = "auto"`: model no more than a scene needs (docs/accuracy.md).
//
// The target is eps = render.accuracy x pixel angle (radians), the allowed error of escape
// directions and hit points. Per mass, auto decides from first-order bounds on what the
// mass can do to any ray of the frame:
//   * ignore it (drop it from the mass list) when its largest bending anywhere in the frame
//     stays below its share of eps;
//   * Schwarzschild (zero its spin) when the spin's largest effect stays below its share;
//   * Kerr otherwise.
// The global model is then kerr if any kept mass spins, schwarzschild if masses remain and
// flat if none. It also fills the CPU integrator settings the scene left at their built-in
// defaults (method, tolerance or, for a fixed-step method, the step, segment tolerance,
// step budget) from eps. An explicit model
// (anything but auto) is used exactly as given, masses and integrator untouched.
#pragma once

#include "scene/scene.h"

#include <string>
#include <vector>

namespace bendray {

enum class MassAction { Ignore, Schwarzschild, Kerr };
const char* toString(MassAction);

// The shares of eps (docs/accuracy.md "The target and its budget"); they sum to 2/3 of eps.
inline constexpr double kIgnoreShare = 0.25;            // all ignored masses together
inline constexpr double kSpinShare = 0.25;              // all zeroed spins together
inline constexpr double kIntegrationShare = 1.0 / 6.0;  // integration: the fit, safety 3
// A mass some ray of the frame can pass within this many masses is never ignored.
inline constexpr double kNeverIgnoreWithin = 100.0;

// The measured relation of integration error to dopri5 tolerance (docs/accuracy.md):
// p99 escape error in radians <= kToleranceErrorScale x tolerance^kToleranceErrorPower over
// the validation and library scenes (the worst scene's constant).
inline constexpr double kToleranceErrorScale = 1270.0;
inline constexpr double kToleranceErrorPower = 1.06;
// Worst ray's steps at tolerance tol: kBudgetScale x tol^(-kBudgetPower), measured; the
// budget is kBudgetSafety times that.
inline constexpr double kBudgetScale = 12.0;
inline constexpr double kBudgetPower = 0.2;
inline constexpr double kBudgetSafety = 4.0;

// Fixed-step methods (rk4, gl4, euler; h = step x distance to the nearest mass): the
// measured relation of the p99 error of escape directions and hit points, in radians, to
// integrator.step, error <= scale x step^power for steps up to kMaxFixedStep over the
// validation and library scenes (the worst scene's constant; docs/accuracy.md). Auto
// takes the largest step whose bound meets the integration share of eps, no larger than
// kMaxFixedStep (the largest measured step at which no fate differs) and no smaller than
// kMinFixedStep.
struct FixedStepFit {
  double scale = 0, power = 0;
};
FixedStepFit fixedStepFit(IntegratorKind method);  // scale 0 for adaptive methods
inline constexpr double kRk4StepScale = 2.6;       // power 4 (worst: the bunny at r = 4.5 M)
inline constexpr double kGl4StepScale = 1.4;       // power 4 (worst: the bunny)
// Euler's p99 does not fall as step^1 over the measured steps 0.05 ... 0.002 (shadow-edge
// rays dominate it); the worst constant, at the smallest step, is taken and flagged as an
// extrapolation. Every usual target then asks for a step below kMinFixedStep.
inline constexpr double kEulerStepScale = 76.0;  // power 1
inline constexpr double kMaxFixedStep = 0.1;
inline constexpr double kMinFixedStep = 1e-4;
// Worst ray's steps at a fixed step s: kFixedStepWorstSteps / s (measured); the budget is
// kBudgetSafety times that.
inline constexpr double kFixedStepWorstSteps = 92.0;

struct MassChoice {
  int index = 0;  // into Scene::spacetime.masses
  double mass = 0, spin = 0;
  double distance = 0;         // from the camera
  double closestApproach = 0;  // smallest b any ray of the frame can have (0: in view)
  bool inView = false;         // inside the view cone, or reachable by mirror bounces
  bool holdsDisk = false;      // a disk lies around it (never ignored: the disk needs it)
  double bending = 0;          // bound on its largest bending in the frame, radians
  double spinEffect = 0;       // bound on the spin's largest effect, radians
  MassAction action = MassAction::Kerr;
  std::string reason;
};

struct IntegratorChoice {
  IntegratorSettings settings;  // what the CPU renderer will use
  bool methodChosen = false, toleranceChosen = false, stepChosen = false, segmentChosen = false,
       budgetChosen = false;
  bool stepClamped = false;         // the fixed step hit kMinFixedStep or kMaxFixedStep
  double expectedErrorRadians = 0;  // p99 escape and hit error predicted by the fit
  double worstSteps = 0;            // the fit's worst ray at the chosen tolerance or step
};

struct AutoChoice {
  bool automatic = false;  // the scene said auto
  ModelKind model = ModelKind::Flat;
  double pixelAngle = 0;                      // radians (2 atan(tan(fov/2)/height), the camera's)
  double target = 0;                          // eps, radians
  double ignoredBending = 0, zeroedSpin = 0;  // sums used of the shares, radians
  std::vector<MassChoice> masses;
  IntegratorChoice integrator;
};

// The decisions for a scene, without changing it. For an explicit model only `model`,
// `pixelAngle`, `target` and the integrator (as given) are filled.
AutoChoice chooseAuto(const Scene& scene);

// The scene as the renderers should see it: for auto, ignored masses dropped (disk
// `around` and sphere `object` links kept consistent), negligible spins zeroed, the model
// set to the resolved kind and (with chooseIntegrator, the CPU backend) unspecified
// integrator settings filled. Other scenes are returned unchanged.
Scene applyAutoChoice(const Scene& scene, bool chooseIntegrator = true);

// The model a scene renders with. For auto, the resolved kind of chooseAuto (callers that
// build a spacetime from the masses must use applyAutoChoice's scene).
ModelKind resolveModel(const Scene& scene);

// Human-readable account of the choice (bendray render --explain).
std::string explainChoice(const AutoChoice& choice);

}  // namespace bendray
