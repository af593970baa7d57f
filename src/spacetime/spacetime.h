// The Spacetime interface that both renderers' physics follow, and its implementations:
// flat, newtonian (the seed paper's model), and Kerr-Schild (schwarzschild / kerr).
//
// State convention (GeodesicState): x = (t, x, y, z) world coordinates, p = (p_t, p_x,
// p_y, p_z) covariant momentum. For the newtonian model p = (0, d) with d the unit
// direction and x.t the path length; it has no metric.
#pragma once

#include "core/math.h"
#include "scene/scene.h"

#include <shared/kerr_schild.h>

#include <memory>
#include <vector>

namespace bendray {

struct GeodesicState {
  dvec4 x{0.0};
  dvec4 p{0.0};
};

inline GeodesicState operator+(const GeodesicState& a, const GeodesicState& b) {
  return {a.x + b.x, a.p + b.p};
}
inline GeodesicState operator*(double h, const GeodesicState& a) { return {h * a.x, h * a.p}; }

// A mass as the physics uses it: world centre, local frame (e3 = spin axis), a = spin*M.
struct MassTerm {
  dvec3 center{0.0};
  double mass = 0;
  double a = 0;  // spin * mass (0 for schwarzschild)
  Frame frame;
  double captureRadius = 0;  // r below which a backward ray is classified captured; 0: none
  double bodyRadius = 0;     // > 0: a gravitating sphere (geometry, never captures)
  int object = -1;
};

class Spacetime {
 public:
  virtual ~Spacetime() = default;

  virtual ModelKind kind() const = 0;
  bool isNewtonian() const { return kind() == ModelKind::Newtonian; }
  bool hasMetric() const { return !isNewtonian(); }
  // True for spacetimes outside the closed set below (visitSpacetime then calls through
  // the virtual interface).
  virtual bool generic() const { return false; }

  // d(state)/d(lambda).
  virtual void derivatives(const GeodesicState& s, GeodesicState& ds) const = 0;
  // H = 1/2 g^{mu nu} p_mu p_nu (newtonian: 1/2 (|d|^2 - 1)).
  virtual double hamiltonian(const GeodesicState& s) const = 0;
  // g^{mu nu} at x (identity-signature eta for newtonian).
  virtual dmat4 inverseMetric(const dvec4& x) const = 0;
  // g_{mu nu}: the inverse of inverseMetric unless a subclass knows better.
  virtual dmat4 metric(const dvec4& x) const;

  const std::vector<MassTerm>& masses() const { return masses_; }

  // |H| relative to p_t^2 (the health signal of a ray; docs/conventions.md "Geodesics").
  double relativeConstraint(const GeodesicState& s) const;
  // |H| relative to the largest squared momentum component, max(p_t^2, |p|^2): the
  // scale-free measure used to call a ray a numerical failure. Near a horizon the
  // backward-traced spatial momentum grows without bound while p_t stays fixed, so
  // |H|/p_t^2 grows with |p|^2 even when every component is accurate to round-off.
  double scaledConstraint(const GeodesicState& s) const;
  // Index of the mass that has captured a ray stepping from `previous` to `x`, or -1:
  // inside a hole's capture radius while moving inward (a static camera may sit between
  // the horizon and the threshold and look outward), or, with several holes, where the
  // superposed field sum f_i reaches 1, the value at a single hole's horizon (the common
  // horizon of close holes).
  int capturedBy(const dvec3& x, const dvec3& previous) const;
  // Distance to the nearest mass centre (kInfinity without masses).
  double nearestMassDistance(const dvec3& x) const;
  // The length scale of the fixed-step rule h = step * scale: the distance to the nearest
  // mass, shrunk near a horizon to 4 (r - r+) so steps resolve the thin shell between the
  // horizon and the capture threshold of fast-spinning holes.
  double stepScale(const dvec3& x) const;
  // Index of the nearest mass (-1 without masses).
  int nearestMass(const dvec3& x) const;
  // The radius `r` a mass's own metric uses (Kerr-Schild / Boyer-Lindquist radius).
  double massRadius(int massIndex, const dvec3& x) const;

