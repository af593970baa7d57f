// The matter of a disk object as both renderers shade it (docs/physics.md "Light from
// matter"): where its mass is, how its matter orbits, where its zero-torque inner edge
// lies and the peak of its Page-Thorne flux, from the scene and the spacetime built for it.
#pragma once

#include "core/math.h"
#include "scene/scene.h"
#include "spacetime/orbits.h"
#include "spacetime/spacetime.h"

#include <cmath>
#include <cstddef>

namespace bendray {

struct DiskMatter {
  dvec3 center{0.0};
  Frame frame;
  double mass = 0, a = 0;  // M and a = spin * M of the mass it surrounds (a = 0 unless kerr)
  double orbit = 1;        // +1 prograde, -1 retrograde
  double innerRadius = 0;  // Boyer-Lindquist r0 of the inner edge (Page-Thorne's zero torque)
  double fluxPeak = 0;     // the largest Page-Thorne flux over the disk
  int massIndex = -1;      // the Kerr-Schild mass its matter orbits; -1: a static emitter
                           // (no metric: the newtonian and flat models)
  // The signed spin orbit * a / M of the Page-Thorne flux (a retrograde disk is the
  // prograde one of spin -a).
  double fluxSpin() const { return mass > 0 ? orbit * a / mass : 0.0; }
};

// The matter of disk object `object` of `scene`. Its matter moves on circular orbits of
// the mass it lies around where the spacetime has that mass's metric (schwarzschild,
// kerr); disks are annuli in the Cartesian radius rho, r0 = sqrt(rho_inner^2 - a^2).
inline DiskMatter diskMatter(const Scene& scene, const Spacetime& spacetime, std::size_t object) {
  const ObjectSpec& o = scene.objects.at(object);
  const MassSpec& spec = scene.spacetime.masses.at(static_cast<std::size_t>(o.around));
  DiskMatter d;
  d.orbit = o.prograde ? 1.0 : -1.0;
  d.mass = std::abs(spec.mass);
  d.center = spec.position;
  d.frame = Frame::fromAxis(glm::length(spec.axis) > 0 ? spec.axis : dvec3(0, 0, 1));
  const auto& terms = spacetime.masses();
  if (spacetime.hasMetric() && static_cast<std::size_t>(o.around) < terms.size() && spec.mass > 0) {
    const MassTerm& t = terms[static_cast<std::size_t>(o.around)];
    d.center = t.center;
    d.frame = t.frame;
    d.a = t.a;
    d.massIndex = o.around;
  }
  if (d.mass > 0) {
    d.innerRadius = equatorialRadius(o.inner, d.a);
    d.fluxPeak =
        pageThorneFluxPeak(d.innerRadius, equatorialRadius(o.outer, d.a), d.mass, d.fluxSpin());
  }
  return d;
}

}  // namespace bendray
