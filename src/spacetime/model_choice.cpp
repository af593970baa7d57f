#include "spacetime/model_choice.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

namespace bendray {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A ball holding an object, or an infinite one (planes, meshes: auto does not load meshes).
struct Ball {
  dvec3 center{0.0};
  double radius = kInf;
};

double distanceToBall(const dvec3& p, const Ball& b) {
  if (!std::isfinite(b.radius)) return 0.0;
  return std::max(0.0, glm::length(p - b.center) - b.radius);
}

Ball objectBall(const Scene& scene, const ObjectSpec& o) {
  switch (o.type) {
    case ObjectKind::Sphere: return {o.center, o.radius};
    case ObjectKind::Disk:
      if (o.around >= 0 && o.around < static_cast<int>(scene.spacetime.masses.size()))
        return {scene.spacetime.masses[static_cast<std::size_t>(o.around)].position, o.outer};
      return {};
    default: return {};
  }
}

// The smallest ball holding both.
Ball merge(const Ball& a, const Ball& b) {
  if (!std::isfinite(a.radius) || !std::isfinite(b.radius)) return {};
  const double d = glm::length(b.center - a.center);
  if (d + b.radius <= a.radius) return a;
  if (d + a.radius <= b.radius) return b;
  const double r = 0.5 * (d + a.radius + b.radius);
  const dvec3 c = a.center + (d > 0 ? (b.center - a.center) / d * (r - a.radius) : dvec3(0.0));
  return {c, r};
}

double pixelAngleOf(const Scene& scene) {
  const double tanHalf = std::tan(0.5 * scene.camera.fov * kPi / 180.0);
  return 2.0 * std::atan(tanHalf / scene.render.height);
}

// Half-angle of the cone around `forward` that holds every pixel direction.
double viewConeHalfAngle(const Scene& scene) {
  const double tanHalf = std::tan(0.5 * scene.camera.fov * kPi / 180.0);
  const double aspect = static_cast<double>(scene.render.width) / scene.render.height;
  return std::atan(tanHalf * std::sqrt(aspect * aspect + 1.0));
}

bool sceneUsesMaterial(const Scene& scene, MaterialKind kind) {
  for (const ObjectSpec& o : scene.objects)
    if (o.material >= 0 && o.material < static_cast<int>(scene.materials.size()) &&
        scene.materials[static_cast<std::size_t>(o.material)].type == kind)
      return true;
  return false;
}

void fillIntegrator(const Scene& scene, double eps, const std::vector<MassSpec>& kept,
                    IntegratorChoice& out) {
  const IntegratorSettings defaults{};
  IntegratorSettings s = scene.integrator;
  if (s.method == defaults.method) {
    s.method = IntegratorKind::Dopri5;
    out.methodChosen = true;
  }
  if (s.method == IntegratorKind::Dopri5 && s.tolerance == defaults.tolerance) {
    // Invert error = C tol^p for the integration share of eps.
    const double tol =
        std::pow(kIntegrationShare * eps / kToleranceErrorScale, 1.0 / kToleranceErrorPower);
    s.tolerance = std::clamp(tol, 1e-12, 1e-3);
    out.toleranceChosen = true;
  }
  const FixedStepFit fit = fixedStepFit(s.method);
  const bool fixedStep = fit.scale > 0;
  if (fixedStep && s.step == defaults.step) {
    // Invert error = C step^p for the integration share of eps: the largest step whose
    // bound meets it, within the measured range.
    const double step = std::pow(kIntegrationShare * eps / fit.scale, 1.0 / fit.power);
    s.step = std::clamp(step, kMinFixedStep, kMaxFixedStep);
    out.stepClamped = step < kMinFixedStep;
    out.stepChosen = true;
  }
  if (s.segmentTolerance == defaults.segmentTolerance) {
    // The renderer's footprint rule: eps x the distance of the nearest mass from the
    // camera, a chord's sagitta seen from the camera. (A third of it, tried first, makes
    // the tracer fail, fate 4, on ~1% of the pixels of the Kerr disk scene: docs/accuracy.md.)
    double dist = kInf;
    for (const MassSpec& m : kept)
      dist = std::min(dist, glm::length(scene.camera.position - m.position));
    if (!std::isfinite(dist)) dist = glm::length(scene.camera.position - scene.camera.lookAt);
    s.segmentTolerance = eps * std::max(dist, 1e-6);
    out.segmentChosen = true;
  }
  if (fixedStep) {
    out.worstSteps = kFixedStepWorstSteps / s.step;
    out.expectedErrorRadians = fit.scale * std::pow(s.step, fit.power);
    // The budget follows the step: chosen with it (a step the scene sets keeps the
    // scene's budget).
    if (out.stepChosen && s.maxSteps == defaults.maxSteps) {
      s.maxSteps = static_cast<int>(
          std::clamp(std::ceil(kBudgetSafety * out.worstSteps), 1000.0, 5000000.0));
      out.budgetChosen = true;
    }
  } else {
    out.worstSteps = kBudgetScale * std::pow(s.tolerance, -kBudgetPower);
    out.expectedErrorRadians = kToleranceErrorScale * std::pow(s.tolerance, kToleranceErrorPower);
    if (s.maxSteps == defaults.maxSteps) {
      s.maxSteps =
          static_cast<int>(std::clamp(std::ceil(kBudgetSafety * out.worstSteps), 1000.0, 200000.0));
      out.budgetChosen = true;
    }
  }
  out.settings = s;
}

}  // namespace