 protected:
  std::vector<MassTerm> masses_;
};

class FlatSpacetime final : public Spacetime {
 public:
  ModelKind kind() const override { return ModelKind::Flat; }
  void derivatives(const GeodesicState& s, GeodesicState& ds) const override {
    ds.x = dvec4(-s.p.x, s.p.y, s.p.z, s.p.w);
    ds.p = dvec4(0.0);
  }
  double hamiltonian(const GeodesicState& s) const override;
  dmat4 inverseMetric(const dvec4&) const override;
};

class NewtonianSpacetime final : public Spacetime {
 public:
  explicit NewtonianSpacetime(const std::vector<MassSpec>& masses);
  ModelKind kind() const override { return ModelKind::Newtonian; }
  void derivatives(const GeodesicState& s, GeodesicState& ds) const override;
  double hamiltonian(const GeodesicState& s) const override;
  dmat4 inverseMetric(const dvec4&) const override;
};

// Schwarzschild (spins ignored) or Kerr, one Kerr-Schild term per mass.
class KerrSchildSpacetime final : public Spacetime {
 public:
  KerrSchildSpacetime(const std::vector<MassSpec>& masses, bool withSpin);
  ModelKind kind() const override { return withSpin_ ? ModelKind::Kerr : ModelKind::Schwarzschild; }
  void derivatives(const GeodesicState& s, GeodesicState& ds) const override;
  // The same right-hand side and H(s) from its terms (f (l.p)^2 is one of them), for the
  // price of the right-hand side alone; equal to hamiltonian(s) to rounding.
  void derivatives(const GeodesicState& s, GeodesicState& ds, double& hamiltonian) const;
  double hamiltonian(const GeodesicState& s) const override;
  dmat4 inverseMetric(const dvec4& x) const override;
  dmat4 metric(const dvec4& x) const override;

 private:
  template <bool kWithHamiltonian>
  void derivativesImpl(const GeodesicState& s, GeodesicState& ds, double* hamiltonian) const;
  bool withSpin_;
};

// Right-hand sides inline, so the templated integrators inline them.
inline void NewtonianSpacetime::derivatives(const GeodesicState& s, GeodesicState& ds) const {
  const dvec3 x(s.x.y, s.x.z, s.x.w);
  const dvec3 d(s.p.y, s.p.z, s.p.w);
  dvec3 acc(0.0);
  for (const MassTerm& m : masses_) acc += shared::newtonianAcceleration(x - m.center, m.mass);
  const dvec3 dd = acc - glm::dot(acc, d) * d;
  ds.x = dvec4(1.0, d);
  ds.p = dvec4(0.0, dd);
}

template <bool kWithHamiltonian>
inline void KerrSchildSpacetime::derivativesImpl(const GeodesicState& s, GeodesicState& ds,
                                                 double* hamiltonian) const {
  const dvec3 x(s.x.y, s.x.z, s.x.w);
  const dvec3 p(s.p.y, s.p.z, s.p.w);
  const double pt = s.p.x;
  dvec3 velocity = p;
  double dtdl = -pt;
  dvec3 force(0.0);
  double fLp2 = 0;  // sum of f (l.p)^2: H = 1/2 (eta p p - sum)
  for (const MassTerm& m : masses_) {
    if (m.a == 0) {
      const shared::KerrSchildTerm t = shared::schwarzschildTerm(x - m.center, p, pt, m.mass);
      velocity += t.velocity;
      dtdl += t.dtdl;
      force += t.force;
      if constexpr (kWithHamiltonian) fLp2 += t.fLp2;
    } else {
      const shared::KerrSchildTerm t =
          shared::kerrTerm(m.frame.toLocal(x - m.center), m.frame.toLocal(p), pt, m.mass, m.a);
      velocity += m.frame.toWorld(t.velocity);
      dtdl += t.dtdl;
      force += m.frame.toWorld(t.force);
      if constexpr (kWithHamiltonian) fLp2 += t.fLp2;
    }
  }
  ds.x = dvec4(dtdl, velocity);
  ds.p = dvec4(0.0, force);
  if constexpr (kWithHamiltonian) *hamiltonian = 0.5 * (-pt * pt + glm::dot(p, p) - fLp2);
}

inline void KerrSchildSpacetime::derivatives(const GeodesicState& s, GeodesicState& ds) const {
  derivativesImpl<false>(s, ds, nullptr);
}

inline void KerrSchildSpacetime::derivatives(const GeodesicState& s, GeodesicState& ds,
                                             double& hamiltonian) const {
  derivativesImpl<true>(s, ds, &hamiltonian);
}

// The spacetime a scene asks for (model auto is resolved by the caller before this).
std::unique_ptr<Spacetime> makeSpacetime(ModelKind model, const std::vector<MassSpec>& masses);

// The capture threshold of a hole: r+ + delta with delta half the gap to the prograde
// equatorial photon orbit, the innermost spherical photon orbit, so no captured ray
// could have escaped (docs/conventions.md "Capture"); newtonian: 2|M|.
double captureRadius(ModelKind model, double mass, double spin);

// Calls f(concrete) with the concrete spacetime type, so hot loops are devirtualized.
template <class F>
decltype(auto) visitSpacetime(const Spacetime& st, F&& f) {
  if (st.generic()) return f(st);
  switch (st.kind()) {
    case ModelKind::Flat: return f(static_cast<const FlatSpacetime&>(st));
    case ModelKind::Newtonian: return f(static_cast<const NewtonianSpacetime&>(st));
    default: return f(static_cast<const KerrSchildSpacetime&>(st));
  }
}

}  // namespace bendray
