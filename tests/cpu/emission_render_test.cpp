// Light from matter on the CPU renderer: the redshift channel of a Kerr disk seen face-on
// from far along its spin axis against the closed form, of static emitters seen by a
// static observer against sqrt(g_tt(emitter) / g_tt(observer)), of the sky, and the
// Page-Thorne radiance g^4 F / pi of each disk pixel.
#include "cpu/cpu_renderer.h"
#include "spacetime/orbits.h"

#include <gtest/gtest.h>
#include <shared/emission.h>

#include <cmath>

using namespace bendray;

namespace {

constexpr double kPiValue = 3.14159265358979323846;

Scene kerrDiskFaceOn(double spin, double distance, bool prograde) {
  Scene s;
  s.render.width = 24;
  s.render.height = 24;
  s.background.type = BackgroundKind::Color;
  s.spacetime.model = ModelKind::Kerr;
  MassSpec m;
  m.spin = spin;
  m.axis = dvec3(0, 1, 0);
  s.spacetime.masses = {m};
  s.camera.position = dvec3(0, distance, 0);
  s.camera.lookAt = dvec3(0.0);
  s.camera.up = dvec3(0, 0, 1);
  s.camera.fov = 2.0 * std::atan(22.0 / distance) * 180.0 / kPiValue;
  Material disk{"disk", MaterialKind::PageThorne, dvec3(1.0), 1.0};
  s.materials = {disk};
  ObjectSpec o;
  o.type = ObjectKind::Disk;
  o.prograde = prograde;
  o.inner = iscoCartesianRadius(1.0, spin, prograde);
  o.outer = 20;
  s.objects = {o};
  return s;
}

}  // namespace

// A photon that reaches the spin axis has L_z = 0, so g = 1 / u^t of the matter; the
// static camera at distance D on the axis sees it blueshifted by 1 / sqrt(-g_tt(D)),
// -g_tt = 1 - 2 M D / (D^2 + a^2) on the axis.
TEST(EmissionRender, FaceOnDiskRedshiftMatchesTheClosedForm) {
  for (const bool prograde : {true, false}) {
    const double a = 0.9, distance = 2000;
    CpuRenderer renderer(kerrDiskFaceOn(a, distance, prograde));
    const Film film = renderer.render(RenderOptions{.threads = 2, .quiet = true});
    const double camera = 1.0 / std::sqrt(1.0 - 2.0 * distance / (distance * distance + a * a));
    const double s = prograde ? a : -a;
    int hits = 0;
    double worst = 0;
    for (int j = 0; j < film.height(); ++j)
      for (int i = 0; i < film.width(); ++i) {
        if (film.at(Aov::Fate, i, j) != static_cast<float>(Fate::Hit)) continue;
        const double r = film.at(Aov::DiskRadius, i, j);
        ASSERT_GT(r, 1.0);
        const double q = s * std::pow(r, -1.5);
        const double expected = camera * std::sqrt(1.0 - 3.0 / r + 2.0 * q) / (1.0 + q);
        worst = std::max(worst, std::abs(film.at(Aov::Redshift, i, j) / expected - 1.0));
        ++hits;
      }
    EXPECT_GT(hits, 100);
    EXPECT_LT(worst, 1e-6) << (prograde ? "prograde" : "retrograde");
  }
}