FixedStepFit fixedStepFit(IntegratorKind method) {
  // Measured: docs/accuracy.md "The step relation" (96x54 renders of nine scenes against
  // dopri5 at tolerance 1e-12, the larger of the p99 escape and hit errors).
  switch (method) {
    case IntegratorKind::Rk4: return {kRk4StepScale, 4.0};
    case IntegratorKind::Gl4: return {kGl4StepScale, 4.0};
    case IntegratorKind::Euler: return {kEulerStepScale, 1.0};
    case IntegratorKind::Dopri5: return {};
  }
  return {};
}

const char* toString(MassAction a) {
  switch (a) {
    case MassAction::Ignore: return "ignore";
    case MassAction::Schwarzschild: return "schwarzschild";
    case MassAction::Kerr: return "kerr";
  }
  return "?";
}

AutoChoice chooseAuto(const Scene& scene) {
  AutoChoice c;
  c.pixelAngle = pixelAngleOf(scene);
  c.target = scene.render.accuracy * c.pixelAngle;
  const auto& masses = scene.spacetime.masses;
  if (scene.spacetime.model != ModelKind::Auto) {
    c.model = scene.spacetime.model;
    c.integrator.settings = scene.integrator;
    return c;
  }
  c.automatic = true;
  const double eps = c.target;
  const dvec3 cam = scene.camera.position;
  const dvec3 forward = glm::normalize(scene.camera.lookAt - cam);

  // Secondary rays. Mirror bounces can leave a visible surface in any direction: with a
  // mirror in the scene every mass counts as in view. Shadow rays run between surfaces
  // and lights: they stay inside the ball holding every object and light.
  const bool mirrors = sceneUsesMaterial(scene, MaterialKind::Mirror);
  const bool shadowRays = !scene.lights.empty() && sceneUsesMaterial(scene, MaterialKind::Diffuse);
  std::optional<Ball> shadowBall;
  if (shadowRays) {
    Ball b{scene.lights.front().position, 0.0};
    for (const Light& l : scene.lights) b = merge(b, Ball{l.position, 0.0});
    for (const ObjectSpec& o : scene.objects) b = merge(b, objectBall(scene, o));
    shadowBall = b;
  }

  // The view cone, widened by a pixel and by the frame distortion of every mass at the
  // camera (the static observer's radial stretch turns directions by at most M/d).
  double cone = viewConeHalfAngle(scene) + c.pixelAngle;
  for (const MassSpec& m : masses)
    cone += 2.0 * std::abs(m.mass) / std::max(glm::length(m.position - cam), 1e-12);

  for (std::size_t i = 0; i < masses.size(); ++i) {
    const MassSpec& m = masses[i];
    MassChoice mc;
    mc.index = static_cast<int>(i);
    mc.mass = std::abs(m.mass);
    mc.spin = m.spin;
    const dvec3 rel = m.position - cam;
    mc.distance = glm::length(rel);
    const double alpha =
        mc.distance > 0 ? std::acos(std::clamp(glm::dot(rel / mc.distance, forward), -1.0, 1.0))
                        : 0;
    // Closest approach of a straight ray of the cone: 0 inside it, d sin(alpha - cone)
    // beside it, d (the camera itself) when the mass lies more than 90 degrees off it.
    double b = 0;
    if (alpha > cone)
      b = alpha - cone >= 0.5 * kPi ? mc.distance : mc.distance * std::sin(alpha - cone);
    mc.inView = b <= 0 || mirrors;
    if (shadowBall) b = std::min(b, distanceToBall(m.position, *shadowBall));
    if (mirrors) b = 0;
    mc.closestApproach = b;
    for (const ObjectSpec& o : scene.objects)
      if (o.type == ObjectKind::Disk && o.around == static_cast<int>(i)) mc.holdsDisk = true;
    // Largest bending: Einstein's 4M/b plus the second order (15 pi/4)(M/b)^2 (weak-field
    // series) at the closest approach, plus the camera-frame distortion 2M/d.
    const double M = mc.mass;
    if (b > 0)
      mc.bending = 4.0 * M / b + 15.0 * kPi / 4.0 * (M / b) * (M / b) +
                   2.0 * M / std::max(mc.distance, 1e-12);
    else mc.bending = kPi;  // a ray passes through it: captured or turned by any angle
    // Spin: the gravitomagnetic deflection 4 a M / b^2 (a = spin M; Edery & Godin 2006),
    // at b no smaller than 2M (the prograde critical impact parameter at spin 1).
    const double bs = std::max(b, 2.0 * M);
    mc.spinEffect = 4.0 * m.spin * M * M / (bs * bs);
    c.masses.push_back(mc);
  }

  // Rays that pass close to a mass in view leave it in any direction and can reach every
  // other mass head on. Ignoring mass j then misdirects the rays aimed within
  // R_j = 4 M_j / (share of eps) of it: a solid-angle fraction (R_j / 2 d_jk)^2 of what
  // leaves mass k. Below kStrongLensFraction of the sky (and so of the frame's lensed
  // pixels, far below the 1% a p99 allows) such a mass may still be ignored.
  constexpr double kStrongLensFraction = 0.002;
  std::vector<double> lensFraction(masses.size(), 0.0);
  for (std::size_t j = 0; j < masses.size(); ++j) {
    const double R = 4.0 * c.masses[j].mass / (kIgnoreShare * eps);
    for (std::size_t k = 0; k < masses.size(); ++k) {
      if (k == j || !c.masses[k].inView) continue;
      const double d = glm::length(masses[j].position - masses[k].position);
      lensFraction[j] += d > R ? (R / (2 * d)) * (R / (2 * d)) : 1.0;
    }
  }

  // The same rays pass mass j at any b; all but kStrongLensFraction of those leaving mass
  // k pass it at b >= 2 d_jk sqrt(kStrongLensFraction), where the spin effect is bounded.
  for (std::size_t j = 0; j < masses.size(); ++j)
    for (std::size_t k = 0; k < masses.size(); ++k) {
      if (k == j || !c.masses[k].inView) continue;
      const double M = c.masses[j].mass;
      const double d = glm::length(masses[j].position - masses[k].position);
      const double bs = std::max(2.0 * d * std::sqrt(kStrongLensFraction), 2.0 * M);
      c.masses[j].spinEffect =
          std::max(c.masses[j].spinEffect, 4.0 * masses[j].spin * M * M / (bs * bs));
    }

  // Greedy: the weakest masses are ignored first while their bendings, summed, fit the
  // ignore share; then the weakest spins are zeroed while they fit the spin share.
  std::vector<std::size_t> order(masses.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return c.masses[a].bending < c.masses[b].bending;
  });
  for (std::size_t i : order) {
    MassChoice& mc = c.masses[i];
    mc.action = MassAction::Kerr;
    if (mc.inView) mc.reason = mirrors ? "reachable by mirror bounces" : "in view";
    else if (mc.holdsDisk) mc.reason = "a disk lies around it";
    else if (mc.closestApproach < kNeverIgnoreWithin * mc.mass)
      mc.reason = fmt::format("rays pass within {:.3g} M (< {} M)", mc.closestApproach / mc.mass,
                              kNeverIgnoreWithin);
    else if (lensFraction[i] > kStrongLensFraction)
      mc.reason = fmt::format("rays lensed by a mass in view reach it ({:.2g} of the sky)",
                              lensFraction[i]);
    else if (c.ignoredBending + mc.bending > kIgnoreShare * eps)
      mc.reason = fmt::format("bending {:.3g} px above the ignore share {:.3g} px",
                              mc.bending / c.pixelAngle,
                              (kIgnoreShare * eps - c.ignoredBending) / c.pixelAngle);
    else {
      mc.action = MassAction::Ignore;
      c.ignoredBending += mc.bending;
      mc.reason =
          fmt::format("bending {:.3g} px within the ignore share", mc.bending / c.pixelAngle);
    }
  }
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return c.masses[a].spinEffect < c.masses[b].spinEffect;
  });
  for (std::size_t i : order) {
    MassChoice& mc = c.masses[i];
    if (mc.action == MassAction::Ignore) continue;
    if (mc.spin == 0) {
      mc.action = MassAction::Schwarzschild;
      mc.reason += "; no spin";
    } else if (c.zeroedSpin + mc.spinEffect <= kSpinShare * eps) {
      mc.action = MassAction::Schwarzschild;
      c.zeroedSpin += mc.spinEffect;
      mc.reason += fmt::format("; spin effect {:.3g} px within the spin share",
                               mc.spinEffect / c.pixelAngle);
    } else {
      mc.reason += fmt::format("; spin effect {:.3g} px above the spin share {:.3g} px",
                               mc.spinEffect / c.pixelAngle,
                               (kSpinShare * eps - c.zeroedSpin) / c.pixelAngle);
    }
  }

  std::vector<MassSpec> kept;
  bool anySpin = false;
  for (std::size_t i = 0; i < masses.size(); ++i) {
    if (c.masses[i].action == MassAction::Ignore) continue;
    kept.push_back(masses[i]);
    if (c.masses[i].action == MassAction::Kerr) anySpin = true;
  }
  c.model = kept.empty() ? ModelKind::Flat : anySpin ? ModelKind::Kerr : ModelKind::Schwarzschild;
  fillIntegrator(scene, eps, kept, c.integrator);
  return c;
}

