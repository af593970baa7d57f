// The walk of one ray to its fate, as src/geodesic/tracer.cpp's GeodesicWalk: straight
// stretches between influence regions (one scene query each) and integration steps
// inside them (every chord one scene query). walkPass is one pass over one Walk, the
// ray's state, which main repeats (and suspends between dispatches: ray_state.glsl);
// each of its steps is a function named as the GeodesicWalk member that does
// the same on the CPU (begin, attemptAllowed, tookDopri5 with rejected and control,
// takeFixedStep, accepted with intersectStep) or, where the CPU has none, by what it does
// (straightStretch, leavesWorld, cutStep).

#include "shared/chord_bound.h"

struct Trace {
  int fate;
  int object;
  int material;
  int steps;
  int stepsInside;  // steps that start inside an influence region (uniform mode counts them)
  int rejected;     // attempts rejected by dopri5's error test or the sagitta test
  rvec3 point;
  rvec3 normal;
  rvec3 direction;  // unit, of travel at the end
  rvec3 escape;     // asymptotic direction (escaped)
  real constraint;  // max |H| / p_t^2
  rvec4 p;          // covariant momentum at the end (at a hit: on the step's Hermite curve)
  rvec3 curvePoint;  // at a hit: the curve's point where p was taken (point: the chord's)
  // Set by shading for the camera ray (film.glsl): the redshift g of what it met and the
  // disk radius there (shading.glsl).
  real redshift;
  real diskRadius;
};

void finishHit(inout Trace tr, Hit h, rvec3 o, rvec3 d) {
  tr.fate = BR_FATE_HIT;
  tr.object = h.object;
  tr.material = h.material;
  tr.point = o + h.t * d;
  tr.normal = h.normal;
  tr.direction = d;
}

// The most chords a step near geometry is cut into before it is retried shorter.
const int kMaxPieces = 8;

#ifdef BR_FP32
const real kStepFloor = R(1e-6);
#else
const real kStepFloor = R(1e-13);
#endif

// The step controller's logarithms need no more than float (GLSL has no double log/exp).
real controlLog(real v) { return real(log(float(v))); }
real controlExp(real v) { return real(exp(float(v))); }

// One ray's walk (GeodesicWalk's members): the result so far, the state and its rate, the
// step controller's memory and the step being attempted.
struct Walk {
  Trace tr;
  rvec4 x, p;    // the state (spacetime.h convention: x = (t, x, y, z), p = (p_t, p_i))
  rvec4 fx, fp;  // its rate, d(x, p)/d(lambda)
  real path;     // coordinate path length so far
  real maxPath;  // the ray ends as escaped after this path length (shadow rays toward a light)
  bool marching;  // integrating (inside an influence region; everywhere in uniform mode)
  // Settings, read once.
  bool metric;       // not the newtonian model: |H| / p_t^2 is the constraint
  bool uniformMode;  // BR_MODE_UNIFORM
  bool adaptive;     // dopri5 inside regions (sceneAdaptive()), else fixed rk4 steps
  real tolerance, segmentTolerance;
  rvec3 worldCenter;
  real worldRadius;
  // dopri5's step memory is the step's coordinate length relative to the local scale
  // (stepScale), as tracer.cpp: a Sundman-type time transformation (Hairer, Lubich &
  // Wanner 2006, sec. VIII.2) under which a step's error changes slowly along the ray,
  // where the affine step carried over made rays falling inward fail the next
  // (smaller-scale) test about every other step. relativeStep = 0: start from the
  // fixed-step rule. logErrPrev: the PI controller's memory.
  real relativeStep;
  real logErrPrev;
  bool lastRejected;
  real hRetry;   // > 0: the length of the next attempt after a rejection
  int attempts;  // rejections of the step being attempted
  int passes;    // passes of the walk so far (walkPass: a step, an attempt or a stretch)
  // The step being attempted: its start, speed |dx/dlambda| and direction there, its
  // length scale and its affine length.
  rvec3 x0, d0;
  real speed, scale, h;
};

// One attempt of a step from the walk's state: its end state and rate, H there, and the
// controller's proposal for the step after it (dopri5; committed once it is accepted).
struct Attempt {
  rvec4 x, p, fx, fp;
  real ham;
  real relativeNext, logErrNext;
};

