// Observers and their orthonormal frames (tetrads), and the covariant momentum of a ray
// traced backward from an observer (docs/conventions.md "Camera",
// docs/physics.md "Observers and the camera").
#pragma once

#include "spacetime/spacetime.h"

namespace bendray {

// Contravariant components of the observer's 4-velocity and spatial frame vectors.
struct Tetrad {
  ObserverKind kind = ObserverKind::Static;  // the observer before the boost
  dvec4 position{0.0};
  dvec4 u{1, 0, 0, 0};         // the camera's 4-velocity (after the boost)
  dvec4 observer{1, 0, 0, 0};  // the chosen observer's 4-velocity (before the boost)
  dvec4 forward{0, 0, 0, 1};
  dvec4 right{0, 1, 0, 0};
  dvec4 up{0, 0, 1, 0};
  dmat4 metric{1.0};  // g_{mu nu} at the observer
};

// The tetrad of the static observer at `position` (a ZAMO where g_tt >= 0, inside an
// ergoregion), with e_forward along the projection of `forward`, e_up along the
// h-orthogonalised projection of `up`, and e_right completing a right-handed frame as
// docs/conventions.md "Camera" specifies (right = cross(forward, up) projected and
// orthogonalised).
// Throws RuntimeError inside a horizon, where no such observer exists.
Tetrad observerTetrad(const Spacetime& st, const dvec3& position, const dvec3& forward,
                      const dvec3& up);

// The 4-velocity (contravariant world components) of the observer `o.kind` at `position`
// (docs/physics.md "Moving observers"), before any boost: static (the Killing vector
// d/dt normalised), the Boyer-Lindquist ZAMO (u_mu proportional to -dt_BL), the Keplerian
// equatorial orbit (Bardeen, Press & Teukolsky 1972, eq. 2.16) and the zero-angular-
// momentum free fall from rest at infinity or from o.infallFrom. The last three are
// about the spacetime's single mass. Throws RuntimeError where the observer does not
// exist (inside a horizon, a static observer in an ergoregion, an orbit that would be
// faster than light, off the equator, ...); the scene loader refuses such scenes first.
dvec4 observerVelocity(const Spacetime& st, const ObserverSettings& o, const dvec3& position);

// The camera's tetrad: the frame of observerVelocity(o) built as observerTetrad builds
// the static one, then Lorentz-boosted by o.velocity (components along the world axes
// projected into the observer's rest space and orthonormalised in the order x, y, z).
// With the default settings the result is observerTetrad(st, position, forward, up).
Tetrad observerTetrad(const Spacetime& st, const dvec3& position, const dvec3& forward,
                      const dvec3& up, const ObserverSettings& o);

// The state whose integration forward in lambda traces backward the photon that reaches
// the observer from local direction n = (right, up, forward) components (unit):
// k = u - n_i e_i is the arriving photon; p_mu = -g_{mu nu} k^nu is traced.
// Normalized so the observer measures unit energy.
GeodesicState backwardRayState(const Spacetime& st, const Tetrad& tetrad,
                               const dvec3& localDirection);

// Energy at infinity E and angular momentum L_z (about the axis of `massIndex`, 0 when
// there is none) of the PHYSICAL photon whose backward trace is `s`.
double photonEnergy(const GeodesicState& s);
double photonAngularMomentum(const Spacetime& st, const GeodesicState& s, int massIndex);

// Carter's constant Q (Carter 1968) of the physical photon, for a single Kerr mass, in
// Boyer-Lindquist terms: Q = p_theta^2 + cos^2(theta) (L_z^2/sin^2(theta) - a^2 E^2).
double carterConstant(const Spacetime& st, const GeodesicState& s);

}  // namespace bendray
