// The bound on a step's departure from its chords (kernels/shared/chord_bound.h) against
// the curve sampled densely: on a step with an inflection between two masses, where the
// deviation at the midpoint is near zero, on strongly and weakly bent steps and their
// pieces, for dopri5's dense output and the cubic Hermite curve; and the CPU renderer
// hitting a thin sphere that only the curve, not the step's one chord, passes through.
#include "cpu/cpu_renderer.h"
#include "geodesic/camera.h"
#include "geodesic/integrators.h"
#include "geodesic/tracer.h"
#include "geodesic/two_mass_gap.h"
#include "physics_helpers.h"

#include <gtest/gtest.h>
#include <shared/chord_bound.h>

#include <cmath>
#include <vector>

using namespace bendray;
using namespace bendray::testing;

namespace {

dvec3 xyz(const dvec4& v) { return {v.y, v.z, v.w}; }

}  // namespace

TEST(ChordBound, AnInflectionBetweenTwoMassesLeavesTheChordWhereTheMidpointSaysNot) {
  KerrSchildSpacetime st(gapMasses(), false);
  const GeodesicState y0 = rayFromPoint(st, kGapCamera, dvec3(0, 0, 1));
  DenseStep dense;
  const GeodesicState y1 = firstGapStep(st, y0, dense);
  const dvec3 x0 = xyz(y0.x), x1 = xyz(y1.x);
  const Departure truth = sampledDeparture(dense, 0.0, 1.0);
  // The old estimate: the midpoint's deviation from the chord's middle.
  const double midpoint = glm::length(dense.position(0.5) - 0.5 * (x0 + x1));
  const double bound = dense.chordDepartureBound(0.0, 1.0, x1 - x0);
  // The curve crosses its chord: its offset across the chord (in the plane of the two
  // masses, along x) has both signs.
  double below = 0, above = 0;
  for (int k = 1; k < 100; ++k) {
    const double t = k / 100.0;
    const double offset = dense.position(t).x - (x0.x + t * (x1.x - x0.x));
    below = std::min(below, offset);
    above = std::max(above, offset);
  }
  EXPECT_LT(below, -0.3 * truth.distance);
  EXPECT_GT(above, 0.3 * truth.distance);
  EXPECT_GT(truth.distance, 3 * kGapSegmentTolerance) << "the curve leaves its chord";
  EXPECT_LT(midpoint, 0.1 * truth.distance) << "the midpoint rule sees almost nothing";
  EXPECT_LT(midpoint, kGapSegmentTolerance) << "and would take the step as one chord";
  EXPECT_GE(bound, truth.distance) << "the bound bounds";
  // On an inflection at the middle of a step the bound is 36 sqrt(3) / 8 (7.8) times the
  // true departure (chord_bound.h); a bound far above that would cut steps for nothing.
  EXPECT_LT(bound, 10 * truth.distance);
}

