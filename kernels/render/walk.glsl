// The walk of one ray to its fate (src/geodesic/tracer.cpp): straight stretches between
// influence regions, integration steps inside them, every chord one scene query.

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
};

// Sum over masses of the first-order turn still to come at (pos, d), as a rotation of d.
rvec3 applyTail(rvec3 pos, rvec3 d) {
  rvec3 turned = d;
  for (int i = 0; i < params.massCount; ++i) {
    rvec3 toward;
    const real turn = straightTail(pos - massCenter(i), d, massM(i), params.model == BR_MODEL_NEWTONIAN, toward);
    turned += turn * toward;
  }
  return normalize(turned);
}

// The bending a straight stretch a -> b (direction d) ignores, to first order: the tail
// at a minus the tail at b, for each mass.
rvec3 bendStretch(rvec3 a, rvec3 b, rvec3 d) {
  rvec3 turned = d;
  for (int i = 0; i < params.massCount; ++i) {
    rvec3 towardA, towardB;
    const bool newtonian = params.model == BR_MODEL_NEWTONIAN;
    const real ta = straightTail(a - massCenter(i), d, massM(i), newtonian, towardA);
    const real tb = straightTail(b - massCenter(i), d, massM(i), newtonian, towardB);
    turned += (ta - tb) * towardA;
  }
  return normalize(turned);
}

int insideRegion(rvec3 pos) {
  for (int i = 0; i < params.massCount; ++i) {
    const rvec3 rel = pos - massCenter(i);
    const real radius = real(masses[i].radii.z);
    if (dot(rel, rel) < radius * radius) return i;
  }
  return -1;
}

// Distance along d (unit) from pos to where it next enters an influence region, or kInf.
real nextRegionEntry(rvec3 pos, rvec3 d) {
  real best = kInf;
  for (int i = 0; i < params.massCount; ++i) {
    real t0, t1;
    if (!sphereRoots(pos, d, massCenter(i), real(masses[i].radii.z), t0, t1)) continue;
    if (t1 <= R(0.0)) continue;  // behind
    best = min(best, max(t0, R(0.0)));
  }
  return best;
}

