#include "geodesic/tracer.h"

#include "geodesic/dopri5_lanes.h"
#include "geodesic/integrators.h"
#include "geodesic/tracer_lanes.h"

#include <shared/step_control.h>
#include <shared/straight_tail.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <optional>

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

// Escape test (tracer.h).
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

namespace {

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
[[gnu::noinline]] void countRegionStep(const std::vector<dvec4>& regions, const dvec3& x,
                                       TraceResult& res) {
  for (const dvec4& region : regions) {
    const dvec3 rel = x - dvec3(region);
    if (glm::dot(rel, rel) < region.w * region.w) {
      ++res.stepsInRegions;
      return;
    }
  }
}

// One ray's integration as a machine that stops where a step needs its stages: begin()
// runs the checks before a step, and the ray then waits for a step attempt, which
// tookDopri5 (the stages computed by the caller, so that traceGeodesics can compute
// several rays' at once) or takeFixedStep (the fixed-step methods) consumes; each
// returns false once the ray has its fate. Driven one ray at a time (traceImpl) or in
// lockstep lanes (traceLanes), the same calls in the same order give the same ray.
template <class ST>
class GeodesicWalk {
 public:
  GeodesicWalk(const ST& st, const GeodesicState& start, const TraceOptions& opt)
      : st_(st), opt_(opt), is_(opt.integrator), isect_(opt.intersector), y_(start) {
    f_ = evalRhs(st_, y_);
    res_.constraintMax = st_.relativeConstraint(y_);
    if (opt_.recordPath) res_.path.push_back(y_);
  }

  const GeodesicState& state() const { return y_; }
  const GeodesicState& rate() const { return f_; }  // f(state())
  double step() const { return h_; }                // the affine step to attempt
  TraceResult& result() { return res_; }

  // Before a step: escape, step budget; the step to attempt. False: the ray has its fate.
  // end: the speed, direction, escape test and length scale at state(), computed by the
  // lockstep tracer (kerrSchildStepEndLanes), or null to compute them here.
  bool begin(const StepEnd* end = nullptr) {
    x0_ = end ? end->position : spatial(y_.x);
    speed_ = end ? end->speed : glm::length(spatial(f_.x));
    if (!(speed_ > 0) || !std::isfinite(speed_)) {
      res_.fate = Fate::NumericalFailure;
      res_.reason = "non-finite or zero velocity";
      return false;
    }
    const dvec3 d0 = end ? end->direction : spatial(f_.x) / speed_;
    if (st_.masses().empty() ||
        (end ? end->escaped : hasEscaped(st_, x0_, d0, is_.escapeTolerance))) {
      res_.state = y_;
      finishStraight(x0_, d0);
      return false;
    }
    if (res_.steps >= is_.maxSteps) {
      res_.fate = Fate::BudgetExhausted;
      res_.reason = "step budget exhausted";
      res_.state = y_;
      res_.direction = d0;
      return false;
    }
    rNear_ = end ? end->lengthScale : std::max(st_.stepScale(x0_), 1e-12);
    // Fixed steps: h = step * r (distance to the nearest mass, Spacetime::stepScale) in
    // coordinate path length; dopri5 starts with that and then follows its controller.
    h_ = (adaptive() && relativeStep_ > 0 ? relativeStep_ : is_.step) * rNear_ / speed_;
    attempt_ = 0;
    return attemptAllowed();
  }

  // The length scale of the step to attempt (the error norm's, dopri5ErrorNorm).
  double lengthScale() const { return rNear_; }

  // dopri5's attempt of step() from state(), with its error norm (dopri5ErrorNorm of
  // r.err at lengthScale()): rejected (a shorter step to attempt) or accepted (and the
  // next step begun). False: the ray has its fate.
  bool tookDopri5(const Dopri5Result& r) {
    const double err = dopri5ErrorNorm(r.err, y_, is_.tolerance, rNear_);
    if (rejected(err)) return attemptAllowed();
    if (isect_) dense_.setDopri5(y_, r, h_);
    control(err);
    return accepted(r.y5, r.k7, r.h5);
  }
  // The same for lane k of the lockstep tracer's step r, with its error norm, dense output
  // and step end (kerrSchildStepEndLanes): the same decisions from the same numbers.
  // logErr and expOfExponent: logErrorNorm(err) and std::exp(controlExponent(logErr)) where
  // the step is accepted (err <= 1).
  bool tookDopri5(const Dopri5Lanes& r, int k, double err, double logErr, double expOfExponent,
                  const Dopri5DenseLanes& dense, const StepEnd& end) {
    if (rejected(err)) return attemptAllowed();
    if (isect_) {
      denseLanes_ = &dense;  // copied into dense_ only if the step's geometry needs the curve
      denseLane_ = k;
    }
    control(logErr, expOfExponent);
    return accepted(r.y5.lane(k), r.k7.lane(k), r.h5.v[k], &end);
  }