// Each disk pixel's radiance is g^4 F(r) / pi of its own redshift and radius.
TEST(EmissionRender, PageThorneRadianceIsGToTheFourTimesTheFluxOverPi) {
  Scene scene = kerrDiskFaceOn(0.9, 60, true);
  scene.camera.position = dvec3(0, 20, -56);
  scene.camera.up = dvec3(0, 1, 0);
  scene.camera.fov = 40;
  scene.materials[0].emission = 1e4;
  CpuRenderer renderer(scene);
  const Film film = renderer.render(RenderOptions{.threads = 2, .quiet = true});
  const double r0 = iscoRadius(1.0, 0.9, true);
  int hits = 0;
  double gMin = 10, gMax = 0;
  for (int j = 0; j < film.height(); ++j)
    for (int i = 0; i < film.width(); ++i) {
      if (film.at(Aov::Fate, i, j) != static_cast<float>(Fate::Hit)) continue;
      const double g = film.at(Aov::Redshift, i, j), r = film.at(Aov::DiskRadius, i, j);
      const double expected =
          1e4 * std::pow(g, 4) * shared::pageThorneFlux(r, r0, 1.0, 0.9) / kPiValue;
      EXPECT_NEAR(film.at(Aov::R, i, j), expected, 1e-5 * expected + 1e-9) << i << "," << j;
      EXPECT_EQ(film.at(Aov::R, i, j), film.at(Aov::B, i, j));
      gMin = std::min(gMin, g);
      gMax = std::max(gMax, g);
      ++hits;
    }
  EXPECT_GT(hits, 50);
  // Doppler: the approaching side is blueshifted, the receding side redshifted.
  EXPECT_GT(gMax, 1.1);
  EXPECT_LT(gMin, 0.8);
}

// Static emitters seen by a static observer: p_t is conserved, so
// g = sqrt(g_tt(emitter) / g_tt(observer)); 1 where the two radii are equal. The sky's
// light comes from static observers at infinity: g = 1 / sqrt(-g_tt(observer)).
TEST(EmissionRender, StaticEmitterSeenByAStaticObserverAtTheSameRadiusHasGOne) {
  Scene s;
  s.render.width = 32;
  s.render.height = 32;
  s.background.type = BackgroundKind::Color;
  s.spacetime.model = ModelKind::Schwarzschild;
  s.spacetime.masses = {MassSpec{}};
  // The camera at r = 10 M looks along the circle r = 10 M at a small sphere on it, 0.3
  // rad around the hole, the shadow (27.7 degrees in radius) at 90 degrees to its side.
  const dvec3 ball(10.0 * std::cos(0.3), 0.0, 10.0 * std::sin(0.3));
  s.camera.position = dvec3(10, 0, 0);
  s.camera.lookAt = ball;
  s.camera.fov = 40;
  s.materials = {Material{"hot", MaterialKind::Blackbody, dvec3(1.0), 1.0, 5000.0, 0.0}};
  ObjectSpec sphere;
  sphere.type = ObjectKind::Sphere;
  sphere.center = ball;
  sphere.radius = 0.5;
  s.objects = {sphere};
  CpuRenderer renderer(s);
  const Film film = renderer.render(RenderOptions{.threads = 2, .quiet = true});
  const auto gtt = [](double r) { return 1.0 - 2.0 / r; };
  int hits = 0, sky = 0, sameRadius = 0;
  for (int j = 0; j < film.height(); ++j)
    for (int i = 0; i < film.width(); ++i) {
      const double g = film.at(Aov::Redshift, i, j);
      if (film.at(Aov::Fate, i, j) == static_cast<float>(Fate::Escaped)) {
        EXPECT_NEAR(g, 1.0 / std::sqrt(gtt(10.0)), 1e-6);
        ++sky;
        continue;
      }
      ASSERT_EQ(film.at(Aov::Fate, i, j), static_cast<float>(Fate::Hit));
      const dvec3 hit(film.at(Aov::HitX, i, j), film.at(Aov::HitY, i, j), film.at(Aov::HitZ, i, j));
      const double r = glm::length(hit);
      EXPECT_NEAR(g, std::sqrt(gtt(r) / gtt(10.0)), 2e-6) << i << "," << j;
      EXPECT_EQ(film.at(Aov::DiskRadius, i, j), 0.0f);
      if (std::abs(r - 10.0) < 0.02) {
        EXPECT_NEAR(g, 1.0, 3e-4);
        ++sameRadius;
      }
      ++hits;
    }
  EXPECT_GT(hits, 100);
  EXPECT_GT(sky, 100);
  EXPECT_GT(sameRadius, 0);
}
