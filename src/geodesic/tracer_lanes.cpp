#include "geodesic/tracer_lanes.h"

#include "spacetime/orbits.h"

#include <shared/chord_bound.h>
#include <shared/dopri5.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

// The test suite compiles this file again for the baseline target alone and for AVX2
// alone, under other names (tests/geodesic/tracer_lanes_baseline.cpp,
// tracer_lanes_avx2.cpp), so that the clones a CPU without AVX-512 or without AVX2 runs
// are tested too.
#ifndef BENDRAY_STEP_END_LANES_FUNCTION
#define BENDRAY_STEP_END_LANES_FUNCTION kerrSchildStepEndLanes
// Clones for AVX-512, AVX2 and the baseline, chosen at run time. AVX-512 brings fused
// multiply-adds, which GCC would contract a * b + c into (GNU C++ defaults to
// -ffp-contract=fast) and round once where the one-ray code rounds twice: the engine and
// the tests are built with -ffp-contract=off (CMakeLists.txt), so every lane keeps the
// one-ray code's roundings.
#define BENDRAY_STEP_END_LANES_TARGETS __attribute__((target_clones("avx512f", "avx2", "default")))
#endif

namespace bendray {

namespace {

constexpr int W = kKerrLanes;

// The hole's numbers as values, so that the loop over lanes keeps them in registers.
struct Hole {
  double cx, cy, cz;
  double mass, absMass, a;
  double e1x, e1y, e1z, e2x, e2y, e2z, e3x, e3y, e3z;  // Frame (toLocal = dots with e1, e2, e3)
  double captureRadius, bodyRadius, rPlus;             // rPlus: the outer horizon (holes only)
};

// Spacetime::massRadius: the Kerr-Schild radius of the point rel (relative to the
// centre), shared::kerrSchildRadius of its local coordinates, or |rel| for a = 0.
template <bool kSpin>
[[gnu::always_inline]] inline double massRadius(const Hole& m, double x, double y, double z,
                                                double length) {
  if constexpr (!kSpin) {
    return length;
  } else {
    // Frame::toLocal: glm::dot(e, v) = (e.x v.x + e.y v.y) + e.z v.z.
    const double lx = m.e1x * x + m.e1y * y + m.e1z * z;
    const double ly = m.e2x * x + m.e2y * y + m.e2z * z;
    const double lz = m.e3x * x + m.e3y * y + m.e3z * z;
    const double a2 = m.a * m.a;
    const double w = (lx * lx + ly * ly + lz * lz) - a2;
    return std::sqrt(0.5 * w + std::sqrt(0.25 * w * w + a2 * lz * lz));
  }
}

// A decision as a number as wide as the lanes' doubles (1 or 0), so that the loop over
// lanes holds no narrower type and runs in vector registers.
[[gnu::always_inline]] inline std::int64_t flag(bool decision) { return decision ? 1 : 0; }

// decision ? a : b, picked bit by bit: with `?:` the compiler moves the arithmetic of a
// and b into branches of their own, which it then may not run unconditionally (a
// division could raise a floating-point exception the source would not), and the loop
// over lanes would not vectorize.
[[gnu::always_inline]] inline double pick(std::int64_t decision, double a, double b) {
  const std::uint64_t all =
      0 - static_cast<std::uint64_t>(decision);  // every bit of decision (1 or 0)
  return std::bit_cast<double>((std::bit_cast<std::uint64_t>(a) & all) |
                               (std::bit_cast<std::uint64_t>(b) & ~all));
}

template <bool kSpin>
[[gnu::always_inline]] inline void stepEnd(const Hole& m, const GeodesicLanes& y0,
                                           const LaneScalars& h, const Dopri5Lanes& r,
                                           double escapeTolerance,
                                           Dopri5DenseLanes& __restrict dense,
                                           StepEndLanes& __restrict end) {
  // The outputs alias no input (__restrict): otherwise the loops would need more run-time
  // alias checks than the compiler makes, and would not vectorize.
  // DenseStep::setDopri5 (Hairer, Norsett & Wanner, "Solving ODEs I", sec. II.6: the dense
  // output of Shampine 1986), its expressions as GeodesicState's operators evaluate them.
  // Coefficients from kernels/shared/dopri5.h.
  constexpr double d1 = shared::kDpD1, d3 = shared::kDpD3, d4 = shared::kDpD4, d5 = shared::kDpD5,
                   d6 = shared::kDpD6, d7 = shared::kDpD7;
  for (int c = 0; c < 8; ++c)
    for (int l = 0; l < W; ++l) {
      const double c2 = r.y5.v[c][l] + (-1.0) * y0.v[c][l];
      const double c3 = h.v[l] * r.k1.v[c][l] + (-1.0) * c2;
      dense.c2.v[c][l] = c2;
      dense.c3.v[c][l] = c3;
      dense.c4.v[c][l] = c2 + (-h.v[l]) * r.k7.v[c][l] + (-1.0) * c3;
      dense.c5.v[c][l] = h.v[l] * (d1 * r.k1.v[c][l] + d3 * r.k3.v[c][l] + d4 * r.k4.v[c][l] +
                                   d5 * r.k5.v[c][l] + d6 * r.k6.v[c][l] + d7 * r.k7.v[c][l]);
    }
  for (int l = 0; l < W; ++l) {
    const double x0 = y0.v[1][l], y0y = y0.v[2][l], z0 = y0.v[3][l];
    const double x1 = r.y5.v[1][l], y1 = r.y5.v[2][l], z1 = r.y5.v[3][l];
    // Every value below is computed for every lane and the decisions combined with & (no
    // branches), so that the loop runs in vector registers.
    // std::isfinite(v) as |v| <= the largest double (false for infinities and NaN), which
    // vectorizes.
    constexpr double kLargest = std::numeric_limits<double>::max();
    std::int64_t finite = 1;
    for (int c = 0; c < 8; ++c) finite &= flag(std::abs(r.y5.v[c][l]) <= kLargest);
    for (int c = 0; c < 4; ++c) finite &= flag(std::abs(r.k7.v[c][l]) <= kLargest);
    end.finite[l] = finite;
    end.position[0].v[l] = x1;
    end.position[1].v[l] = y1;
    end.position[2].v[l] = z1;
    // The chord: glm::length(x1 - x0).
    const double cx = x1 - x0, cy = y1 - y0y, cz = z1 - z0;
    end.chord.v[l] = std::sqrt(cx * cx + cy * cy + cz * cz);
    // DenseStep::position(0.5) (u = 1 - 0.5), and DenseStep::chordDepartureBound(0, 1, x1 - x0).
    for (int i = 0; i < 3; ++i) {
      const int c = 1 + i;
      end.midpoint[i].v[l] =
          y0.v[c][l] +
          0.5 * (dense.c2.v[c][l] +
                 0.5 * (dense.c3.v[c][l] + 0.5 * (dense.c4.v[c][l] + 0.5 * dense.c5.v[c][l])));
    }
    const auto xyz = [&](const GeodesicLanes& g) { return dvec3(g.v[1][l], g.v[2][l], g.v[3][l]); };
    end.chordBound.v[l] =
        shared::chordDepartureBound(xyz(dense.c3), xyz(dense.c4), xyz(dense.c5),
                                    dvec3(x1, y1, z1) - dvec3(x0, y0y, z0), 0.0, 1.0);
    // The constraint at y5 (GeodesicWalk::accepted): |H| / p_t^2 and |H| / max(p_t^2, |p|^2).
    const double hAbs = std::abs(r.h5.v[l]);
    const double pt = r.y5.v[4][l], px = r.y5.v[5][l], py = r.y5.v[6][l], pz = r.y5.v[7][l];
    const double pt2 = pt * pt, p2 = px * px + py * py + pz * pz;
    end.relativeConstraint.v[l] = hAbs / pt2;
    const double larger = pick(flag(pt2 < p2), p2, pt2);  // std::max(pt2, p2)
    end.scaledConstraint.v[l] = hAbs / larger;
    // Relative to the hole, at both ends.
    const double rx = x1 - m.cx, ry = y1 - m.cy, rz = z1 - m.cz;
    const double dist2 = rx * rx + ry * ry + rz * rz;
    const double dist = std::sqrt(dist2);
    const double radius1 = massRadius<kSpin>(m, rx, ry, rz, dist);
    const double qx = x0 - m.cx, qy = y0y - m.cy, qz = z0 - m.cz;
    const double radius0 = massRadius<kSpin>(m, qx, qy, qz, std::sqrt(qx * qx + qy * qy + qz * qz));
    // Spacetime::capturedBy(x1, x0) of one mass.
    end.captured[l] = flag(m.captureRadius > 0) &
                      flag(!(dist2 > m.captureRadius * m.captureRadius + m.a * m.a)) &
                      flag(radius1 < m.captureRadius) & flag(radius1 <= radius0);
    // Spacetime::stepScale(x1) of one mass (std::min(a, b) is (b < a) ? b : a, and
    // std::max(a, b) is (a < b) ? b : a), then std::max(scale, 1e-12) as begin() takes it.
    const double gap = radius1 - m.rPlus, floor = 1e-9 * m.mass;
    const double shell = 4.0 * pick(flag(gap < floor), floor, gap);
    const std::int64_t shrink =
        flag(m.captureRadius > 0) & flag(dist < 2.0 * m.captureRadius) & flag(shell < dist);
    const double d = pick(shrink, shell, dist);
    const double scale = pick(flag(d < kInfinity), d, kInfinity);
    end.lengthScale.v[l] = pick(flag(scale < 1e-12), 1e-12, scale);
    // The speed and direction at y5 (GeodesicWalk::begin): glm::length(v), v / speed.
    const double vx = r.k7.v[1][l], vy = r.k7.v[2][l], vz = r.k7.v[3][l];
    const double speed = std::sqrt(vx * vx + vy * vy + vz * vz);
    const double dx = vx / speed, dy = vy / speed, dz = vz / speed;
    end.speed.v[l] = speed;
    end.direction[0].v[l] = dx;
    end.direction[1].v[l] = dy;
    end.direction[2].v[l] = dz;
    // hasEscaped (tracer.cpp) of one mass: outward and far enough, then the error left
    // after the first-order tail, shared::straightTail (general relativity), below the
    // tolerance. Both of the tail's branches computed, the taken one kept.
    const std::int64_t outward = flag(!(rx * dx + ry * dy + rz * dz < 0.5 * dist)) &
                                 flag(!(dist < 10.0 * m.absMass)) &
                                 flag(!(dist < 2.0 * m.bodyRadius));
    const double nx = rx / dist, ny = ry / dist, nz = rz / dist;
    const double cosine = nx * dx + ny * dy + nz * dz;
    const double ux = nx - cosine * dx, uy = ny - cosine * dy, uz = nz - cosine * dz;
    const double s = std::sqrt(ux * ux + uy * uy + uz * uz);
    const double b = dist * s;
    const double leaving =
        m.mass * s * s * s * (2.0 + cosine) / (dist * (1.0 + cosine) * (1.0 + cosine));
    const double passing = m.mass / b * (1.0 - cosine) * (1.0 - cosine) * (2.0 + cosine);
    const double tail =
        pick(flag(!(s > 1e-30)), 0.0, std::abs(pick(flag(cosine >= 0.0), leaving, passing)));
    const double residual = 0.0 + tail * 4.0 * m.absMass / dist;
    end.escaped[l] = outward & flag(residual < escapeTolerance);
  }
}

}  // namespace

BENDRAY_STEP_END_LANES_TARGETS
void BENDRAY_STEP_END_LANES_FUNCTION(const KerrSchildSpacetime& st, const GeodesicLanes& y0,
                                     const LaneScalars& h, const Dopri5Lanes& r,
                                     double escapeTolerance, Dopri5DenseLanes& dense,
                                     StepEndLanes& end) {
  const MassTerm& t = st.masses().front();
  const Hole m{t.center.x,       t.center.y,
               t.center.z,       t.mass,
               std::abs(t.mass), t.a,
               t.frame.e1.x,     t.frame.e1.y,
               t.frame.e1.z,     t.frame.e2.x,
               t.frame.e2.y,     t.frame.e2.z,
               t.frame.e3.x,     t.frame.e3.y,
               t.frame.e3.z,     t.captureRadius,
               t.bodyRadius,     t.captureRadius > 0 ? horizonRadius(t.mass, t.a / t.mass) : 0.0};
  if (t.a == 0) stepEnd<false>(m, y0, h, r, escapeTolerance, dense, end);
  else stepEnd<true>(m, y0, h, r, escapeTolerance, dense, end);
}

}  // namespace bendray
