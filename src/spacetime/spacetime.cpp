#include "spacetime/spacetime.h"

#include "core/error.h"
#include "spacetime/orbits.h"

#include <shared/kerr_schild.h>
#include <shared/mass_rules.h>

#include <glm/gtc/matrix_inverse.hpp>

namespace bendray {

namespace {
const dmat4 kEta =
    dmat4(dvec4(-1, 0, 0, 0), dvec4(0, 1, 0, 0), dvec4(0, 0, 1, 0), dvec4(0, 0, 0, 1));

std::vector<MassTerm> makeTerms(ModelKind model, const std::vector<MassSpec>& masses) {
  std::vector<MassTerm> terms;
  for (const MassSpec& m : masses) {
    MassTerm t;
    t.center = m.position;
    t.mass = m.mass;
    const double spin = model == ModelKind::Kerr ? m.spin : 0.0;
    t.a = spin * m.mass;
    t.frame = Frame::fromAxis(glm::length(m.axis) > 0 ? m.axis : dvec3(0, 0, 1));
    t.bodyRadius = m.bodyRadius;
    t.object = m.object;
    t.captureRadius = m.bodyRadius > 0 ? 0.0 : captureRadius(model, m.mass, spin);
    terms.push_back(t);
  }
  return terms;
}
}  // namespace

double captureRadius(ModelKind model, double mass, double spin) {
  if (model == ModelKind::Flat) return 0;
  if (model == ModelKind::Newtonian) return 2.0 * std::abs(mass);
  const double rPlus = horizonRadius(mass, spin);
  const double rPhoton = photonOrbitRadius(mass, spin, /*prograde=*/true);
  return rPlus + 0.5 * (rPhoton - rPlus);
}

dmat4 Spacetime::metric(const dvec4& x) const { return glm::inverse(inverseMetric(x)); }

double Spacetime::relativeConstraint(const GeodesicState& s) const {
  const double h = std::abs(hamiltonian(s));
  if (isNewtonian()) return h;
  return h / (s.p.x * s.p.x);
}

double Spacetime::scaledConstraint(const GeodesicState& s) const {
  const double h = std::abs(hamiltonian(s));
  if (isNewtonian()) return h;
  const dvec3 p(s.p.y, s.p.z, s.p.w);
  return h / std::max(s.p.x * s.p.x, glm::dot(p, p));
}

int Spacetime::capturedBy(const dvec3& x, const dvec3& previous) const {
  int holes = 0;
  for (std::size_t i = 0; i < masses_.size(); ++i) {
    const MassTerm& m = masses_[i];
    if (m.captureRadius <= 0) continue;
    ++holes;
    // The rules: kernels/shared/mass_rules.h (the cheap reject first).
    if (shared::beyondCaptureSpheroid(x - m.center, m.captureRadius, m.a)) continue;
    const int index = static_cast<int>(i);
    const double r = massRadius(index, x);
    if (shared::insideCaptureRadius(r, m.captureRadius) &&
        shared::capturedStep(r, massRadius(index, previous), m.captureRadius))
      return index;
  }
  if (holes < 2 || isNewtonian()) return -1;
  // Common horizon: an upper bound of sum f first (r >= |x| - |a|), then the exact sum.
  double bound = 0;
  for (const MassTerm& m : masses_)
    if (m.captureRadius > 0)
      bound += shared::commonHorizonBound(glm::length(x - m.center), m.mass, m.a);
  if (bound < 1.0) return -1;
  double sum = 0;
  for (const MassTerm& m : masses_)
    if (m.captureRadius > 0) sum += shared::kerrSchildF(m.frame.toLocal(x - m.center), m.mass, m.a);
  return sum >= 1.0 ? nearestMass(x) : -1;
}

double Spacetime::massRadius(int massIndex, const dvec3& x) const {
  const MassTerm& m = masses_[massIndex];
  const dvec3 d = x - m.center;
  if (m.a == 0 || isNewtonian()) return glm::length(d);
  return shared::kerrSchildRadius(m.frame.toLocal(d), m.a);
}

double Spacetime::nearestMassDistance(const dvec3& x) const {
  double best = kInfinity;
  for (const MassTerm& m : masses_) best = std::min(best, glm::length(x - m.center));
  return best;
}

double Spacetime::stepScale(const dvec3& x) const {
  double best = kInfinity;
  for (std::size_t i = 0; i < masses_.size(); ++i) {
    const MassTerm& m = masses_[i];
    double d = glm::length(x - m.center);
    // The horizon shell exists only in general relativity: the newtonian capture radius
    // is the 2|M| the shrink would aim at, and steps shrinking toward it would never
    // cross it (each covering a fixed fraction of the remaining gap).
    // (kernels/shared/mass_rules.h)
    if (m.captureRadius > 0 && !isNewtonian() && shared::inHorizonShell(d, m.captureRadius)) {
      const double rPlus = horizonRadius(m.mass, m.a / m.mass);
      d = shared::horizonShellScale(d, massRadius(static_cast<int>(i), x), rPlus, m.mass);
    }
    best = std::min(best, d);
  }
  return best;
}

int Spacetime::nearestMass(const dvec3& x) const {
  int best = -1;
  double bestD = kInfinity;
  for (std::size_t i = 0; i < masses_.size(); ++i) {
    const double d = glm::length(x - masses_[i].center);
    if (d < bestD) {
      bestD = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

// --- flat ---------------------------------------------------------------------------------

double FlatSpacetime::hamiltonian(const GeodesicState& s) const {
  return 0.5 * (-s.p.x * s.p.x + s.p.y * s.p.y + s.p.z * s.p.z + s.p.w * s.p.w);
}
dmat4 FlatSpacetime::inverseMetric(const dvec4&) const { return kEta; }

// --- newtonian ----------------------------------------------------------------------------

NewtonianSpacetime::NewtonianSpacetime(const std::vector<MassSpec>& masses) {
  masses_ = makeTerms(ModelKind::Newtonian, masses);
}

double NewtonianSpacetime::hamiltonian(const GeodesicState& s) const {
  const dvec3 d(s.p.y, s.p.z, s.p.w);
  return 0.5 * (glm::dot(d, d) - 1.0);
}
dmat4 NewtonianSpacetime::inverseMetric(const dvec4&) const { return kEta; }

// --- Kerr-Schild --------------------------------------------------------------------------

KerrSchildSpacetime::KerrSchildSpacetime(const std::vector<MassSpec>& masses, bool withSpin)
    : withSpin_(withSpin) {
  masses_ = makeTerms(withSpin ? ModelKind::Kerr : ModelKind::Schwarzschild, masses);
}

double KerrSchildSpacetime::hamiltonian(const GeodesicState& s) const {
  const dvec3 x(s.x.y, s.x.z, s.x.w);
  const dvec3 p(s.p.y, s.p.z, s.p.w);
  const double pt = s.p.x;
  double h = -pt * pt + glm::dot(p, p);
  for (const MassTerm& m : masses_) {
    if (m.a == 0) h -= shared::schwarzschildHamiltonianTerm(x - m.center, p, pt, m.mass);
    else
      h -= shared::kerrHamiltonianTerm(m.frame.toLocal(x - m.center), m.frame.toLocal(p), pt,
                                       m.mass, m.a);
  }
  return 0.5 * h;
}

namespace {
// f and the covariant null vector l_mu (world components) of one mass at x
// (kernels/shared/kerr_schild.h kerrSchildNullVector).
void kerrSchildVector(const MassTerm& m, const dvec3& x, double& f, dvec4& lLower) {
  const dvec3 lLocal = shared::kerrSchildNullVector(m.frame.toLocal(x - m.center), m.mass, m.a, f);
  lLower = dvec4(1.0, m.frame.toWorld(lLocal));
}
}  // namespace

dmat4 KerrSchildSpacetime::inverseMetric(const dvec4& x4) const {
  const dvec3 x(x4.y, x4.z, x4.w);
  dmat4 g = kEta;
  for (const MassTerm& m : masses_) {
    double f;
    dvec4 l;
    kerrSchildVector(m, x, f, l);
    const dvec4 lUp(-l.x, l.y, l.z, l.w);
    for (int mu = 0; mu < 4; ++mu)
      for (int nu = 0; nu < 4; ++nu) g[mu][nu] -= f * lUp[mu] * lUp[nu];
  }
  return g;
}

dmat4 KerrSchildSpacetime::metric(const dvec4& x4) const {
  if (masses_.size() != 1) return Spacetime::metric(x4);  // superposed inverse: invert
  const dvec3 x(x4.y, x4.z, x4.w);
  double f;
  dvec4 l;
  kerrSchildVector(masses_[0], x, f, l);
  dmat4 g = kEta;
  for (int mu = 0; mu < 4; ++mu)
    for (int nu = 0; nu < 4; ++nu) g[mu][nu] += f * l[mu] * l[nu];
  return g;
}

std::unique_ptr<Spacetime> makeSpacetime(ModelKind model, const std::vector<MassSpec>& masses) {
  switch (model) {
    case ModelKind::Flat: return std::make_unique<FlatSpacetime>();
    case ModelKind::Newtonian: return std::make_unique<NewtonianSpacetime>(masses);
    case ModelKind::Schwarzschild: return std::make_unique<KerrSchildSpacetime>(masses, false);
    case ModelKind::Kerr: return std::make_unique<KerrSchildSpacetime>(masses, true);
    case ModelKind::Auto: break;
  }
  throw RuntimeError("spacetime model 'auto' must be resolved before building a spacetime");
}

}  // namespace bendray
