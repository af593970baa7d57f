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
// defaults (method, tolerance, segment tolerance, step budget) from eps. An explicit model
// (anything but auto) is used exactly as given, masses and integrator untouched.
#pragma once

#include "scene/scene.h"

#include <string>
#include <vector>

namespace bendray {

enum class MassAction { Ignore, Schwarzschild, Kerr };
const char* toString(MassAction);

// The shares of eps (docs/accuracy.md "Error budget"); they sum to 2/3 of eps.
inline constexpr double kIgnoreShare = 0.25;       // all ignored masses together
inline constexpr double kSpinShare = 0.25;         // all zeroed spins together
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

struct MassChoice {
  int index = 0;               // into Scene::spacetime.masses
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
  IntegratorSettings settings;     // what the CPU renderer will use
  bool methodChosen = false, toleranceChosen = false, segmentChosen = false, budgetChosen = false;
  double expectedErrorRadians = 0; // p99 escape error predicted by the fit (dopri5)
  double worstSteps = 0;           // the fit's worst ray at the chosen tolerance
};

struct AutoChoice {
  bool automatic = false;  // the scene said auto
  ModelKind model = ModelKind::Flat;
  double pixelAngle = 0;   // radians (2 atan(tan(fov/2)/height), the camera's)
  double target = 0;       // eps, radians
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
