// The lockstep tracer's tests of a step's end, for kKerrLanes rays side by side on one
// Kerr-Schild hole (traceGeodesics in geodesic/tracer.h).
//
// Once a dopri5 step is accepted, one ray's tracer runs a chain of square roots and
// divisions on the step's end: the chord and the bound on its curve's departure from it, the
// constraint, capture, and, before the next step, the speed and direction, the escape test and the
// step scale. One ray at a time each waits on the one before; here every lane's are
// computed from the step over lanes (y0, y5, k7, h5) side by side, and the tracer keeps
// only the decisions per lane. Every lane runs the one-ray code's floating-point
// operations in the same order (compiled for the baseline target and, where the CPU has
// them, AVX2 and AVX-512, without fused multiply-adds), so each value equals the one-ray
// tracer's bit for bit.
#pragma once

#include "geodesic/dopri5_lanes.h"

#include <cstdint>

namespace bendray {

// dopri5's dense output of each lane: DenseStep::setDopri5's coefficients c2..c5 (c1 is
// the step's start).
struct Dopri5DenseLanes {
  GeodesicLanes c2, c3, c4, c5;
};

// One lane's step end, as the tracer reads it (StepEndLanes::lane).
struct StepEnd {
  bool finite;        // y5 and the coordinate velocity at it are finite
  dvec3 position;     // x1, the spatial position of y5 (read from the lanes, where a copy
                      // of a just-stored state would stall the loads on store forwarding)
  double chord;       // |x1 - x0|, the step's chord
  dvec3 midpoint;     // the dense position at theta = 1/2
  double chordBound;  // DenseStep::chordDepartureBound(0, 1, x1 - x0): the most the curve strays
  double relativeConstraint, scaledConstraint;  // |H| / p_t^2 and |H| / max(p_t^2, |p|^2) at y5
  bool captured;                                // Spacetime::capturedBy(x1, x0) == 0
  // Before the next step from y5: the coordinate speed |dx/dlambda| and direction, the
  // escape test (hasEscaped, tracer.h; only meaningful for a finite, positive speed) and
  // max(Spacetime::stepScale(x1), 1e-12).
  double speed;
  dvec3 direction;
  bool escaped;
  double lengthScale;
};

// Every lane's StepEnd, side by side.
struct StepEndLanes {
  LaneScalars position[3], chord, midpoint[3], chordBound, relativeConstraint, scaledConstraint,
      speed, direction[3], lengthScale;
  // 1 or 0 (numbers as wide as the others, so that the lanes' loop stays in vector
  // registers).
  std::int64_t finite[kKerrLanes], captured[kKerrLanes], escaped[kKerrLanes];

  StepEnd lane(int l) const {
    return {finite[l] != 0,
            dvec3(position[0].v[l], position[1].v[l], position[2].v[l]),
            chord.v[l],
            dvec3(midpoint[0].v[l], midpoint[1].v[l], midpoint[2].v[l]),
            chordBound.v[l],
            relativeConstraint.v[l],
            scaledConstraint.v[l],
            captured[l] != 0,
            speed.v[l],
            dvec3(direction[0].v[l], direction[1].v[l], direction[2].v[l]),
            escaped[l] != 0,
            lengthScale.v[l]};
  }
};

// Lane by lane, the dense output (DenseStep::setDopri5(y0, r, h)) and the step end of the
// step r from y0 (kerrSchildDopri5Lanes), with hasEscaped's tolerance escapeTolerance.
// Requires kerrLanesSupported(st).
void kerrSchildStepEndLanes(const KerrSchildSpacetime& st, const GeodesicLanes& y0,
                            const LaneScalars& h, const Dopri5Lanes& r, double escapeTolerance,
                            Dopri5DenseLanes& dense, StepEndLanes& end);

}  // namespace bendray
