// The straight tail beyond the influence radius, and the radius itself (influence.h).
#include "render/influence.h"
#include "geodesic/camera.h"
#include "geodesic/tracer.h"
#include "spacetime/spacetime.h"

#include <shared/straight_tail.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace bendray {
namespace {

// The first-order tail against a converged dopri5 trace: its error is second order.
TEST(Influence, TailIsFirstOrderExactAndTheRadiusMeetsTheTarget) {
  std::vector<MassSpec> masses(1);
  masses[0].mass = 1;
  KerrSchildSpacetime st(masses, false);
  for (const double r0 : {60.0, 240.0})
    for (const double c : {-0.9, -0.3, 0.5, 0.9}) {
      const double s = std::sqrt(1 - c * c);
      // Rays that start moving toward the mass (c < 0) but pass it far away, and rays
      // leaving it.
      const dvec3 x(r0, 0, 0), d(c, s, 0);
      const GeodesicState g = rayFromPoint(st, x, d);
      GeodesicState f;
      st.derivatives(g, f);
      const dvec3 v = glm::normalize(dvec3(f.x.y, f.x.z, f.x.w));
      TraceOptions o;
      o.integrator.method = IntegratorKind::Dopri5;
      o.integrator.tolerance = 1e-12;
      o.integrator.escapeTolerance = 1e-14;
      o.integrator.maxSteps = 1000000;
      const TraceResult tr = traceGeodesic(st, g, o);
      ASSERT_EQ(tr.fate, Fate::Escaped);
      const double truth = std::acos(std::clamp(glm::dot(v, tr.escapeDirection), -1.0, 1.0));
      dvec3 toward;
      const double tail = shared::straightTail(x, v, 1.0, false, toward);
      const double b = r0 * std::sqrt(1 - std::pow(glm::dot(v, glm::normalize(x)), 2));
      // The remainder is second order: within twice (15 pi / 4)(M/b)^2, the bound the
      // influence radius uses (rays starting at finite distance toward the mass come
      // within 15% of the bare series coefficient).
      EXPECT_LE(std::abs(truth - tail), 2 * 15 * kPi / 4 / (b * b)) << "r0 " << r0 << " c " << c;
      EXPECT_GT(tail, 0.5 * truth);
    }
  // The radius: for a target of eps, 2 (15 pi / 4)(M/R)^2 <= eps.
  InfluenceInput in;
  in.accuracy = 0.25;
  in.pixelAngle = 0.01;
  in.geometryReach = {0.0};
  std::vector<MassTerm> terms = st.masses();
  const double r = influenceRadii(terms, in)[0];
  EXPECT_NEAR(2 * 15 * kPi / 4 / (r * r), 0.25 * 0.01, 1e-9);
  // Geometry out to 1000 M: the region grows to the hit bound 4M/eps = 1600 M, capped by the reach.
  in.geometryReach = {1000.0};
  EXPECT_NEAR(influenceRadii(terms, in)[0], 1000.0, 1e-9);
  in.infiniteGeometry = true;
  EXPECT_NEAR(influenceRadii(terms, in)[0], 4.0 / 0.0025, 1e-6);
}

}  // namespace
}  // namespace bendray