  // A fixed-step method's step (euler, rk4, gl4). False: the ray has its fate.
  bool takeFixedStep() {
    GeodesicState y1, f1;
    double hamiltonian1 = 0;  // H(y1), from the evaluation of f1
    bool ok = true;
    if (is_.method == IntegratorKind::Euler) y1 = eulerStep(st_, y_, f_, h_);
    else if (is_.method == IntegratorKind::Rk4) y1 = rk4Step(st_, y_, f_, h_);
    else ok = gl4Step(st_, y_, f_, h_, y1);
    if (!ok) {
      res_.fate = Fate::NumericalFailure;
      res_.reason = "implicit Gauss-Legendre stages did not converge";
      return false;
    }
    f1 = evalRhs(st_, y1, hamiltonian1);
    if (isect_) dense_.setHermite(y_, f_, y1, f1, h_);
    return accepted(y1, f1, hamiltonian1);
  }

 private:
  bool adaptive() const { return is_.method == IntegratorKind::Dopri5; }

  // dopri5's error norm err rejects the step: a shorter step to attempt.
  bool rejected(double err) {
    if (!(err > 1.0)) return false;
    h_ *= shared::rejectedStepFactor(err);  // ~ err^(-1/8), cautious (shared/step_control.h)
    lastRejected_ = true;
    ++res_.rejectedSteps;
    ++attempt_;
    return true;
  }

  // The step is accepted with error norm err: the next step's proposal.
  void control(double err) {
    const double logErr = logErrorNorm(err);
    control(logErr, std::exp(controlExponent(logErr)));
  }
  // The same from logErrorNorm(err) and std::exp(controlExponent(logErr)).
  void control(double logErr, double expOfExponent) {
    const double fac = shared::acceptedStepFactor(expOfExponent, lastRejected_);
    // Next step proposal, relative to the scale; never longer than the distance to the
    // nearest mass.
    relativeStep_ = shared::nextRelativeStep(h_, fac, speed_, rNear_);
    logErrPrev_ = logErr;
    lastRejected_ = false;
  }

  // PI step control (Gustafsson; Hairer & Wanner II.4), beta = 0.04:
  // fac = 0.9 err^-alpha errPrev^beta, with one log and one exp (shared/step_control.h).

 public:
  // The controller's log err and the exponent of fac = 0.9 exp(-alpha log err + beta log
  // errPrev) for an accepted step's error norm err (public so that the lockstep tracer
  // can run every lane's log and exp back to back).
  static double logErrorNorm(double err) { return std::log(shared::controlErrorNorm(err)); }
  double controlExponent(double logErr) const {
    return shared::controlExponent(logErr, logErrPrev_);
  }

 private:
  // The step's curve (its dense output), copied from the lanes' where they computed it.
  const DenseStep& curve() {
    if (denseLanes_) {
      const Dopri5DenseLanes& d = *denseLanes_;
      const int k = denseLane_;
      dense_.setDopri5(y_, d.c2.lane(k), d.c3.lane(k), d.c4.lane(k), d.c5.lane(k));
      denseLanes_ = nullptr;
    }
    return dense_;
  }

  // Intersector calls, timed when profiling: every query, and one bounds test in
  // kBoundsTestSample (they are many and cost about what a clock read does).
  template <class F>
  bool timed(const F& call) {
    return opt_.timeQueries ? timedCall(call, res_.querySeconds, res_.timedQueries) : call();
  }
  template <class F>
  bool timedBounds(const F& call) {
    if (!opt_.timeQueries) return call();
    if (res_.boundsTests++ % kBoundsTestSample != 0) return call();
    return timedCall(call, res_.boundsSeconds, res_.timedBoundsTests);
  }