// The walk's settings, read once from the parameters (again where a walk resumes: the
// ray-state buffer holds only what changes along the ray: ray_state.glsl).
void walkSettings(inout Walk w) {
  w.metric = sceneModel() != BR_MODEL_NEWTONIAN;
  w.uniformMode = sceneMode() == BR_MODE_UNIFORM;
  w.worldCenter = rvec3(params.worldCenter);
  w.worldRadius = real(params.worldRadius);
  w.tolerance = real(params.tolerance);
  w.adaptive = sceneAdaptive();  // tolerance > 0 and the adaptive mode
  w.segmentTolerance = real(params.segmentTolerance);
}

// The walk of a ray from (x, p) that has taken no step yet.
Walk startWalk(rvec4 x, rvec4 p, real maxPath) {
  Walk w;
  walkSettings(w);
  w.tr.fate = BR_FATE_NUMERICAL_FAILURE;
  w.tr.object = -1;
  w.tr.material = 0;
  w.tr.steps = 0;
  w.tr.stepsInside = 0;
  w.tr.rejected = 0;
  w.tr.point = x.yzw;
  w.tr.normal = rvec3(R(0.0), R(0.0), R(1.0));
  w.tr.direction = rvec3(R(0.0), R(0.0), R(1.0));
  w.tr.escape = rvec3(R(0.0));
  w.tr.constraint = R(0.0);
  w.tr.p = p;
  w.tr.curvePoint = x.yzw;
  w.tr.redshift = R(0.0);
  w.tr.diskRadius = R(0.0);
  if (w.metric && p.x != R(0.0)) w.tr.constraint = abs(hamiltonian(x, p)) / (p.x * p.x);
  if (sceneModel() == BR_MODEL_NEWTONIAN) w.tr.constraint = abs(hamiltonian(x, p));
  w.path = R(0.0);
  w.maxPath = maxPath;
  w.marching = sceneMassCount() > 0 && (w.uniformMode || insideRegion(x.yzw) >= 0);
  w.x = x;
  w.p = p;
  geodesicRhs(x, p, w.fx, w.fp);
  w.relativeStep = R(0.0);
  w.logErrPrev = controlLog(kControlFirstErrorNorm);
  w.lastRejected = false;
  w.hRetry = R(0.0);
  w.attempts = 0;
  w.passes = 0;
  return w;
}

// Before a step (GeodesicWalk::begin): the speed and direction at the state. False: the
// ray has its fate (a zero or non-finite velocity).
bool begin(inout Walk w) {
  w.x0 = w.x.yzw;
  w.speed = length(w.fx.yzw);
  if (!(w.speed > R(0.0)) || isinf(w.speed) || isnan(w.speed)) {
    w.tr.fate = BR_FATE_NUMERICAL_FAILURE;
    return false;
  }
  w.d0 = w.fx.yzw / w.speed;
  return true;
}

// Outside every region: straight to the next region (or infinity), one query
// (GeodesicWalk::finishStraight where no region is left). False: the ray has its fate (a
// hit, or escaped); true: it entered a region, relaunched there along the direction its
// first-order bending turned it to, and marches on.
bool straightStretch(inout Walk w) {
  const real entry = sceneMassCount() > 0 ? nextRegionEntry(w.x0, w.d0) : kInf;
  const real remaining = w.maxPath - w.path;
  const real reach = min(entry, remaining);
  Hit h;
  if (intersectScene(w.x0, w.d0, reach, h)) {
    finishHit(w.tr, h, w.x0, w.d0);
    return false;
  }
  if (entry >= remaining) {
    w.tr.fate = BR_FATE_ESCAPED;
    w.tr.direction = w.d0;
    w.tr.escape = reach >= kInf ? applyTail(w.x0, w.d0) : w.d0;
    return false;
  }
  const rvec3 x1 = w.x0 + entry * w.d0;
  const rvec3 d1 = bendStretch(w.x0, x1, w.d0);
  relaunch(x1, d1, w.x, w.p);
  w.x.x += entry;
  w.path += entry;
  geodesicRhs(w.x, w.p, w.fx, w.fp);
  w.marching = true;
  w.relativeStep = R(0.0);
  w.lastRejected = false;
  w.hRetry = R(0.0);
  w.attempts = 0;
  return true;
}

