// A ray whose first integration step bends one way and then the other: two holes of mass
// 1 at (6, 0, -1) and (-6, 0, 1), symmetric under the point reflection through the origin
// in the x-z plane, and a ray leaving (0, 0, -1) along +z between them, its first dopri5
// step (integrator.step 0.332 of the distance to the nearer hole) about the reflection of
// itself. The step's curve bends toward the first hole, then toward the second, with an
// inflection near its middle: its midpoint lies within about 1e-4 of its chord while the
// curve strays about 2e-3 from it on either side. A thin sphere on the curve there is hit
// only where the chords follow the curve (kernels/shared/chord_bound.h).
#pragma once

#include "geodesic/integrators.h"
#include "scene/scene.h"
#include "spacetime/spacetime.h"

#include <algorithm>
#include <vector>

namespace bendray::testing {

inline constexpr double kGapStep = 0.332;             // integrator.step: the first step
inline constexpr double kGapSegmentTolerance = 5e-4;  // integrator.segment_tolerance
inline const dvec3 kGapCamera{0.0, 0.0, -1.0};

inline std::vector<MassSpec> gapMasses() {
  std::vector<MassSpec> masses(2);
  masses[0].position = dvec3(6.0, 0.0, -1.0);
  masses[1].position = dvec3(-6.0, 0.0, 1.0);
  for (MassSpec& m : masses) m.axis = dvec3(0, 1, 0);
  return masses;
}

// A 1 x 1 Schwarzschild image from kGapCamera along +z (its one pixel's ray along the
// camera's axis), dopri5 with the first step kGapStep accepted (tolerance 1e-5), and a
// white sphere of `radius` at `center` when radius > 0.
inline Scene gapScene(const dvec3& center, double radius) {
  Scene s;
  s.render.width = 1;
  s.render.height = 1;
  s.background.type = BackgroundKind::Color;
  s.background.color = dvec3(0.5);
  s.materials.push_back(Material{"white", MaterialKind::Diffuse, dvec3(0.8), 1.0});
  s.spacetime.model = ModelKind::Schwarzschild;
  s.spacetime.masses = gapMasses();
  s.camera.position = kGapCamera;
  s.camera.lookAt = kGapCamera + dvec3(0, 0, 1);
  s.camera.fov = 1.0;
  s.integrator.method = IntegratorKind::Dopri5;
  s.integrator.step = kGapStep;
  s.integrator.tolerance = 1e-5;
  s.integrator.segmentTolerance = kGapSegmentTolerance;
  if (radius > 0) {
    ObjectSpec ball;
    ball.type = ObjectKind::Sphere;
    ball.center = center;
    ball.radius = radius;
    s.objects.push_back(ball);
  }
  return s;
}

// The first dopri5 step from y0 as the tracer takes it (h = step * stepScale / speed), its
// dense output in `dense`; returns its end.
inline GeodesicState firstGapStep(const Spacetime& st, const GeodesicState& y0, DenseStep& dense) {
  GeodesicState end;
  visitSpacetime(st, [&](const auto& s) {
    const GeodesicState f0 = evalRhs(s, y0);
    const dvec3 x0(y0.x.y, y0.x.z, y0.x.w);
    const double speed = glm::length(dvec3(f0.x.y, f0.x.z, f0.x.w));
    const double h = kGapStep * std::max(st.stepScale(x0), 1e-12) / speed;
    const Dopri5Result r = dopri5Step(s, y0, f0, h);
    dense.setDopri5(y0, r, h);
    end = r.y5;
  });
  return end;
}

// The curve's largest distance from its chord on [ta, tb], sampled at 2001 points, and
// where (theta).
struct Departure {
  double distance = 0, theta = 0;
};
inline Departure sampledDeparture(const DenseStep& dense, double ta, double tb) {
  const dvec3 a = dense.position(ta), c = dense.position(tb) - a;
  Departure out;
  for (int k = 0; k <= 2000; ++k) {
    const double t = ta + (tb - ta) * k / 2000.0;
    const dvec3 q = dense.position(t);
    const double u = std::clamp(glm::dot(q - a, c) / glm::dot(c, c), 0.0, 1.0);
    const double d = glm::length(q - (a + u * c));
    if (d > out.distance) out = {d, t};
  }
  return out;
}

}  // namespace bendray::testing