  // Another attempt of the step is allowed (at most 60, none below underflow).
  bool attemptAllowed() {
    if (attempt_ < 60 && h_ * speed_ > 1e-13 * std::max(rNear_, 1.0)) return true;
    res_.fate = Fate::NumericalFailure;
    res_.reason = "step size underflow";
    res_.state = y_;
    return false;
  }

  void finishStraight(const dvec3& x, const dvec3& d) {
    // Past every influence region: one long straight query, then the asymptotic direction.
    res_.direction = d;
    const double remaining = opt_.maxPathLength - res_.pathLength;
    if (isect_) {
      SegmentHit hit;
      ++res_.segmentQueries;
      if (timed([&] { return isect_->intersectRay(x, d, remaining, hit); })) {
        res_.fate = Fate::Hit;
        res_.hasHit = true;
        res_.hit = hit;
        res_.state.x = dvec4(res_.state.x.x, hit.point);  // the state at the hit: p is constant
        return;
      }
    }
    res_.fate = Fate::Escaped;
    res_.reachedMaxPath = std::isfinite(remaining);
    res_.escapeDirection = applyTail(st_, x, d);
  }

  // The step from state() to y1 (f1 = f(y1), hamiltonian1 = H(y1)) is accepted:
  // geometry along it, bodies, the constraint, capture; then the next step begun. end:
  // the step's tests computed by the lockstep tracer, or null to compute them here.
  bool accepted(const GeodesicState& y1, const GeodesicState& f1, double hamiltonian1,
                const StepEnd* end = nullptr) {
    ++res_.steps;
    if (opt_.regions) countRegionStep(*opt_.regions, x0_, res_);
    if (end ? !end->finite : !isFinite(y1.x) || !isFinite(y1.p) || !isFinite(f1.x)) {
      res_.fate = Fate::NumericalFailure;
      res_.reason = "non-finite state";
      res_.state = y_;
      return false;
    }
    const dvec3 x1 = end ? end->position : spatial(y1.x);
    const double chord = end ? end->chord : glm::length(x1 - x0_);
    const bool hit = isect_ && intersectStep(x1, chord, end);
    denseLanes_ = nullptr;
    if (hit) return false;
    // A gravitating body without geometry to hit (bendray trace on a bare spacetime).
    bool insideBody = false;
    for (const MassTerm& m : st_.masses())
      if (m.bodyRadius > 0 && glm::length(x1 - m.center) < m.bodyRadius) {
        res_.fate = Fate::Hit;
        res_.hasHit = true;
        res_.hit.object = m.object;
        res_.hit.point = x1;
        res_.hit.normal = glm::normalize(x1 - m.center);
        insideBody = true;
      }
    y_ = y1;
    f_ = f1;
    res_.pathLength += chord;
    if (opt_.recordPath) res_.path.push_back(y_);
    if (res_.pathLength >= opt_.maxPathLength && !insideBody) {
      res_.fate = Fate::Escaped;
      res_.reachedMaxPath = true;
      res_.state = y_;
      res_.direction = glm::normalize(spatial(f_.x));
      res_.escapeDirection = res_.direction;
      return false;
    }
    // One Hamiltonian a step (from the evaluation of f at the step's end) serves both
    // measures (|H|/p_t^2, reported, and the scale-free one that decides numerical
    // failure; docs/conventions.md "Geodesics").
    const double hAbs = std::abs(hamiltonian1);
    double c = hAbs;
    if (st_.hasMetric()) {
      const dvec3 pSp = spatial(y_.p);
      res_.constraintMax =
          std::max(res_.constraintMax, end ? end->relativeConstraint : hAbs / (y_.p.x * y_.p.x));
      c = end ? end->scaledConstraint : hAbs / std::max(y_.p.x * y_.p.x, glm::dot(pSp, pSp));
    } else {
      res_.constraintMax = std::max(res_.constraintMax, hAbs);
    }
    if (insideBody) {
      res_.state = y_;
      res_.direction = glm::normalize(spatial(f_.x));
      return false;
    }
    if (!(c <= opt_.constraintLimit)) {
      res_.fate = Fate::NumericalFailure;
      res_.reason = "constraint |H| / max(p_t^2, |p|^2) exceeded its limit";
      res_.state = y_;
      return false;
    }
    const int captured = end ? (end->captured ? 0 : -1) : st_.capturedBy(x1, x0_);
    if (captured >= 0) {
      res_.fate = Fate::Captured;
      res_.capturedBy = captured;
      res_.state = y_;
      res_.direction = glm::normalize(spatial(f_.x));
      return false;
    }
    return begin(end);
  }