// Uniform mode leaves the march only beyond everything, moving outward. True: the walk
// goes straight from here.
bool leavesWorld(inout Walk w) {
  if (!w.uniformMode) return false;
  const rvec3 rel = w.x0 - w.worldCenter;
  if (dot(rel, rel) > w.worldRadius * w.worldRadius && dot(rel, w.d0) > R(0.0)) {
    w.marching = false;
    return true;
  }
  return false;
}

// The step to attempt (GeodesicWalk::begin's step budget and step length, then
// attemptAllowed). Fixed steps: h = step * stepScale in coordinate length (tracer.cpp),
// or the uniform mode's step length; dopri5 starts from the same rule and then follows
// its controller; an attempt after a rejection has length hRetry. False: the ray has its
// fate (the step budget is spent, or the step underflowed or was attempted 60 times).
bool attemptAllowed(inout Walk w) {
  if (w.tr.steps >= params.maxSteps) {
    w.tr.fate = BR_FATE_BUDGET_EXHAUSTED;
    w.tr.direction = w.d0;
    return false;
  }
  w.scale = max(stepScale(w.x0), R(1e-12));
  w.h = w.uniformMode ? real(params.uniformStep) / w.speed : real(params.step) * w.scale / w.speed;
  if (w.adaptive && w.relativeStep > R(0.0)) w.h = w.relativeStep * w.scale / w.speed;
  if (w.hRetry > R(0.0)) w.h = w.hRetry;
  if (!(w.h * w.speed > kStepFloor * max(w.scale, R(1.0))) || w.attempts >= 60) {  // step underflow
    w.tr.fate = BR_FATE_NUMERICAL_FAILURE;
    return false;
  }
  return true;
}

// dopri5's error norm err rejects the attempt (GeodesicWalk::rejected): a shorter one next.
// A rejected attempt is a pass of its own (walkPass) with hRetry rather than a nested
// retry loop, so a dispatch's pass budget counts every attempt.
bool rejected(inout Walk w, real err) {
  if (!(err > R(1.0))) return false;
  w.hRetry = w.h * rejectedStepFactor(err);  // shared/step_control.h
  w.lastRejected = true;
  ++w.attempts;
  ++w.tr.rejected;
  return true;
}

// The attempt is accepted with error norm err (GeodesicWalk::control): PI control
// (Gustafsson; Hairer & Wanner II.4), beta = 0.04, as tracer.cpp (shared/step_control.h);
// the next step's proposal relative to the scale, never past the nearest mass.
void control(Walk w, inout Attempt a, real err) {
  const real logErr = controlLog(controlErrorNorm(err));
  const real fac = acceptedStepFactor(controlExp(controlExponent(logErr, w.logErrPrev)), w.lastRejected);
  a.relativeNext = nextRelativeStep(w.h, fac, w.speed, w.scale);
  a.logErrNext = logErr;
}

// dopri5's attempt of the step (GeodesicWalk::tookDopri5), with the CPU tracer's error
// norm (shared/dopri5.h): positions relative to the local length scale, momenta to |p|.
// False: rejected.
bool tookDopri5(inout Walk w, out Attempt a) {
  a.x = w.x;
  a.p = w.p;
  a.fx = w.fx;
  a.fp = w.fp;
  a.relativeNext = w.relativeStep;
  a.logErrNext = w.logErrPrev;
  BR_CLOCK_START(stepStart);
  rvec4 ex, ep;
  dopri5Step(a.x, a.p, a.fx, a.fp, w.h, ex, ep, a.ham);
  BR_CLOCK_ADD(gStepCycles, stepStart);
  const real err = dopri5ErrorNorm(ex.yzw, ep.yzw, w.p, w.tolerance, w.scale);
  if (rejected(w, err)) return false;
  control(w, a, err);
  return true;
}

// A fixed rk4 step (GeodesicWalk::takeFixedStep).
void takeFixedStep(Walk w, out Attempt a) {
  a.x = w.x;
  a.p = w.p;
  a.fx = w.fx;
  a.fp = w.fp;
  a.relativeNext = w.relativeStep;
  a.logErrNext = w.logErrPrev;
  BR_CLOCK_START(stepStart);
  rk4Step(a.x, a.p, a.fx, a.fp, w.h);
  geodesicRhsH(a.x, a.p, a.fx, a.fp, a.ham);
  BR_CLOCK_ADD(gStepCycles, stepStart);
}

