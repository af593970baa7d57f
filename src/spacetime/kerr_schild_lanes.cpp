#include "spacetime/kerr_schild_lanes.h"

// The test suite compiles this file again for the baseline target alone and for AVX2
// alone, under other names (tests/spacetime/kerr_lanes_baseline.cpp, kerr_lanes_avx2.cpp),
// so that the clones a CPU without AVX-512 or without AVX2 runs are tested too.
#ifndef BENDRAY_LANES_FUNCTION
#define BENDRAY_LANES_FUNCTION kerrSchildDerivativesLanes
// Clones for AVX-512, AVX2 and the baseline, chosen at run time. AVX-512 brings fused
// multiply-adds, which GCC would contract a * b + c into (GNU C++ defaults to
// -ffp-contract=fast) and round once where the one-ray code rounds twice: the engine and
// the tests are built with -ffp-contract=off (CMakeLists.txt), so every lane keeps the
// one-ray code's roundings.
#define BENDRAY_LANES_TARGETS __attribute__((target_clones("avx512f", "avx2", "default")))
#endif

namespace bendray {

namespace {

constexpr int W = kKerrLanes;

// KerrSchildSpacetime::derivativesImpl for one mass, lane by lane, the sums started from
// the same values (p, -p_t, 0) so that every rounding is the one-ray code's.
template <bool kSpin>
[[gnu::always_inline]] inline void laneTerms(const MassTerm& mass, const GeodesicLanes& in,
                                             GeodesicLanes& out, LaneScalars& h) {
  // The mass as values, not loads through a pointer the stores might alias, so that the
  // loop over lanes vectorizes.
  const struct {
    dvec3 center;
    double mass, a;
    Frame frame;
  } m{mass.center, mass.mass, mass.a, mass.frame};
  for (int l = 0; l < W; ++l) {
    const dvec3 x(in.v[1][l], in.v[2][l], in.v[3][l]);
    const dvec3 p(in.v[5][l], in.v[6][l], in.v[7][l]);
    const double pt = in.v[4][l];
    dvec3 velocity = p;
    double dtdl = -pt;
    dvec3 force(0.0);
    double fLp2 = 0;
    if constexpr (kSpin) {
      const shared::KerrSchildTerm t =
          shared::kerrTerm(m.frame.toLocal(x - m.center), m.frame.toLocal(p), pt, m.mass, m.a);
      velocity += m.frame.toWorld(t.velocity);
      dtdl += t.dtdl;
      force += m.frame.toWorld(t.force);
      fLp2 += t.fLp2;
    } else {
      const shared::KerrSchildTerm t = shared::schwarzschildTerm(x - m.center, p, pt, m.mass);
      velocity += t.velocity;
      dtdl += t.dtdl;
      force += t.force;
      fLp2 += t.fLp2;
    }
    out.v[0][l] = dtdl;
    out.v[1][l] = velocity.x;
    out.v[2][l] = velocity.y;
    out.v[3][l] = velocity.z;
    out.v[4][l] = 0.0;
    out.v[5][l] = force.x;
    out.v[6][l] = force.y;
    out.v[7][l] = force.z;
    h.v[l] = 0.5 * (-pt * pt + glm::dot(p, p) - fLp2);
  }
}

}  // namespace

BENDRAY_LANES_TARGETS
void BENDRAY_LANES_FUNCTION(const KerrSchildSpacetime& st, const GeodesicLanes& s,
                            GeodesicLanes& ds, LaneScalars& hamiltonian) {
  const MassTerm& m = st.masses().front();
  if (m.a == 0) laneTerms<false>(m, s, ds, hamiltonian);
  else laneTerms<true>(m, s, ds, hamiltonian);
}

}  // namespace bendray
