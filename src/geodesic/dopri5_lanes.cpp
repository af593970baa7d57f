#include "geodesic/dopri5_lanes.h"

#include <shared/dopri5.h>

#include <cmath>

// The test suite compiles this file again for the baseline target alone and for AVX2
// alone, under other names (tests/geodesic/dopri5_lanes_baseline.cpp,
// dopri5_lanes_avx2.cpp), so that the clones a CPU without AVX-512 or without AVX2 runs
// are tested too.
#ifndef BENDRAY_DOPRI5_LANES_FUNCTION
#define BENDRAY_DOPRI5_LANES_FUNCTION kerrSchildDopri5Lanes
#define BENDRAY_DOPRI5_LANES_NORMS dopri5LaneErrorNorms
// Clones for AVX-512, AVX2 and the baseline, chosen at run time. AVX-512 brings fused
// multiply-adds, which GCC would contract a * b + c into (GNU C++ defaults to
// -ffp-contract=fast) and round once where the one-ray code rounds twice: the engine and
// the tests are built with -ffp-contract=off (CMakeLists.txt), so every lane keeps the
// one-ray code's roundings.
#define BENDRAY_DOPRI5_LANES_TARGETS __attribute__((target_clones("avx512f", "avx2", "default")))
#endif

namespace bendray {

namespace {

constexpr int W = kKerrLanes;

// out = y + h * sum, component by component and lane by lane, where sum(c, l) is the
// stage's combination of earlier stages written as the one-ray expression writes it
// (dopri5Stages: left to right, each coefficient times its stage).
template <class Sum>
[[gnu::always_inline]] inline void stageInput(const GeodesicLanes& y, const LaneScalars& h,
                                              const Sum& sum, GeodesicLanes& out) {
  for (int c = 0; c < 8; ++c)
    for (int l = 0; l < W; ++l) out.v[c][l] = y.v[c][l] + h.v[l] * sum(c, l);
}

}  // namespace

// Dormand & Prince 1980 coefficients (Hairer, Norsett & Wanner, "Solving ODEs I", 2nd ed.,
// sec. II.5) from kernels/shared/dopri5.h, combined exactly as its stage functions
// (which dopri5Stages in integrators.h calls) combine them.
BENDRAY_DOPRI5_LANES_TARGETS
void BENDRAY_DOPRI5_LANES_FUNCTION(const KerrSchildSpacetime& st, const GeodesicLanes& y,
                                   const GeodesicLanes& k1, const LaneScalars& h, Dopri5Lanes& r) {
  LaneScalars unused;
  GeodesicLanes in, k2;
  r.k1 = k1;
  // y + (h / 5) k1: the one-ray code scales h first.
  for (int c = 0; c < 8; ++c)
    for (int l = 0; l < W; ++l) in.v[c][l] = y.v[c][l] + (h.v[l] * shared::kDp21) * k1.v[c][l];
  kerrSchildDerivativesLanes(st, in, k2, unused);
  stageInput(
      y, h, [&](int c, int l) { return shared::kDp31 * k1.v[c][l] + shared::kDp32 * k2.v[c][l]; },
      in);
  kerrSchildDerivativesLanes(st, in, r.k3, unused);
  stageInput(
      y, h,
      [&](int c, int l) {
        return shared::kDp41 * k1.v[c][l] + shared::kDp42 * k2.v[c][l] +
               shared::kDp43 * r.k3.v[c][l];
      },
      in);
  kerrSchildDerivativesLanes(st, in, r.k4, unused);
  stageInput(
      y, h,
      [&](int c, int l) {
        return shared::kDp51 * k1.v[c][l] + shared::kDp52 * k2.v[c][l] +
               shared::kDp53 * r.k3.v[c][l] + shared::kDp54 * r.k4.v[c][l];
      },
      in);
  kerrSchildDerivativesLanes(st, in, r.k5, unused);
  stageInput(
      y, h,
      [&](int c, int l) {
        return shared::kDp61 * k1.v[c][l] + shared::kDp62 * k2.v[c][l] +
               shared::kDp63 * r.k3.v[c][l] + shared::kDp64 * r.k4.v[c][l] +
               shared::kDp65 * r.k5.v[c][l];
      },
      in);
  kerrSchildDerivativesLanes(st, in, r.k6, unused);
  stageInput(
      y, h,
      [&](int c, int l) {
        return shared::kDpB1 * k1.v[c][l] + shared::kDpB3 * r.k3.v[c][l] +
               shared::kDpB4 * r.k4.v[c][l] + shared::kDpB5 * r.k5.v[c][l] +
               shared::kDpB6 * r.k6.v[c][l];
      },
      r.y5);
  kerrSchildDerivativesLanes(st, r.y5, r.k7, r.h5);
  for (int c = 0; c < 8; ++c)
    for (int l = 0; l < W; ++l)
      r.err.v[c][l] = h.v[l] * (shared::kDpE1 * k1.v[c][l] + shared::kDpE3 * r.k3.v[c][l] +
                                shared::kDpE4 * r.k4.v[c][l] + shared::kDpE5 * r.k5.v[c][l] +
                                shared::kDpE6 * r.k6.v[c][l] + shared::kDpE7 * r.k7.v[c][l]);
}

BENDRAY_DOPRI5_LANES_TARGETS
void BENDRAY_DOPRI5_LANES_NORMS(const GeodesicLanes& err, const GeodesicLanes& y, double tolerance,
                                const LaneScalars& lengthScale, LaneScalars& norm) {
  for (int l = 0; l < W; ++l) {
    const double sx = tolerance * lengthScale.v[l];
    // std::max(|p_t|, glm::length(p)) as dopri5ErrorNorm takes it: (a < b) ? b : a, and
    // the length as glm sums the squares, (x^2 + y^2) + z^2.
    const double pt = std::abs(y.v[4][l]);
    const double p =
        std::sqrt(y.v[5][l] * y.v[5][l] + y.v[6][l] * y.v[6][l] + y.v[7][l] * y.v[7][l]);
    const double sp = tolerance * (pt < p ? p : pt);
    double e2 = 0;
    for (int i = 1; i < 4; ++i) {
      e2 += (err.v[i][l] / sx) * (err.v[i][l] / sx);
      e2 += (err.v[4 + i][l] / sp) * (err.v[4 + i][l] / sp);
    }
    const double n = std::sqrt(e2 / 6.0);
    norm.v[l] = std::isfinite(n) ? n : 1e10;
  }
}

}  // namespace bendray
