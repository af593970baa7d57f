// One dopri5 step of kKerrLanes rays side by side on one Kerr-Schild hole: the lockstep
// tracer's step (traceGeodesics in geodesic/tracer.h).
//
// dopri5Stages (integrators.h) over GeodesicLanes builds every stage's input from
// temporaries a block of rays wide, one operator at a time; here each stage input is one
// pass over the block, and the whole step is compiled for the baseline target and, where
// the CPU has them, AVX2 and AVX-512 (chosen at run time, without fused multiply-adds).
// Every lane runs the one-ray step's floating-point operations in the same order, so
// each lane equals dopri5Step of the same ray bit for bit.
#pragma once

#include "geodesic/integrators.h"
#include "spacetime/kerr_schild_lanes.h"

namespace bendray {

using Dopri5Lanes = Dopri5Stages<GeodesicLanes, LaneScalars>;

// Lane by lane, dopri5Step(st, y, k1, h) into r. Requires kerrLanesSupported(st).
void kerrSchildDopri5Lanes(const KerrSchildSpacetime& st, const GeodesicLanes& y,
                           const GeodesicLanes& k1, const LaneScalars& h, Dopri5Lanes& r);

// Lane by lane, norm = dopri5ErrorNorm(err, y, tolerance, lengthScale) (integrators.h),
// bit for bit: the rays' error norms side by side, where one ray's would wait on its
// chain of square roots and divisions.
void dopri5LaneErrorNorms(const GeodesicLanes& err, const GeodesicLanes& y, double tolerance,
                          const LaneScalars& lengthScale, LaneScalars& norm);

}  // namespace bendray