// The chords the attempt's curve is cut into (the part of GeodesicWalk::intersectStep
// that cuts the step's dense output). Near geometry a step whose curve, the cubic Hermite
// interpolant of its end points and velocities, can stray more than the segment
// tolerance from its chord (sag: shared/chord_bound.h's bound, the Hermite curve's
// coefficients c3 = h f0 - (x1 - x0), c4 = 2 (x1 - x0) - h f0 - h f1, c5 = 0) is cut into
// that many chords of the interpolant (each piece's departure at most sag / pieces^2),
// queried in order by intersectStep: a few multiply-adds a piece instead of whole
// integration steps retried shorter. 0: the step would need more than kMaxPieces and is
// rejected, to be retried shorter.
int cutStep(inout Walk w, Attempt a) {
  int pieces = 1;
  if (!w.uniformMode && w.segmentTolerance > R(0.0)) {
    const rvec3 chord = a.x.yzw - w.x0, v0 = w.h * w.fx.yzw, v1 = w.h * a.fx.yzw;
    const real sag = chordDepartureBound(v0 - chord, R(2.0) * chord - v0 - v1, rvec3(R(0.0)), chord, R(0.0), R(1.0));
    if (sag > w.segmentTolerance && nearGeometry(w.x0, a.x.yzw, sag)) {
      const real needed = ceil(sqrt(sag / w.segmentTolerance));
      if (needed > real(kMaxPieces)) {
        w.hRetry = w.h * clamp(R(0.9) * sqrt(real(kMaxPieces) * real(kMaxPieces) * w.segmentTolerance / sag), R(0.05), R(0.7));
        ++w.attempts;
        ++w.tr.rejected;
        return 0;
      }
      pieces = int(needed);
    }
  }
  return pieces;
}

// Geometry along the accepted step w.x0 -> x1 (GeodesicWalk::intersectStep): its chords
// (one, or its Hermite pieces from the end velocities v0 and h f(x1)), one query each, in
// order; the path length grows by them. True: a hit (the ray's fate).
bool intersectStep(inout Walk w, rvec3 v0, rvec3 x1, int pieces, rvec4 p0, rvec4 dp0) {
  const rvec3 v1 = w.h * w.fx.yzw;
  rvec3 a = w.x0;
  real chord = R(0.0);
  for (int k = 1; k <= pieces; ++k) {
    const real s = real(k) / real(pieces), s2 = s * s, s3 = s2 * s;
    const rvec3 b = k == pieces ? x1
                                : (R(2.0) * s3 - R(3.0) * s2 + R(1.0)) * w.x0 + (s3 - R(2.0) * s2 + s) * v0 +
                                      (R(3.0) * s2 - R(2.0) * s3) * x1 + (s3 - s2) * v1;
    const real len = length(b - a);
    if (len > R(0.0)) {
      Hit hit;
      const rvec3 dc = (b - a) / len;
      if (intersectScene(a, dc, len, hit) && w.path + chord + hit.t <= w.maxPath) {
        finishHit(w.tr, hit, a, dc);
        // The momentum at the hit: the step's cubic Hermite curve of p at the chord's
        // fraction (GeodesicWalk::intersectStep reads the dense output there).
        const real u = (real(k - 1) + clamp(hit.t / len, R(0.0), R(1.0))) / real(pieces);
        const real u2 = u * u, u3 = u2 * u;
        w.tr.p = (R(2.0) * u3 - R(3.0) * u2 + R(1.0)) * p0 + (u3 - R(2.0) * u2 + u) * dp0 +
                 (R(3.0) * u2 - R(2.0) * u3) * w.p + (u3 - u2) * (w.h * w.fp);
        w.tr.curvePoint = (R(2.0) * u3 - R(3.0) * u2 + R(1.0)) * w.x0 + (u3 - R(2.0) * u2 + u) * v0 +
                          (R(3.0) * u2 - R(2.0) * u3) * x1 + (u3 - u2) * v1;
        return true;
      }
    }
    chord += len;
    a = b;
  }
  w.path += chord;
  return false;
}