Scene applyAutoChoice(const Scene& scene, bool chooseIntegrator) {
  if (scene.spacetime.model != ModelKind::Auto) return scene;
  const AutoChoice c = chooseAuto(scene);
  Scene out = scene;
  std::vector<int> newIndex(scene.spacetime.masses.size(), -1);
  out.spacetime.masses.clear();
  for (std::size_t i = 0; i < scene.spacetime.masses.size(); ++i) {
    if (c.masses[i].action == MassAction::Ignore) continue;
    MassSpec m = scene.spacetime.masses[i];
    if (c.masses[i].action == MassAction::Schwarzschild) m.spin = 0;
    newIndex[i] = static_cast<int>(out.spacetime.masses.size());
    out.spacetime.masses.push_back(m);
  }
  // Disks are never around an ignored mass; renumber their links.
  for (ObjectSpec& o : out.objects)
    if (o.type == ObjectKind::Disk && o.around >= 0 && o.around < static_cast<int>(newIndex.size()))
      o.around = newIndex[static_cast<std::size_t>(o.around)];
  out.spacetime.model = c.model;
  if (chooseIntegrator) out.integrator = c.integrator.settings;
  return out;
}

ModelKind resolveModel(const Scene& scene) {
  if (scene.spacetime.model != ModelKind::Auto) return scene.spacetime.model;
  return chooseAuto(scene).model;
}