  // Geometry along the accepted step x0_ -> x1 (its curve in dense_). Near geometry the
  // step's curve (its dense output) is cut into pieces whose chords stay within
  // segmentTolerance of it: a piece whose chord departure bound (the most the curve can
  // stray from the chord anywhere on the piece, (tb - ta)^2 / 8 max |x''|;
  // kernels/shared/chord_bound.h) exceeds the tolerance while geometry lies within that
  // bound of its chord is halved (at most a quarter of the bound each), in order along
  // the curve, so the first chord hit is the first hit. The deviation at the piece's
  // midpoint alone would pass a curve with an inflection (between two masses) that
  // leaves its chord on both sides. Each chord is one query, skipped when no geometry is
  // near it (a bounds test far cheaper than the query). Cutting the dense output costs a
  // few multiply-adds a piece where shortening the step to the tolerance costs whole
  // integration steps. chord: |x1 - x0_|; end: the whole step's midpoint and bound where
  // the lockstep tracer computed them (else null). True: a hit (the ray's fate).
  bool intersectStep(const dvec3& x1, double chord, const StepEnd* end) {
    struct Piece {
      double ta, tb;
      dvec3 pa, pb;
      int depth;
    };
    constexpr int kMaxDepth = 24;  // bound / 4^24: far below any tolerance
    Piece pending[kMaxDepth + 2];
    int top = 0;
    double along = 0;  // path length to the current piece along the earlier chords
    // The whole step first (held in registers: a copy through the stack costs a stalled
    // load on most steps, those that need one chord), then the pieces pending.
    for (Piece c{0.0, 1.0, x0_, x1, 0};; c = pending[--top]) {
      if (opt_.segmentTolerance > 0 && c.depth < kMaxDepth) {
        const bool whole = c.depth == 0 && end;
        const double bound =
            whole ? end->chordBound : curve().chordDepartureBound(c.ta, c.tb, c.pb - c.pa);
        if (bound > opt_.segmentTolerance &&
            timedBounds([&] { return isect_->nearGeometry(c.pa, c.pb, bound); })) {
          const double tm = 0.5 * (c.ta + c.tb);
          const dvec3 pm = whole ? end->midpoint : curve().position(tm);
          pending[top++] = {tm, c.tb, pm, c.pb, c.depth + 1};
          pending[top++] = {c.ta, tm, c.pa, pm, c.depth + 1};
          continue;
        }
      }
      const double pieceChord = c.depth == 0 ? chord : glm::length(c.pb - c.pa);
      SegmentHit hit;
      if (timedBounds([&] { return isect_->nearGeometry(c.pa, c.pb, 0.0); })) {
        ++res_.segmentQueries;
        if (timed([&] { return isect_->intersectSegment(c.pa, c.pb, hit); }) &&
            res_.pathLength + along + hit.t <= opt_.maxPathLength) {
          double ta = c.ta, tb = c.tb;
          if (opt_.refineHits) {
            // Bisect on the curve: keep the half whose chord still hits, until the
            // chord's sagitta is negligible against the tolerance.
            for (int k = 0; k < 40; ++k) {
              const dvec3 pa = curve().position(ta), pb = curve().position(tb);
              const double tm = 0.5 * (ta + tb);
              const dvec3 pm = curve().position(tm);
              const double sag = glm::length(pm - 0.5 * (pa + pb));
              if (sag < 1e-3 * opt_.segmentTolerance || glm::length(pb - pa) < 1e-12 * rNear_)
                break;
              SegmentHit h2;
              ++res_.segmentQueries;
              if (timed([&] { return isect_->intersectSegment(pa, pm, h2); })) {
                tb = tm;
                hit = h2;
                continue;
              }
              ++res_.segmentQueries;
              if (timed([&] { return isect_->intersectSegment(pm, pb, h2); })) {
                ta = tm;
                hit = h2;
                continue;
              }
              break;  // the curve slips between the two half-chords: keep the last hit
            }
          }
          const dvec3 pa = curve().position(ta), pb = curve().position(tb);
          res_.fate = Fate::Hit;
          res_.hasHit = true;
          res_.hit = hit;
          const double frac = std::clamp(hit.t / std::max(glm::length(pb - pa), 1e-300), 0.0, 1.0);
          res_.state = curve().state(ta + frac * (tb - ta));
          res_.direction = glm::normalize(pb - pa);
          if (opt_.recordPath) res_.path.push_back(res_.state);
          return true;
        }
      }
      along += pieceChord;
      if (top == 0) return false;
    }
  }

