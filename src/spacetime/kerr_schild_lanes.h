// The Kerr-Schild right-hand side of several rays at once (structure of arrays), for the
// CPU tracer's lockstep lanes (traceGeodesics in geodesic/tracer.h).
//
// One ray's right-hand side is a chain of dependent square roots and divisions (r from
// rho, then 1/r, 1/(r^2 + a^2), ...), so a dopri5 stage mostly waits on their latency.
// Evaluating kKerrLanes rays side by side fills those waits with the other rays' work
// and lets the compiler put the lanes into one vector register. Each lane runs exactly
// KerrSchildSpacetime::derivatives' operations in the same order (the same
// shared::kerrTerm / schwarzschildTerm), so every lane's result equals the one-ray
// right-hand side bit for bit.
#pragma once

#include "spacetime/spacetime.h"

namespace bendray {

inline constexpr int kKerrLanes = 8;

// One number a lane.
struct LaneScalars {
  double v[kKerrLanes];
};

// kKerrLanes geodesic states side by side: component c of lane l at v[c][l], c = 0..3
// the position x^mu, 4..7 the momentum p_mu (GeodesicState's x and p). The operators act
// lane by lane and component by component, as GeodesicState's do, so arithmetic on
// blocks rounds exactly as the same arithmetic on each lane's GeodesicState.
struct GeodesicLanes {
  double v[8][kKerrLanes];

  // Built in registers and stored whole: a state stored component by component and then
  // copied (as the tracer copies a step's result) stalls every wide load of the copy on
  // store forwarding.
  GeodesicState lane(int l) const {
    return {dvec4(v[0][l], v[1][l], v[2][l], v[3][l]), dvec4(v[4][l], v[5][l], v[6][l], v[7][l])};
  }
  void setLane(int l, const GeodesicState& s) {
    for (int c = 0; c < 4; ++c) {
      v[c][l] = s.x[c];
      v[4 + c][l] = s.p[c];
    }
  }
};

inline GeodesicLanes operator+(const GeodesicLanes& a, const GeodesicLanes& b) {
  GeodesicLanes r;
  for (int c = 0; c < 8; ++c)
    for (int l = 0; l < kKerrLanes; ++l) r.v[c][l] = a.v[c][l] + b.v[c][l];
  return r;
}
inline GeodesicLanes operator*(double h, const GeodesicLanes& a) {
  GeodesicLanes r;
  for (int c = 0; c < 8; ++c)
    for (int l = 0; l < kKerrLanes; ++l) r.v[c][l] = h * a.v[c][l];
  return r;
}
inline GeodesicLanes operator*(const LaneScalars& h, const GeodesicLanes& a) {
  GeodesicLanes r;
  for (int c = 0; c < 8; ++c)
    for (int l = 0; l < kKerrLanes; ++l) r.v[c][l] = h.v[l] * a.v[c][l];
  return r;
}
inline LaneScalars operator*(const LaneScalars& h, double s) {
  LaneScalars r;
  for (int l = 0; l < kKerrLanes; ++l) r.v[l] = h.v[l] * s;
  return r;
}

// Only for one mass (the superposition of several would sum terms in another order).
inline bool kerrLanesSupported(const Spacetime& st) {
  return !st.generic() && (st.kind() == ModelKind::Kerr || st.kind() == ModelKind::Schwarzschild) &&
         st.masses().size() == 1;
}

// Lane by lane, ds = f(s) and hamiltonian = H(s): KerrSchildSpacetime::derivatives(s, ds,
// hamiltonian) of each lane, bit for bit. Requires kerrLanesSupported(st). Compiled for
// the baseline target and, where the CPU has them, AVX2 and AVX-512 (chosen at run time;
// without fused multiply-adds, so none is fused that the one-ray code rounds twice).
void kerrSchildDerivativesLanes(const KerrSchildSpacetime& st, const GeodesicLanes& s,
                                GeodesicLanes& ds, LaneScalars& hamiltonian);

}  // namespace bendray
