// Tracing one null geodesic to its fate (docs/conventions.md "Ray fates"): integration with step
// control, capture, hits against scene geometry through a segment intersector (every
// step's chord is one query), the asymptotic escape direction, and the health signal.
#pragma once

#include "geodesic/fate.h"
#include "geodesic/segment_intersector.h"
#include "spacetime/spacetime.h"

#include <string>
#include <vector>

namespace bendray {

struct TraceOptions {
  IntegratorSettings integrator;
  const SegmentIntersector* intersector = nullptr;
  double segmentTolerance = 1e-3;  // scene units; chord departure bound near geometry
  bool refineHits = true;          // refine chord hits on the curve (dense output)
  double constraintLimit = 1e-2;   // Spacetime::scaledConstraint above this: numerical failure
  bool recordPath = false;
  // Stop as escaped once the coordinate path length exceeds this (shadow rays toward a
  // light stop at the light's distance); infinite by default.
  double maxPathLength = kInfinity;
  // Profiling (bendray profile), off by default and free when off. regions: spheres
  // (xyz centre, w radius), e.g. the Vulkan backend's influence regions; an accepted step
  // whose start lies inside one counts in TraceResult::stepsInRegions. timeQueries: the
  // wall time of every intersector query (segments, rays) is summed into
  // TraceResult::querySeconds, and that of one bounds test (nearGeometry) in
  // kBoundsTestSample into boundsSeconds.
  const std::vector<dvec4>* regions = nullptr;
  bool timeQueries = false;
};

struct TraceResult {
  Fate fate = Fate::NumericalFailure;
  int steps = 0;               // accepted integration steps
  int rejectedSteps = 0;       // dopri5 rejections and sagitta retries
  int segmentQueries = 0;      // intersector queries (chords, refinement, straight finish)
  double constraintMax = 0;    // max |H|/p_t^2 along the ray
  GeodesicState state;         // at the end (the hit, the last step, or the escape point)
  dvec3 direction{0.0};        // unit world direction of travel at the end
  dvec3 escapeDirection{0.0};  // asymptotic direction (escaped rays), tail applied
  bool hasHit = false;
  SegmentHit hit;
  int capturedBy = -1;              // mass index for captured rays
  double pathLength = 0;            // coordinate length travelled (sum of chords)
  bool reachedMaxPath = false;      // stopped by maxPathLength
  std::string reason;               // numerical failure / budget: what happened
  std::vector<GeodesicState> path;  // with recordPath: the start and every accepted step
  int stepsInRegions = 0;           // with TraceOptions::regions: steps that started inside one
  // With TraceOptions::timeQueries: queries timed and their summed wall time; bounds
  // tests made, those timed (every kBoundsTestSample-th, from the first) and their time.
  int timedQueries = 0;
  double querySeconds = 0;
  int boundsTests = 0, timedBoundsTests = 0;
  double boundsSeconds = 0;
};

inline constexpr int kBoundsTestSample = 8;

TraceResult traceGeodesic(const Spacetime& st, const GeodesicState& start, const TraceOptions& opt);

// traceGeodesic of starts[k] into results[k] for k < count, each result the same bit for
// bit. With one Kerr-Schild mass (kerrLanesSupported) and dopri5, kKerrLanes rays at a
// time in lockstep lanes, whose dopri5 steps, error norms and step-end tests are computed
// together (BM_KerrDiskRays: about 3.5x the rays per second of one ray at a time;
// docs/benchmarks.md).
void traceGeodesics(const Spacetime& st, const GeodesicState* starts, int count,
                    const TraceOptions& opt, TraceResult* results);

// What TraceOptions::timeQueries costs, measured on an empty call (the fastest of five
// batches of `calls`): the time a timed call adds to its caller, and the part of it that
// falls inside the timed interval (and so into TraceResult::querySeconds).
struct QueryTimerCost {
  double perCall = 0, insideInterval = 0;  // seconds
};
QueryTimerCost calibrateQueryTimer(int calls = 20000);

// The bending a ray from `position` along `direction` (moving outward) will still
// accumulate, to first order, summed over masses (radians; see tailOf in tracer.cpp for
// the formulas of the newtonian model and of Kerr-Schild coordinates).
double remainingBending(const Spacetime& st, const dvec3& position, const dvec3& direction);

// `direction` turned by each mass's first-order tail toward that mass.
dvec3 applyTail(const Spacetime& st, const dvec3& position, const dvec3& direction);

// The tracer's escape test of a ray at `position` moving along the unit `direction`:
// moving away from every mass (within 60 degrees of the outward radial) and the error
// left after the first-order tail (estimated as tail * 4M/r, the size of the
// second-order remainder) below `tolerance`.
bool hasEscaped(const Spacetime& st, const dvec3& position, const dvec3& direction,
                double tolerance);

}  // namespace bendray
