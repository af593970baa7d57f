// A camera boosted through flat space (docs/physics.md "Moving observers"): the escape
// directions of its rays follow the aberration formula and their energies the Doppler
// factor of special relativity, exactly; with zero velocity the camera is today's.
#include "geodesic/camera.h"
#include "geodesic/tracer.h"
#include "physics_helpers.h"
#include "spacetime/observer.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace bendray;

namespace {

CameraSettings cameraMoving(dvec3 velocity) {
  CameraSettings c;
  c.position = dvec3(1.0, -2.0, 0.5);
  c.lookAt = c.position + dvec3(0.3, 0.2, 1.0);
  c.up = dvec3(0, 1, 0);
  c.fov = 120;
  c.observer.velocity = velocity;
  return c;
}

}  // namespace

// cos th' = (cos th + v) / (1 + v cos th) (th' in the camera's frame, th in the static
// frame, both from the direction of motion to the source), and the frequency ratio
// nu_camera / nu_static = gamma (1 + v cos th) = 1 / (gamma (1 - v cos th')).
TEST(MovingCamera, BoostedCameraInFlatSpaceSeesAberrationAndDoppler) {
  FlatSpacetime st;
  for (const dvec3 velocity : {dvec3(0, 0, 0.3), dvec3(0.5, 0.4, -0.6), dvec3(-0.95, 0, 0)}) {
    const CameraSettings s = cameraMoving(velocity);
    const Camera cam(s, 9, 7, st);
    const double v = glm::length(velocity), gamma = 1 / std::sqrt(1 - v * v);
    const dvec3 vhat = velocity / v;
    // The direction of motion in the camera's own frame: the boost keeps it (the static
    // frame's axes carried along), so cos th' = n . (vhat in camera components).
    const Tetrad& t = cam.tetrad();
    const dmat4& g = t.metric;
    auto dot = [&](const dvec4& a, const dvec4& b) {
      double r = 0;
      for (int mu = 0; mu < 4; ++mu)
        for (int nu = 0; nu < 4; ++nu) r += g[mu][nu] * a[mu] * b[nu];
      return r;
    };
    // In the camera frame the static observer moves at -v: its velocity there is
    // (u_static + g(u_static, u) u) / gamma, minus the camera's direction of motion.
    const dvec4 uStatic(1, 0, 0, 0);
    const dvec4 rel = -(uStatic + dot(uStatic, t.u) * t.u) / (gamma * v);
    const dvec3 motionLocal(dot(rel, t.right), dot(rel, t.up), dot(rel, t.forward));
    ASSERT_NEAR(glm::length(motionLocal), 1.0, 1e-12);
    int checked = 0;
    for (int j = 0; j < 7; ++j)
      for (int i = 0; i < 9; ++i) {
        const double px = i + 0.5, py = j + 0.5;
        const dvec3 n = cam.localDirection(px, py);
        const GeodesicState ray = cam.ray(px, py);
        const TraceResult tr = traceGeodesic(st, ray, TraceOptions{});
        ASSERT_EQ(tr.fate, Fate::Escaped);
        const double cosCam = glm::dot(n, motionLocal);
        const double cosStatic = glm::dot(tr.escapeDirection, vhat);
        EXPECT_NEAR(cosCam, (cosStatic + v) / (1 + v * cosStatic), 1e-12) << i << "," << j;
        // The traced photon has unit energy for the camera; p_t is the static observers'.
        const double ratio = 1.0 / photonEnergy(ray);
        EXPECT_NEAR(ratio, gamma * (1 + v * cosStatic), 1e-12 * gamma);
        EXPECT_NEAR(ratio, 1 / (gamma * (1 - v * cosCam)), 1e-12 * gamma);
        ++checked;
      }
    EXPECT_EQ(checked, 63);
  }
}

// Zero velocity with observer = "static" named gives the same rays, bit for bit, as the
// default camera; a boost changes them.
TEST(MovingCamera, ZeroVelocityIsTheStaticCamera) {
  std::vector<MassSpec> masses = {bendray::testing::holeAtOrigin(1.0, 0.7, dvec3(0, 1, 0))};
  KerrSchildSpacetime st(masses, true);
  CameraSettings a = cameraMoving(dvec3(0.0));
  a.position = dvec3(2, 3, -15);
  CameraSettings b = a;
  b.observer.explicitKind = true;
  const Camera ca(a, 5, 4, st), cb(b, 5, 4, st);
  for (int k = 0; k < 4; ++k) {
    const GeodesicState ra = ca.ray(k + 0.5, 1.5), rb = cb.ray(k + 0.5, 1.5);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(ra.p[i], rb.p[i]);
  }
  CameraSettings c = a;
  c.observer.velocity = dvec3(0, 0, 0.5);
  const Camera cc(c, 5, 4, st);
  EXPECT_GT(std::abs(cc.ray(2.5, 1.5).p.x - ca.ray(2.5, 1.5).p.x), 0.1);
}