TEST(ChordBound, BoundsEveryPieceOfBentStepsAndIsTheDeviationOfConstantBending) {
  // Steps of dopri5 and of the Hermite curve on rays past a hole (strongly bent near
  // the photon sphere, weakly far out) and between the two masses, each cut into pieces.
  const double pieces[][2] = {{0.0, 1.0}, {0.0, 0.5},  {0.5, 1.0},    {0.0, 0.25},  {0.3, 0.45},
                              {0.4, 0.9}, {0.75, 1.0}, {0.125, 0.25}, {0.49, 0.51}, {0.6, 0.61}};
  KerrSchildSpacetime one({holeAtOrigin(1.0, 0.9, dvec3(0, 1, 0))}, false);
  KerrSchildSpacetime two(gapMasses(), false);
  struct Ray {
    const Spacetime* st;
    dvec3 from, along;
    double relative;  // step, relative to the distance to the nearest mass
  };
  const std::vector<Ray> rays = {{&one, {-8.0, 0.3, 3.2}, {1.0, 0.0, 0.0}, 0.4},
                                 {&one, {-8.0, 1.0, 4.0}, {1.0, 0.0, 0.2}, 1.0},
                                 {&one, {-40.0, 2.0, 12.0}, {1.0, 0.0, 0.0}, 0.5},
                                 {&two, kGapCamera, {0.0, 0.0, 1.0}, 0.332},
                                 {&two, {0.5, 0.2, -3.0}, {0.1, 0.0, 1.0}, 0.9}};
  int checked = 0;
  for (const Ray& ray : rays)
    for (const bool hermite : {false, true}) {
      const GeodesicState y0 = rayFromPoint(*ray.st, ray.from, glm::normalize(ray.along));
      DenseStep dense;
      visitSpacetime(*ray.st, [&](const auto& s) {
        const GeodesicState f0 = evalRhs(s, y0);
        const double speed = glm::length(xyz(f0.x));
        const double h = ray.relative * ray.st->stepScale(ray.from) / speed;
        const Dopri5Result r = dopri5Step(s, y0, f0, h);
        if (hermite) dense.setHermite(y0, f0, r.y5, r.k7, h);
        else dense.setDopri5(y0, r, h);
      });
      for (const auto& p : pieces) {
        const double ta = p[0], tb = p[1];
        const double truth = sampledDeparture(dense, ta, tb).distance;
        const double bound =
            dense.chordDepartureBound(ta, tb, dense.position(tb) - dense.position(ta));
        EXPECT_GE(bound, truth) << "ray from " << ray.from.x << ", piece " << ta << " " << tb
                                << (hermite ? " hermite" : " dopri5");
        ++checked;
      }
    }
  EXPECT_EQ(checked, 100);

  // Constant bending across the chord (a parabola, c3 only): the bound is the midpoint's
  // deviation |c3| / 4, on the whole step and on a piece (a quarter of it on each half).
  const dvec3 c3(0.0, 0.02, 0.0), zero(0.0), chord(1.0, 0.0, 0.0);
  EXPECT_NEAR(shared::chordDepartureBound(c3, zero, zero, chord, 0.0, 1.0), 0.005, 1e-15);
  EXPECT_NEAR(shared::chordDepartureBound(c3, zero, zero, 0.5 * chord, 0.0, 0.5), 0.00125, 1e-15);
  // A chord the curve may run back along (the part of x'' along it larger than twice the
  // chord): the whole |x''|, not only its part across.
  const dvec3 back(-3.0, 0.02, 0.0);
  EXPECT_NEAR(shared::chordDepartureBound(back, zero, zero, chord, 0.0, 1.0),
              0.25 * glm::length(back), 1e-15);
}

TEST(ChordBound, TheCpuRendererHitsAThinSphereInTheGapThatTheStepsChordMisses) {
  // The pixel's own ray (CpuRenderer::tracePixel), its first step's curve, and a sphere
  // of half the curve's departure from the chord, centred where the curve is farthest
  // from it: the chord passes it by half that departure, more than the tolerance.
  const CpuRenderer bare(gapScene(dvec3(0.0), 0.0));
  const TraceResult path = bare.tracePixel(0.5, 0.5, true);
  ASSERT_GE(path.path.size(), 2u);
  DenseStep dense;
  const GeodesicState y1 = firstGapStep(bare.spacetime(), path.path[0], dense);
  ASSERT_EQ(xyz(y1.x), xyz(path.path[1].x)) << "the renderer's first step";
  const Departure far = sampledDeparture(dense, 0.0, 1.0);
  ASSERT_GT(far.distance, 3 * kGapSegmentTolerance);
  const dvec3 center = dense.position(far.theta);
  const double radius = 0.5 * far.distance;
  const dvec3 x0 = xyz(path.path[0].x), c = xyz(y1.x) - x0;
  const double u = glm::dot(center - x0, c) / glm::dot(c, c);
  ASSERT_GT(glm::length(center - (x0 + u * c)), radius + kGapSegmentTolerance)
      << "the step's one chord misses the sphere";

  const Scene scene = gapScene(center, radius);
  CpuRenderer renderer(scene);
  const TraceResult hit = renderer.tracePixel(0.5, 0.5, false);
  ASSERT_EQ(hit.fate, Fate::Hit);
  EXPECT_EQ(hit.hit.object, 0);
  EXPECT_LT(glm::length(hit.hit.point - center), radius + kGapSegmentTolerance);
  EXPECT_EQ(hit.steps, 1) << "hit on the first step";
  RenderOptions ro;
  ro.quiet = true;
  const Film film = renderer.render(ro);
  EXPECT_EQ(film.get(0, 0).fate, Fate::Hit);
  EXPECT_EQ(film.get(0, 0).id, 0);

  // The ground truth: the same ray integrated in short, accurate steps hits the sphere.
  Scene fine = scene;
  fine.integrator.step = 0.01;
  fine.integrator.tolerance = 1e-11;
  fine.integrator.segmentTolerance = 1e-6;
  const TraceResult reference = CpuRenderer(fine).tracePixel(0.5, 0.5, false);
  ASSERT_EQ(reference.fate, Fate::Hit);
  EXPECT_EQ(reference.hit.object, 0);
  EXPECT_LT(glm::length(reference.hit.point - hit.hit.point), 2 * kGapSegmentTolerance);
}
