#include "geodesic/tracer.h"

#include "geodesic/integrators.h"

#include <shared/straight_tail.h>

#include <algorithm>
#include <chrono>

namespace bendray {

namespace {

dvec3 spatial(const dvec4& v) { return {v.y, v.z, v.w}; }

// First-order tail of one mass: kernels/shared/straight_tail.h (shared with the GPU),
// the bending still to come for a ray at x moving along d, and the unit vector the
// direction turns toward.
double tailOf(const MassTerm& m, bool newtonian, const dvec3& x, const dvec3& d, dvec3& toward) {
  return shared::straightTail(x - m.center, d, m.mass, newtonian, toward);
}

}  // namespace

double remainingBending(const Spacetime& st, const dvec3& position, const dvec3& direction) {
  double total = 0;
  dvec3 toward;
  for (const MassTerm& m : st.masses())
    total += std::abs(tailOf(m, st.isNewtonian(), position, direction, toward));
  return total;
}

dvec3 applyTail(const Spacetime& st, const dvec3& position, const dvec3& direction) {
  dvec3 d = direction;
  for (const MassTerm& m : st.masses()) {
    dvec3 toward;
    const double delta = tailOf(m, st.isNewtonian(), position, direction, toward);
    d += delta * toward;  // small-angle rotation; renormalized below
  }
  return glm::normalize(d);
}

namespace {

// Escape test: moving away from every mass (within 60 degrees of the outward radial) and
// the error left after the first-order tail (estimated as tail * 4M/r, the size of the
// second-order remainder) below tolerance.
bool hasEscaped(const Spacetime& st, const dvec3& x, const dvec3& d, double tolerance) {
  double residual = 0;
  for (const MassTerm& m : st.masses()) {
    const dvec3 rel = x - m.center;
    const double r = glm::length(rel);
    if (glm::dot(rel, d) < 0.5 * r) return false;  // outward, well past periapsis
    if (r < 10.0 * std::abs(m.mass) || r < 2.0 * m.bodyRadius) return false;
    dvec3 toward;
    const double tail = std::abs(tailOf(m, st.isNewtonian(), x, d, toward));
    residual += tail * 4.0 * std::abs(m.mass) / r;
  }
  return residual < tolerance;
}

// An intersector call timed into (seconds, count) (TraceOptions::timeQueries), kept out
// of line so that the untimed path stays as small as before.
template <class F>
[[gnu::noinline]] bool timedCall(const F& call, double& seconds, int& count) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool r = call();
  seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++count;
  return r;
}

// Counts a step that starts at x inside one of the spheres (TraceOptions::regions).
[[gnu::noinline]] void countRegionStep(const std::vector<dvec4>& regions, const dvec3& x, TraceResult& res) {
  for (const dvec4& region : regions) {
    const dvec3 rel = x - dvec3(region);
    if (glm::dot(rel, rel) < region.w * region.w) {
      ++res.stepsInRegions;
      return;
    }
  }
}

template <class ST>
TraceResult traceImpl(const ST& st, const GeodesicState& start, const TraceOptions& opt) {
  const IntegratorSettings& is = opt.integrator;
  const SegmentIntersector* isect = opt.intersector;
  TraceResult res;
  GeodesicState y = start;
  GeodesicState f = evalRhs(st, y);
  res.constraintMax = st.relativeConstraint(y);
  if (opt.recordPath) res.path.push_back(y);

  // Intersector calls, timed when profiling: every query, and one bounds test in
  // kBoundsTestSample (they are many and cost about what a clock read does).
  const bool timeQueries = opt.timeQueries;
  const std::vector<dvec4>* const regions = opt.regions;
  auto timed = [&](const auto& call) {
    return timeQueries ? timedCall(call, res.querySeconds, res.timedQueries) : call();
  };
  auto timedBounds = [&](const auto& call) {
    if (!timeQueries) return call();
    if (res.boundsTests++ % kBoundsTestSample != 0) return call();
    return timedCall(call, res.boundsSeconds, res.timedBoundsTests);
  };

  auto finishStraight = [&](const dvec3& x, const dvec3& d) {
    // Past every influence region: one long straight query, then the asymptotic direction.
    res.direction = d;
    const double remaining = opt.maxPathLength - res.pathLength;
    if (isect) {
      SegmentHit hit;
      ++res.segmentQueries;
      if (timed([&] { return isect->intersectRay(x, d, remaining, hit); })) {
        res.fate = Fate::Hit;
        res.hasHit = true;
        res.hit = hit;
        return;
      }
    }
    res.fate = Fate::Escaped;
    res.reachedMaxPath = std::isfinite(remaining);
    res.escapeDirection = applyTail(st, x, d);
  };

  const bool adaptive = is.method == IntegratorKind::Dopri5;
  // dopri5's step memory is the step's coordinate path length relative to the local
  // length scale (Spacetime::stepScale), not the affine step: a time transformation
  // ds = scale dlambda (Sundman's; Hairer, Lubich & Wanner, "Geometric Numerical
  // Integration", 2006, sec. VIII.2) under which the error of a step of given relative
  // length changes slowly along the ray. The affine proposal carried over would not
  // follow the scale: rays falling inward failed the next step's (smaller) tolerance
  // about every other step, outgoing rays grew their steps late.
  double relativeStep = 0;
  double h = 0;           // affine step
  double logErrPrev = std::log(1e-4);  // PI controller memory
  bool lastRejected = false;
  DenseStep dense;

  for (;;) {
    const dvec3 x0 = spatial(y.x);
    const dvec3 v0 = spatial(f.x);
    const double speed = glm::length(v0);
    if (!(speed > 0) || !std::isfinite(speed)) {
      res.fate = Fate::NumericalFailure;
      res.reason = "non-finite or zero velocity";
      break;
    }
    const dvec3 d0 = v0 / speed;
    if (st.masses().empty() || hasEscaped(st, x0, d0, is.escapeTolerance)) {
      res.state = y;
      finishStraight(x0, d0);
      break;
    }
    if (res.steps >= is.maxSteps) {
      res.fate = Fate::BudgetExhausted;
      res.reason = "step budget exhausted";
      res.state = y;
      res.direction = d0;
      break;
    }

    const double rNear = std::max(st.stepScale(x0), 1e-12);
    // Fixed steps: h = step * r (distance to the nearest mass, Spacetime::stepScale) in
    // coordinate path length; dopri5 starts with that and then follows its controller.
    h = (adaptive && relativeStep > 0 ? relativeStep : is.step) * rNear / speed;

    // Attempt a step (retrying on dopri5 rejection).
    GeodesicState y1, f1;
    double hamiltonian1 = 0;  // H(y1), from the evaluation of f1
    bool accepted = false;
    double relativeNext = relativeStep, logErrNext = logErrPrev;
    for (int attempt = 0; attempt < 60; ++attempt) {
      if (!(h * speed > 1e-13 * std::max(rNear, 1.0))) break;  // step underflow
      bool ok = true;
      if (is.method == IntegratorKind::Dopri5) {
        const Dopri5Result r = dopri5Step(st, y, f, h);
        // Error norm: positions relative to the local length scale, momenta to |p|.
        const double sx = is.tolerance * rNear;
        const double sp = is.tolerance * std::max(std::abs(y.p.x), glm::length(spatial(y.p)));
        double e2 = 0;
        for (int i = 1; i < 4; ++i) {
          e2 += (r.err.x[i] / sx) * (r.err.x[i] / sx);
          e2 += (r.err.p[i] / sp) * (r.err.p[i] / sp);
        }
        double err = std::sqrt(e2 / 6.0);
        if (!std::isfinite(err)) err = 1e10;
        if (err > 1.0) {
          h *= std::max(0.2, 0.9 / std::sqrt(std::sqrt(std::sqrt(err))));  // ~ err^(-1/8), cautious
          lastRejected = true;
          ++res.rejectedSteps;
          continue;
        }
        y1 = r.y5;
        f1 = r.k7;
        hamiltonian1 = r.h5;
        if (isect) dense.setDopri5(y, r, h);
        // PI step control (Gustafsson; Hairer & Wanner II.4), beta = 0.04:
        // fac = 0.9 err^-alpha errPrev^beta, with one log and one exp.
        constexpr double beta = 0.04, alpha = 0.2 - 0.75 * beta;
        const double logErr = std::log(std::max(err, 1e-10));
        double fac = 0.9 * std::exp(-alpha * logErr + beta * logErrPrev);
        fac = std::clamp(fac, 0.2, lastRejected ? 1.0 : 10.0);
        // Next step proposal, relative to the scale; never longer than the distance to
        // the nearest mass.
        relativeNext = std::min(h * fac * speed / rNear, 1.0);
        logErrNext = logErr;
        ok = true;
      } else {
        if (is.method == IntegratorKind::Euler) y1 = eulerStep(st, y, f, h);
        else if (is.method == IntegratorKind::Rk4) y1 = rk4Step(st, y, f, h);
        else ok = gl4Step(st, y, f, h, y1);
        if (!ok) {
          res.fate = Fate::NumericalFailure;
          res.reason = "implicit Gauss-Legendre stages did not converge";
          break;
        }
        f1 = evalRhs(st, y1, hamiltonian1);
        if (isect) dense.setHermite(y, f, y1, f1, h);
      }
      accepted = true;
      if (adaptive) {
        relativeStep = relativeNext;
        logErrPrev = logErrNext;
        lastRejected = false;
      }
      break;
    }
    if (res.fate == Fate::NumericalFailure && !res.reason.empty()) break;
    if (!accepted) {
      res.fate = Fate::NumericalFailure;
      res.reason = "step size underflow";
      res.state = y;
      break;
    }
    ++res.steps;
    if (regions) countRegionStep(*regions, x0, res);
    if (!isFinite(y1.x) || !isFinite(y1.p) || !isFinite(f1.x)) {
      res.fate = Fate::NumericalFailure;
      res.reason = "non-finite state";
      res.state = y;
      break;
    }

    const dvec3 x1 = spatial(y1.x);
    const double chord = glm::length(x1 - x0);
    // Geometry. Near geometry the step's curve (its dense output) is cut into pieces
    // whose chords stay within segmentTolerance of it: a piece whose midpoint sagitta
    // |y(mid) - (y(a) + y(b))/2| exceeds the tolerance while geometry lies within that
    // sagitta of its chord is halved (a quarter of the sagitta each), in order along the
    // curve, so the first chord hit is the first hit. Each chord is one query, skipped
    // when no geometry is near it (a bounds test far cheaper than the query). Cutting the
    // dense output costs a few multiply-adds a piece where shortening the step to the
    // tolerance costs whole integration steps.
    if (isect) {
      struct Piece {
        double ta, tb;
        dvec3 pa, pb;
        int depth;
      };
      constexpr int kMaxDepth = 24;  // sagitta / 4^24: far below any tolerance
      Piece pending[kMaxDepth + 2];
      int top = 0;
      pending[top++] = {0.0, 1.0, x0, x1, 0};
      double along = 0;  // path length to the current piece along the earlier chords
      bool found = false;
      while (top > 0 && !found) {
        const Piece c = pending[--top];
        if (opt.segmentTolerance > 0 && c.depth < kMaxDepth) {
          const double tm = 0.5 * (c.ta + c.tb);
          const dvec3 pm = dense.position(tm);
          const double sag = glm::length(pm - 0.5 * (c.pa + c.pb));
          if (sag > opt.segmentTolerance && timedBounds([&] { return isect->nearGeometry(c.pa, c.pb, sag); })) {
            pending[top++] = {tm, c.tb, pm, c.pb, c.depth + 1};
            pending[top++] = {c.ta, tm, c.pa, pm, c.depth + 1};
            continue;
          }
        }
        const double pieceChord = glm::length(c.pb - c.pa);
        SegmentHit hit;
        if (timedBounds([&] { return isect->nearGeometry(c.pa, c.pb, 0.0); })) {
          ++res.segmentQueries;
          if (timed([&] { return isect->intersectSegment(c.pa, c.pb, hit); }) &&
              res.pathLength + along + hit.t <= opt.maxPathLength) {
            found = true;
            double ta = c.ta, tb = c.tb;
            if (opt.refineHits) {
              // Bisect on the curve: keep the half whose chord still hits, until the
              // chord's sagitta is negligible against the tolerance.
              for (int k = 0; k < 40; ++k) {
                const dvec3 pa = dense.position(ta), pb = dense.position(tb);
                const double tm = 0.5 * (ta + tb);
                const dvec3 pm = dense.position(tm);
                const double sag = glm::length(pm - 0.5 * (pa + pb));
                if (sag < 1e-3 * opt.segmentTolerance || glm::length(pb - pa) < 1e-12 * rNear) break;
                SegmentHit h2;
                ++res.segmentQueries;
                if (timed([&] { return isect->intersectSegment(pa, pm, h2); })) {
                  tb = tm;
                  hit = h2;
                  continue;
                }
                ++res.segmentQueries;
                if (timed([&] { return isect->intersectSegment(pm, pb, h2); })) {
                  ta = tm;
                  hit = h2;
                  continue;
                }
                break;  // the curve slips between the two half-chords: keep the last hit
              }
            }
            const dvec3 pa = dense.position(ta), pb = dense.position(tb);
            res.fate = Fate::Hit;
            res.hasHit = true;
            res.hit = hit;
            const double frac = std::clamp(hit.t / std::max(glm::length(pb - pa), 1e-300), 0.0, 1.0);
            res.state = dense.state(ta + frac * (tb - ta));
            res.direction = glm::normalize(pb - pa);
            if (opt.recordPath) res.path.push_back(res.state);
          }
        }
        along += pieceChord;
      }
      if (found) break;
    }
    // A gravitating body without geometry to hit (bendray trace on a bare spacetime).
    bool insideBody = false;
    for (const MassTerm& m : st.masses())
      if (m.bodyRadius > 0 && glm::length(x1 - m.center) < m.bodyRadius) {
        res.fate = Fate::Hit;
        res.hasHit = true;
        res.hit.object = m.object;
        res.hit.point = x1;
        res.hit.normal = glm::normalize(x1 - m.center);
        insideBody = true;
      }
    y = y1;
    f = f1;
    res.pathLength += chord;
    if (opt.recordPath) res.path.push_back(y);
    if (res.pathLength >= opt.maxPathLength && !insideBody) {
      res.fate = Fate::Escaped;
      res.reachedMaxPath = true;
      res.state = y;
      res.direction = glm::normalize(spatial(f.x));
      res.escapeDirection = res.direction;
      break;
    }
    // One Hamiltonian a step (from the evaluation of f at the step's end) serves both
    // measures (DESIGN.md's |H|/p_t^2, reported, and the scale-free one that decides
    // numerical failure).
    const double hAbs = std::abs(hamiltonian1);
    double c = hAbs;
    if (st.hasMetric()) {
      const dvec3 pSp = spatial(y.p);
      res.constraintMax = std::max(res.constraintMax, hAbs / (y.p.x * y.p.x));
      c = hAbs / std::max(y.p.x * y.p.x, glm::dot(pSp, pSp));
    } else {
      res.constraintMax = std::max(res.constraintMax, hAbs);
    }
    if (insideBody) {
      res.state = y;
      res.direction = glm::normalize(spatial(f.x));
      break;
    }
    if (!(c <= opt.constraintLimit)) {
      res.fate = Fate::NumericalFailure;
      res.reason = "constraint |H| / max(p_t^2, |p|^2) exceeded its limit";
      res.state = y;
      break;
    }
    const int captured = st.capturedBy(x1, x0);
    if (captured >= 0) {
      res.fate = Fate::Captured;
      res.capturedBy = captured;
      res.state = y;
      res.direction = glm::normalize(spatial(f.x));
      break;
    }
  }
  return res;
}

}  // namespace

QueryTimerCost calibrateQueryTimer(int calls) {
  QueryTimerCost best{kInfinity, kInfinity};
  volatile int sink = 0;
  const auto empty = [&] { return sink == 1; };
  for (int batch = 0; batch < 5; ++batch) {
    double seconds = 0;
    int count = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < calls; ++k) timedCall(empty, seconds, count);
    const double outer = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best.perCall = std::min(best.perCall, outer / calls);
    best.insideInterval = std::min(best.insideInterval, seconds / calls);
  }
  return best;
}

TraceResult traceGeodesic(const Spacetime& st, const GeodesicState& start, const TraceOptions& opt) {
  if (!isFinite(start.x) || !isFinite(start.p)) {
    TraceResult r;
    r.fate = Fate::NumericalFailure;
    r.reason = "non-finite initial state";
    return r;
  }
  return visitSpacetime(st, [&](const auto& concrete) { return traceImpl(concrete, start, opt); });
}

}  // namespace bendray
