// CPU reference renderer tests: the Schwarzschild shadow, AOV consistency, determinism,
// segment refinement near a hole, flat-space hits.
#include "cpu/cpu_renderer.h"
#include "physics_helpers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

using namespace bendray;

namespace {

Scene baseScene(int w, int h) {
  Scene s;
  s.render.width = w;
  s.render.height = h;
  s.background.type = BackgroundKind::Color;
  s.background.color = dvec3(0.5);
  s.materials.push_back(Material{"white", MaterialKind::Diffuse, dvec3(0.8), 1.0});
  return s;
}

MassSpec hole(double mass = 1.0, double spin = 0.0) {
  MassSpec m;
  m.mass = mass;
  m.spin = spin;
  m.axis = dvec3(0, 1, 0);
  return m;
}

}  // namespace

TEST(CpuRenderer, SchwarzschildShadowRadiusSeenByAStaticObserver) {
  const int n = 256;
  Scene s = baseScene(n, n);
  s.spacetime.model = ModelKind::Schwarzschild;
  s.spacetime.masses = {hole()};
  const double r0 = 20.0;
  s.camera.position = dvec3(0, 0, -r0);
  s.camera.lookAt = dvec3(0.0);
  s.camera.fov = 40;
  CpuRenderer renderer(s);
  RenderOptions opt;
  opt.quiet = true;
  const Film film = renderer.render(opt);
  std::int64_t captured = 0;
  for (float f : film.plane(Aov::Fate)) captured += static_cast<int>(f) == static_cast<int>(Fate::Captured);
  // Synge 1966: sin(alpha) = 3 sqrt(3) M sqrt(1 - 2M/r0) / r0. A cone of half-angle alpha
  // images to a circle of radius tan(alpha) * f pixels, f = (H/2) / tan(fov/2).
  const double alpha = std::asin(3.0 * std::sqrt(3.0) * std::sqrt(1.0 - 2.0 / r0) / r0);
  const double f = 0.5 * n / std::tan(0.5 * s.camera.fov * kPi / 180.0);
  const double expected = std::tan(alpha) * f;
  const double measured = std::sqrt(static_cast<double>(captured) / kPi);
  EXPECT_NEAR(measured, expected, 0.5) << "shadow radius in pixels";
  // And along the central row: the edge lies between the last captured and first
  // escaped pixel centres.
  const int j = n / 2;
  int firstCaptured = -1;
  for (int i = 0; i < n; ++i)
    if (static_cast<int>(film.at(Aov::Fate, i, j)) == 1) { firstCaptured = i; break; }
  ASSERT_GE(firstCaptured, 0);
  const double edge = 0.5 * n - (firstCaptured - 0.0);  // pixel boundary left of it
  EXPECT_NEAR(edge, std::tan(alpha) * f, 1.0);
}

TEST(CpuRenderer, AovsAreConsistentAndDeterministicAcrossThreadCounts) {
  Scene s = baseScene(48, 32);
  s.spacetime.model = ModelKind::Kerr;
  s.spacetime.masses = {hole(1.0, 0.9)};
  s.camera.position = dvec3(0, 3, -25);
  s.camera.lookAt = dvec3(0.0);
  s.render.samples = 2;
  ObjectSpec disk;
  disk.type = ObjectKind::Disk;
  disk.inner = 2.4;
  disk.outer = 10;
  s.objects.push_back(disk);
  ObjectSpec sphere;
  sphere.type = ObjectKind::Sphere;
  sphere.center = dvec3(6, 1, 4);
  sphere.radius = 1.5;
  s.objects.push_back(sphere);
  s.lights.push_back(Light{LightKind::Point, dvec3(5, 10, -10), dvec3(300.0)});
  CpuRenderer renderer(s);
  RenderOptions one, two;
  one.quiet = two.quiet = true;
  one.threads = 1;
  two.threads = 2;
  const Film a = renderer.render(one), b = renderer.render(two);
  int hits = 0, captured = 0, escaped = 0;
  for (int j = 0; j < a.height(); ++j)
    for (int i = 0; i < a.width(); ++i) {
      for (int k = 0; k < kAovCount; ++k) {
        const float va = a.at(static_cast<Aov>(k), i, j), vb = b.at(static_cast<Aov>(k), i, j);
        ASSERT_EQ(std::memcmp(&va, &vb, sizeof va), 0) << kAovNames[k] << " at " << i << "," << j;
      }
      const int fate = static_cast<int>(a.at(Aov::Fate, i, j));
      const int id = static_cast<int>(a.at(Aov::Id, i, j));
      EXPECT_EQ(fate == 2, id >= 0);
      const dvec3 esc(a.at(Aov::EscapeX, i, j), a.at(Aov::EscapeY, i, j), a.at(Aov::EscapeZ, i, j));
      if (fate == 0) EXPECT_NEAR(glm::length(esc), 1.0, 1e-6);
      else EXPECT_EQ(glm::length(esc), 0.0);
      EXPECT_GT(a.at(Aov::Steps, i, j), 0);
      hits += fate == 2;
      captured += fate == 1;
      escaped += fate == 0;
    }
  EXPECT_GT(hits, 20);
  EXPECT_GT(captured, 10);
  EXPECT_GT(escaped, 20);
}