std::string explainChoice(const AutoChoice& c) {
  std::string s;
  s += fmt::format("target: render.accuracy x pixel angle = {:.4g} rad ({:.4g} rad a pixel)\n",
                   c.target, c.pixelAngle);
  if (!c.automatic) {
    s += fmt::format("model: {} (set in the scene: used as given, integrator as given)\n",
                     toString(c.model));
    return s;
  }
  s += fmt::format("model: auto -> {}\n", toString(c.model));
  s += fmt::format(
      "shares of the target: ignored masses {:.3g}, zeroed spins {:.3g}, integration {:.3g} (fit / 3)\n",
      kIgnoreShare, kSpinShare, kIntegrationShare);
  for (const MassChoice& m : c.masses) {
    s += fmt::format(
        "mass {} (M = {:.4g}, spin {:.3g}, {:.4g} M from the camera): closest ray {}; "
        "max bending {:.3g} rad = {:.3g} px; spin effect {:.3g} rad = {:.3g} px -> {} ({})\n",
        m.index, m.mass, m.spin, m.distance / m.mass,
        m.closestApproach > 0 ? fmt::format("{:.4g} M", m.closestApproach / m.mass)
                              : std::string("0 (in view)"),
        m.bending, m.bending / c.pixelAngle, m.spinEffect, m.spinEffect / c.pixelAngle,
        toString(m.action), m.reason);
  }
  const IntegratorChoice& ic = c.integrator;
  const auto mark = [](bool chosen) { return chosen ? "auto" : "scene"; };
  const FixedStepFit fit = fixedStepFit(ic.settings.method);
  const std::string knob =
      fit.scale > 0
          ? fmt::format("step {:.4g} ({})", ic.settings.step, mark(ic.stepChosen))
          : fmt::format("tolerance {:.3g} ({})", ic.settings.tolerance, mark(ic.toleranceChosen));
  s += fmt::format("integrator: {} ({}), {}, segment tolerance {:.3g} ({}), max_steps {} ({})\n",
                   toString(ic.settings.method), mark(ic.methodChosen), knob,
                   ic.settings.segmentTolerance, mark(ic.segmentChosen), ic.settings.maxSteps,
                   mark(ic.budgetChosen));
  if (fit.scale > 0)
    s += fmt::format(
        "step rule: p99 escape and hit error <= {:.3g} step^{:g} rad (measured up to step {:g}): the "
        "largest step whose bound meets target / 6{}\n",
        fit.scale, fit.power, kMaxFixedStep,
        ic.stepClamped
            ? fmt::format(": below the smallest step {:g}, the target is not met", kMinFixedStep)
        : ic.settings.step >= kMaxFixedStep ? fmt::format(", capped at {:g}", kMaxFixedStep)
                                            : std::string());
  if (std::isfinite(ic.expectedErrorRadians))
    s += fmt::format(
        "expected p99 escape and hit error from integration: {:.3g} rad = {:.3g} px (target {:.3g} px); "
        "model error bound {:.3g} px; worst ray ~{:.0f} steps\n",
        ic.expectedErrorRadians, ic.expectedErrorRadians / c.pixelAngle, c.target / c.pixelAngle,
        (c.ignoredBending + c.zeroedSpin) / c.pixelAngle, ic.worstSteps);
  return s;
}

}  // namespace bendray