void finishHit(inout Trace tr, Hit h, rvec3 o, rvec3 d) {
  tr.fate = kHit;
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

// Whether the box around the chord a -> b, widened by margin, can touch any geometry
// (the box of the finite geometry; always with a plane).
bool nearGeometry(rvec3 a, rvec3 b, real margin) {
  if (params.geometryLower.w == 0.0) return false;
  if (params.geometryUpper.w != 0.0) return true;
  const vec3 lo = vec3(min(a, b) - margin), hi = vec3(max(a, b) + margin);
  return all(lessThanEqual(lo, params.geometryUpper.xyz)) && all(greaterThanEqual(hi, params.geometryLower.xyz));
}

// Traces one ray from (x, p) to its fate. maxPath: stop as escaped after this coordinate
// path length (shadow rays toward a light).
Trace traceRay(rvec4 x, rvec4 p, real maxPath) {
  Trace tr;
  tr.fate = kFailure;
  tr.object = -1;
  tr.material = 0;
  tr.steps = 0;
  tr.stepsInside = 0;
  tr.rejected = 0;
  tr.point = x.yzw;
  tr.normal = rvec3(R(0.0), R(0.0), R(1.0));
  tr.direction = rvec3(R(0.0), R(0.0), R(1.0));
  tr.escape = rvec3(R(0.0));
  tr.constraint = R(0.0);
  const bool metric = params.model != BR_MODEL_NEWTONIAN;
  if (metric && p.x != R(0.0)) tr.constraint = abs(hamiltonian(x, p)) / (p.x * p.x);
  if (params.model == BR_MODEL_NEWTONIAN) tr.constraint = abs(hamiltonian(x, p));
  const bool uniformMode = params.mode == BR_MODE_UNIFORM;
  const rvec3 worldCenter = rvec3(params.world.xyz);
  const real worldRadius = real(params.world.w);
  real path = R(0.0);
  bool marching = params.massCount > 0 && (uniformMode || insideRegion(x.yzw) >= 0);
  rvec4 fx, fp;
  real ham;
  geodesicRhsH(x, p, fx, fp, ham);
  // dopri5 inside regions (params.control.x > 0), with the CPU tracer's error norm and PI
  // controller; otherwise fixed rk4 steps. The controller's step memory is the step's
  // coordinate length relative to the local scale (stepScale), as tracer.cpp: a
  // Sundman-type time transformation (Hairer, Lubich & Wanner 2006, sec. VIII.2) under
  // which a step's error changes slowly along the ray, where the affine step carried over
  // made rays falling inward fail the next (smaller-scale) test about every other step.
  // relativeStep = 0: start from the fixed-step rule.
  const real tolerance = real(params.control.x);
  const bool adaptiveSteps = tolerance > R(0.0) && !uniformMode;
  const real segmentTolerance = real(params.control.y);
  real relativeStep = R(0.0);
  real logErrPrev = controlLog(R(1e-4));
  bool lastRejected = false;
  real hRetry = R(0.0);  // > 0: the length of the next attempt after a rejection
  int attempts = 0;       // rejections of the step being attempted

  for (int guard = 0; guard < 1000000; ++guard) {
    const rvec3 x0 = x.yzw;
    const real speed = length(fx.yzw);
    if (!(speed > R(0.0)) || isinf(speed) || isnan(speed)) {
      tr.fate = kFailure;
      return tr;
    }
    const rvec3 d0 = fx.yzw / speed;
    if (!marching) {
      // Straight: to the next region (or infinity), one query.
      const real entry = params.massCount > 0 ? nextRegionEntry(x0, d0) : kInf;
      const real remaining = maxPath - path;
      const real reach = min(entry, remaining);
      Hit h;
      if (intersectScene(x0, d0, reach, h)) {
        finishHit(tr, h, x0, d0);
        return tr;
      }
      if (entry >= remaining) {
        tr.fate = kEscaped;
        tr.direction = d0;
        tr.escape = reach >= kInf ? applyTail(x0, d0) : d0;
        return tr;
      }
      const rvec3 x1 = x0 + entry * d0;
      const rvec3 d1 = bendStretch(x0, x1, d0);
      relaunch(x1, d1, x, p);
      x.x += entry;
      path += entry;
      geodesicRhsH(x, p, fx, fp, ham);
      marching = true;
      relativeStep = R(0.0);
      lastRejected = false;
      hRetry = R(0.0);
      attempts = 0;
      continue;
    }
    if (uniformMode) {
      // Uniform mode leaves the march only beyond everything, moving outward.
      const rvec3 rel = x0 - worldCenter;
      if (dot(rel, rel) > worldRadius * worldRadius && dot(rel, d0) > R(0.0)) {
        marching = false;
        continue;
      }
    }
    if (tr.steps >= params.maxSteps) {
      tr.fate = kBudget;
      tr.direction = d0;
      return tr;
    }
    // Fixed steps: h = step * stepScale in coordinate length (tracer.cpp), or the uniform
    // mode's step length; dopri5 starts from the same rule. A step whose chord strays
    // more than the segment tolerance from the curve near geometry is retried shorter
    // (tracer.cpp's sagitta control; here the sagitta is the cubic Hermite midpoint's
    // offset from the chord, |h (f0 - f1)| / 8, from the end points' velocities).
    // A rejected attempt (dopri5's error test or the sagitta test) goes round the main
    // loop again with hRetry rather than through a nested retry loop, which would spend
    // lavapipe's loop cap (the probe at the end of main) on passes that step nowhere.
    const real scale = max(stepScale(x0), R(1e-12));
    real h = uniformMode ? real(params.limits.y) / speed : real(params.limits.x) * scale / speed;
    if (adaptiveSteps && relativeStep > R(0.0)) h = relativeStep * scale / speed;
    if (hRetry > R(0.0)) h = hRetry;
    if (!(h * speed > kStepFloor * max(scale, R(1.0))) || attempts >= 60) {  // step underflow
      tr.fate = kFailure;
      return tr;
    }
    rvec4 xn = x, pn = p, kx = fx, kp = fp;
    real relativeNext = relativeStep, logErrNext = logErrPrev;
    BR_CLOCK_START(stepStart);
    if (adaptiveSteps) {
      rvec4 ex, ep;
      dopri5Step(xn, pn, kx, kp, h, ex, ep, ham);
      BR_CLOCK_ADD(gStepCycles, stepStart);
      // Error norm: positions relative to the local length scale, momenta to |p|.
      const rvec3 qx = ex.yzw / (tolerance * scale);
      const rvec3 qp = ep.yzw / (tolerance * max(abs(p.x), length(p.yzw)));
      real err = sqrt((dot(qx, qx) + dot(qp, qp)) / R(6.0));
      if (isnan(err) || isinf(err)) err = R(1e10);
      if (err > R(1.0)) {
        hRetry = h * max(R(0.2), R(0.9) / sqrt(sqrt(sqrt(err))));
        lastRejected = true;
        ++attempts;
        ++tr.rejected;
        continue;
      }
      // PI control (Gustafsson; Hairer & Wanner II.4), beta = 0.04, as tracer.cpp.
      const real beta = R(0.04), alpha = R(0.2) - R(0.75) * beta;
      const real logErr = controlLog(max(err, R(1e-10)));
      const real fac = clamp(R(0.9) * controlExp(-alpha * logErr + beta * logErrPrev), R(0.2), lastRejected ? R(1.0) : R(10.0));
      relativeNext = min(h * fac * speed / scale, R(1.0));  // never past the nearest mass
      logErrNext = logErr;
    } else {
      rk4Step(xn, pn, kx, kp, h);
      geodesicRhsH(xn, pn, kx, kp, ham);
      BR_CLOCK_ADD(gStepCycles, stepStart);
    }
    // Near geometry a step whose chord strays more than the segment tolerance from the
    // curve is cut into `pieces` chords of its cubic Hermite interpolant (each piece's
    // sagitta about sag / pieces^2), queried in order below, as tracer.cpp cuts the
    // step's dense output: a few multiply-adds a piece instead of whole integration steps
    // retried shorter. Only a step that would need more than kMaxPieces is retried.
    int pieces = 1;
    if (!uniformMode && segmentTolerance > R(0.0)) {
      const real sag = R(0.125) * length(h * (fx.yzw - kx.yzw));
      if (sag > segmentTolerance && nearGeometry(x0, xn.yzw, sag)) {
        const real needed = ceil(sqrt(sag / segmentTolerance));
        if (needed > real(kMaxPieces)) {
          hRetry = h * clamp(R(0.9) * sqrt(real(kMaxPieces) * real(kMaxPieces) * segmentTolerance / sag), R(0.05), R(0.7));
          ++attempts;
          ++tr.rejected;
          continue;
        }
        pieces = int(needed);
      }
    }
    const rvec3 v0 = h * fx.yzw;  // the step's end velocities, for the Hermite pieces
    hRetry = R(0.0);
    attempts = 0;
    if (adaptiveSteps) {
      relativeStep = relativeNext;
      logErrPrev = logErrNext;
      lastRejected = false;
    }
    x = xn;
    p = pn;
    fx = kx;
    fp = kp;
    ++tr.steps;
    // Adaptive mode marches only inside regions; uniform mode marches everywhere.
    if (!uniformMode || insideRegion(x0) >= 0) ++tr.stepsInside;
    const rvec3 x1 = x.yzw;
    if (any(isnan(x)) || any(isinf(x)) || any(isnan(p)) || any(isinf(p)) || any(isnan(fx))) {
      tr.fate = kFailure;
      return tr;
    }
    // The step's chords (one, or its Hermite pieces), one query each, in order.
    const rvec3 v1 = h * fx.yzw;
    rvec3 a = x0;
    real chord = R(0.0);
    for (int k = 1; k <= pieces; ++k) {
      const real s = real(k) / real(pieces), s2 = s * s, s3 = s2 * s;
      const rvec3 b = k == pieces ? x1
                                  : (R(2.0) * s3 - R(3.0) * s2 + R(1.0)) * x0 + (s3 - R(2.0) * s2 + s) * v0 +
                                        (R(3.0) * s2 - R(2.0) * s3) * x1 + (s3 - s2) * v1;
      const real len = length(b - a);
      if (len > R(0.0)) {
        Hit hit;
        const rvec3 dc = (b - a) / len;
        if (intersectScene(a, dc, len, hit) && path + chord + hit.t <= maxPath) {
          finishHit(tr, hit, a, dc);
          return tr;
        }
      }
      chord += len;
      a = b;
    }
    path += chord;
    if (path >= maxPath) {
      tr.fate = kEscaped;
      tr.direction = normalize(fx.yzw);
      tr.escape = tr.direction;
      return tr;
    }
    if (metric) {
      const real hv = abs(ham);
      tr.constraint = max(tr.constraint, hv / (p.x * p.x));
      const real scaled = hv / max(p.x * p.x, dot(p.yzw, p.yzw));
      if (!(scaled <= real(params.limits.z))) {
        tr.fate = kFailure;
        return tr;
      }
    } else {
      tr.constraint = max(tr.constraint, abs(ham));
    }
    if (capturedBy(x1, x0) >= 0) {
      tr.fate = kCaptured;
      tr.direction = normalize(fx.yzw);
      return tr;
    }
    if (!uniformMode && insideRegion(x1) < 0) marching = false;
  }
  tr.fate = kBudget;
  return tr;
}