TEST(CpuRenderer, HitRefinementBoundsTheErrorOfChordsNearAHole) {
  // A plane 2.5 M below a hole; rays pass close to the hole and land on it.
  Scene s = baseScene(8, 8);
  s.spacetime.model = ModelKind::Schwarzschild;
  s.spacetime.masses = {hole()};
  s.camera.position = dvec3(0, 1.0, -14);
  s.camera.lookAt = dvec3(0, -2.5, 0);
  s.camera.fov = 30;
  ObjectSpec plane;
  plane.type = ObjectKind::Plane;
  plane.point = dvec3(0, -2.5, 0);
  plane.normal = dvec3(0, 1, 0);
  s.objects.push_back(plane);

  auto hitPoints = [&](IntegratorKind method, double step, double segTol, bool refine) {
    Scene t = s;
    t.integrator.method = method;
    t.integrator.step = step;
    t.integrator.tolerance = 1e-12;
    t.integrator.segmentTolerance = segTol;
    CpuRenderer r(t);
    TraceOptions opt = r.traceOptions();
    opt.refineHits = refine;
    if (segTol < 0) opt.segmentTolerance = 0;
    std::vector<dvec3> pts;
    for (int j = 0; j < 12; ++j)
      for (int i = 0; i < 12; ++i) {
        const TraceResult res = traceGeodesic(r.spacetime(), r.camera().ray((i + 0.5) * 8 / 12.0, (j + 0.5) * 8 / 12.0), opt);
        pts.push_back(res.fate == Fate::Hit ? res.hit.point : dvec3(kInfinity));
      }
    return pts;
  };
  const std::vector<dvec3> ref = hitPoints(IntegratorKind::Dopri5, 0.05, 1e-7, true);
  // gl4 at step 0.05: its own integration error (~5e-5 here) is far below the chord
  // sagittas, so what remains is the chord-vs-curve error the refinement removes.
  const double tol = 2e-4;
  const std::vector<dvec3> coarse = hitPoints(IntegratorKind::Gl4, 0.05, -1, false);
  const std::vector<dvec3> refined = hitPoints(IntegratorKind::Gl4, 0.05, tol, true);
  double errCoarse = 0, errRefined = 0;
  int n = 0;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    if (!std::isfinite(ref[k].x)) continue;
    ASSERT_TRUE(std::isfinite(refined[k].x));
    if (!std::isfinite(coarse[k].x)) continue;  // a chord that missed the plane entirely
    ++n;
    errCoarse = std::max(errCoarse, glm::length(coarse[k] - ref[k]));
    errRefined = std::max(errRefined, glm::length(refined[k] - ref[k]));
  }
  ASSERT_GT(n, 40);
  std::printf("max hit error: chords %.3g, refined %.3g (tolerance %.3g, %d hits)\n", errCoarse, errRefined, tol, n);
  EXPECT_LT(errRefined, 2 * tol) << "refined hits are bounded by the segment tolerance";
  EXPECT_GT(errCoarse, 5 * errRefined) << "chord hits without refinement are much worse";
}

TEST(CpuRenderer, FlatSpaceHitsAnAnalyticSphereExactly) {
  Scene s = baseScene(16, 16);
  s.spacetime.model = ModelKind::Flat;
  ObjectSpec sphere;
  sphere.type = ObjectKind::Sphere;
  sphere.center = dvec3(0.5, -0.25, 10);
  sphere.radius = 2;
  s.objects.push_back(sphere);
  s.camera.position = dvec3(0.0);
  s.camera.lookAt = dvec3(0, 0, 1);
  CpuRenderer r(s);
  for (double px : {4.5, 8.0, 10.0}) {
    const TraceResult res = r.tracePixel(px, 8.0, false);
    ASSERT_EQ(res.fate, Fate::Hit);
    // Exact ray-sphere intersection along the pixel's direction.
    const dvec3 n = r.camera().localDirection(px, 8.0);
    const dvec3 d = glm::normalize(n.x * dvec3(-1, 0, 0) + n.y * dvec3(0, 1, 0) + n.z * dvec3(0, 0, 1));
    const dvec3 oc = -sphere.center;
    const double b = glm::dot(oc, d), c = glm::dot(oc, oc) - 4.0;
    const double t = -b - std::sqrt(b * b - c);
    EXPECT_LT(glm::length(res.hit.point - t * d), 1e-5 * t);
  }
}