// The attempt cut into `pieces` chords is accepted (GeodesicWalk::accepted): the walk
// moves to its end, then geometry along it, the path length, the constraint and capture.
// False: the ray has its fate.
bool accepted(inout Walk w, Attempt a, int pieces) {
  const rvec3 v0 = w.h * w.fx.yzw;  // the step's start velocity, for the Hermite pieces
  const rvec4 p0 = w.p, dp0 = w.h * w.fp;  // and its momentum, for the momentum at a hit
  w.hRetry = R(0.0);
  w.attempts = 0;
  if (w.adaptive) {
    w.relativeStep = a.relativeNext;
    w.logErrPrev = a.logErrNext;
    w.lastRejected = false;
  }
  w.x = a.x;
  w.p = a.p;
  w.fx = a.fx;
  w.fp = a.fp;
  ++w.tr.steps;
  // Adaptive mode marches only inside regions; uniform mode marches everywhere.
  if (!w.uniformMode || insideRegion(w.x0) >= 0) ++w.tr.stepsInside;
  const rvec3 x1 = w.x.yzw;
  if (any(isnan(w.x)) || any(isinf(w.x)) || any(isnan(w.p)) || any(isinf(w.p)) || any(isnan(w.fx))) {
    w.tr.fate = BR_FATE_NUMERICAL_FAILURE;
    return false;
  }
  if (intersectStep(w, v0, x1, pieces, p0, dp0)) return false;
  if (w.path >= w.maxPath) {
    w.tr.fate = BR_FATE_ESCAPED;
    w.tr.direction = normalize(w.fx.yzw);
    w.tr.escape = w.tr.direction;
    return false;
  }
  if (w.metric) {
    const real hv = abs(a.ham);
    w.tr.constraint = max(w.tr.constraint, hv / (w.p.x * w.p.x));
    const real scaled = hv / max(w.p.x * w.p.x, dot(w.p.yzw, w.p.yzw));
    if (!(scaled <= real(params.constraintLimit))) {
      w.tr.fate = BR_FATE_NUMERICAL_FAILURE;
      return false;
    }
  } else {
    w.tr.constraint = max(w.tr.constraint, abs(a.ham));
  }
  if (capturedBy(x1, w.x0) >= 0) {
    w.tr.fate = BR_FATE_CAPTURED;
    w.tr.direction = normalize(w.fx.yzw);
    return false;
  }
  if (!w.uniformMode && insideRegion(x1) < 0) w.marching = false;
  return true;
}

// The most passes of one walk: every pass steps, attempts a step or goes straight, and a
// step's attempts end at 60 (attemptAllowed), so only a fault would reach it.
const int kMaxPasses = 1000000;

// One pass of the walk: one step, one attempt of one or one straight stretch. False: the
// ray has its fate. A walk stops between two passes and resumes in a later dispatch from
// its saved state (ray_state.glsl's saveRay and loadRay) as if it had not stopped.
bool walkPass(inout Walk w) {
  if (++w.passes > kMaxPasses) {
    w.tr.fate = BR_FATE_BUDGET_EXHAUSTED;
    return false;
  }
  if (!begin(w)) return false;
  if (!w.marching) return straightStretch(w);
  if (leavesWorld(w)) return true;
  if (!attemptAllowed(w)) return false;
  Attempt a;
  if (w.adaptive) {
    if (!tookDopri5(w, a)) return true;  // rejected: attempted again, shorter
  } else {
    takeFixedStep(w, a);
  }
  const int pieces = cutStep(w, a);
  if (pieces == 0) return true;  // too far from its chord near geometry: attempted again, shorter
  return accepted(w, a, pieces);
}

// The trace of a walk with its fate (walkPass returned false): the momentum at the end is
// the walk's, but for a hit on a step's curve (intersectStep set it in the same pass, so
// the ray state need not keep it).
Trace finished(Walk w) {
  if (w.tr.fate != BR_FATE_HIT || !w.marching) {
    w.tr.p = w.p;
    w.tr.curvePoint = w.tr.point;  // a straight stretch: p is constant along it
  }
  return w.tr;
}