  const ST& st_;
  const TraceOptions& opt_;
  const IntegratorSettings& is_;
  const SegmentIntersector* isect_;
  TraceResult res_;
  GeodesicState y_, f_;
  // dopri5's step memory is the step's coordinate path length relative to the local
  // length scale (Spacetime::stepScale), not the affine step: a time transformation
  // ds = scale dlambda (Sundman's; Hairer, Lubich & Wanner, "Geometric Numerical
  // Integration", 2006, sec. VIII.2) under which the error of a step of given relative
  // length changes slowly along the ray. The affine proposal carried over would not
  // follow the scale: rays falling inward failed the next step's (smaller) tolerance
  // about every other step, outgoing rays grew their steps late.
  double relativeStep_ = 0;
  double logErrPrev_ = std::log(shared::kControlFirstErrorNorm);  // PI controller memory
  bool lastRejected_ = false;
  // The step being attempted: its start, speed |dx/dlambda|, length scale, affine step
  // and attempt count.
  dvec3 x0_{0.0};
  double speed_ = 0, rNear_ = 0, h_ = 0;
  int attempt_ = 0;
  DenseStep dense_;
  // Lockstep lanes: the dense output of the step being accepted, lane denseLane_ of
  // *denseLanes_, until curve() copies it into dense_.
  const Dopri5DenseLanes* denseLanes_ = nullptr;
  int denseLane_ = 0;
};

bool finiteStart(const GeodesicState& start) { return isFinite(start.x) && isFinite(start.p); }

// The result of a ray that cannot start (traceGeodesic and the lockstep lanes alike).
TraceResult nonFiniteStart() {
  TraceResult r;
  r.fate = Fate::NumericalFailure;
  r.reason = "non-finite initial state";
  return r;
}

template <class ST>
TraceResult traceImpl(const ST& st, const GeodesicState& start, const TraceOptions& opt) {
  GeodesicWalk<ST> walk(st, start, opt);
  const bool adaptive = opt.integrator.method == IntegratorKind::Dopri5;
  bool live = walk.begin();
  while (live)
    live = adaptive ? walk.tookDopri5(dopri5Step(st, walk.state(), walk.rate(), walk.step()))
                    : walk.takeFixedStep();
  return std::move(walk.result());
}

// kKerrLanes rays in lockstep: each lane a GeodesicWalk of its own (state, step,
// controller memory, fate), the dopri5 stages of all lanes waiting for an attempt
// computed together (kerrSchildDopri5Lanes, geodesic/dopri5_lanes.h), then their error
// norms, dense output and step-end tests (kerrSchildStepEndLanes, geodesic/tracer_lanes.h);
// accept or reject, geometry and the controller's log and exp lane by lane. The lanes'
// states stay in the block between steps (an accepted step's end is its lane's next
// start). A lane whose ray has its fate takes the next ray, so lanes stay busy until the
// rays run out; lanes left idle at the end compute on a stale state, which nobody reads.
void traceLanes(const KerrSchildSpacetime& st, const GeodesicState* starts, int count,
                const TraceOptions& opt, TraceResult* results) {
  constexpr int W = kKerrLanes;
  std::optional<GeodesicWalk<KerrSchildSpacetime>> lane[W];
  int rayOf[W] = {};
  int next = 0;
  GeodesicLanes y, f;
  LaneScalars h, lengthScale, errorNorm;
  // Gives lane l the next ray that needs a step, finishing rays that need none, and puts
  // its state in the block.
  const auto refill = [&](int l) {
    lane[l].reset();
    while (next < count) {
      const int k = next++;
      if (!finiteStart(starts[k])) {
        results[k] = nonFiniteStart();
        continue;
      }
      lane[l].emplace(st, starts[k], opt);
      rayOf[l] = k;
      if (lane[l]->begin()) {
        y.setLane(l, lane[l]->state());
        f.setLane(l, lane[l]->rate());
        h.v[l] = lane[l]->step();
        lengthScale.v[l] = lane[l]->lengthScale();
        return;
      }
      results[k] = std::move(lane[l]->result());
      lane[l].reset();
    }
  };
  for (int l = 0; l < W; ++l) refill(l);
  // Lanes that never had a ray compute on a copy of lane 0 (which has one unless none has).
  for (int l = 1; l < W; ++l)
    if (!lane[l]) {
      for (int c = 0; c < 8; ++c) {
        y.v[c][l] = y.v[c][0];
        f.v[c][l] = f.v[c][0];
      }
      h.v[l] = h.v[0];
      lengthScale.v[l] = lengthScale.v[0];
    }
  Dopri5Lanes r;
  Dopri5DenseLanes dense;
  StepEndLanes ends;
  for (bool any = lane[0].has_value(); any;) {
    kerrSchildDopri5Lanes(st, y, f, h, r);
    dopri5LaneErrorNorms(r.err, y, opt.integrator.tolerance, lengthScale, errorNorm);
    kerrSchildStepEndLanes(st, y, h, r, opt.integrator.escapeTolerance, dense, ends);
    // Lanes whose step was accepted and whose ray goes on start from the step's end.
    std::int64_t moved[W] = {};
    // The controller's log and exp of every accepted lane back to back, so that the calls
    // overlap.
    double logErr[W] = {}, expOfExponent[W] = {};
    for (int l = 0; l < W; ++l)
      if (lane[l] && !(errorNorm.v[l] > 1.0)) logErr[l] = lane[l]->logErrorNorm(errorNorm.v[l]);
    for (int l = 0; l < W; ++l)
      if (lane[l] && !(errorNorm.v[l] > 1.0))
        expOfExponent[l] = std::exp(lane[l]->controlExponent(logErr[l]));
    any = false;
    for (int l = 0; l < W; ++l) {
      if (!lane[l]) continue;
      if (lane[l]->tookDopri5(r, l, errorNorm.v[l], logErr[l], expOfExponent[l], dense,
                              ends.lane(l))) {
        moved[l] = !(errorNorm.v[l] > 1.0);
        h.v[l] = lane[l]->step();
        lengthScale.v[l] = lane[l]->lengthScale();
        any = true;
        continue;
      }
      results[rayOf[l]] = std::move(lane[l]->result());
      refill(l);
      any = any || lane[l].has_value();
    }
    for (int c = 0; c < 8; ++c)
      for (int l = 0; l < W; ++l) {
        y.v[c][l] = moved[l] != 0 ? r.y5.v[c][l] : y.v[c][l];
        f.v[c][l] = moved[l] != 0 ? r.k7.v[c][l] : f.v[c][l];
      }
  }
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
    const double outer =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best.perCall = std::min(best.perCall, outer / calls);
    best.insideInterval = std::min(best.insideInterval, seconds / calls);
  }
  return best;
}

TraceResult traceGeodesic(const Spacetime& st, const GeodesicState& start,
                          const TraceOptions& opt) {
  if (!finiteStart(start)) return nonFiniteStart();
  return visitSpacetime(st, [&](const auto& concrete) { return traceImpl(concrete, start, opt); });
}

void traceGeodesics(const Spacetime& st, const GeodesicState* starts, int count,
                    const TraceOptions& opt, TraceResult* results) {
  if (opt.integrator.method == IntegratorKind::Dopri5 && kerrLanesSupported(st)) {
    traceLanes(static_cast<const KerrSchildSpacetime&>(st), starts, count, opt, results);
    return;
  }
  for (int k = 0; k < count; ++k) results[k] = traceGeodesic(st, starts[k], opt);
}

}  // namespace bendray
