// CPU reference renderer tests: the Schwarzschild shadow, AOV consistency, determinism,
// segment refinement near a hole, flat-space hits.
#include "cpu/cpu_renderer.h"
#include "loader/scene_loader.h"
#include "physics_helpers.h"
#include "scene/mesh.h"
#include "spacetime/kerr_schild_lanes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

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

// A hole (Kerr for spin > 0, else Schwarzschild) seen from (0, 3, -25), a thin disk
// from 2.4 M to 10 M in its equatorial plane and a sphere of radius 1.5 at `sphere`.
Scene diskAndSphereNearHole(int w, int h, double spin, dvec3 sphere) {
  Scene s = baseScene(w, h);
  s.spacetime.model = spin > 0 ? ModelKind::Kerr : ModelKind::Schwarzschild;
  s.spacetime.masses = {hole(1.0, spin)};
  s.camera.position = dvec3(0, 3, -25);
  s.camera.lookAt = dvec3(0.0);
  ObjectSpec disk;
  disk.type = ObjectKind::Disk;
  disk.inner = 2.4;
  disk.outer = 10;
  s.objects.push_back(disk);
  ObjectSpec ball;
  ball.type = ObjectKind::Sphere;
  ball.center = sphere;
  ball.radius = 1.5;
  s.objects.push_back(ball);
  return s;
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
  for (float f : film.plane(Aov::Fate))
    captured += static_cast<int>(f) == static_cast<int>(Fate::Captured);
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
    if (static_cast<int>(film.at(Aov::Fate, i, j)) == 1) {
      firstCaptured = i;
      break;
    }
  ASSERT_GE(firstCaptured, 0);
  const double edge = 0.5 * n - (firstCaptured - 0.0);  // pixel boundary left of it
  EXPECT_NEAR(edge, std::tan(alpha) * f, 1.0);
}

TEST(CpuRenderer, AovsAreConsistentAndDeterministicAcrossThreadCounts) {
  Scene s = diskAndSphereNearHole(48, 32, 0.9, dvec3(6, 1, 4));
  s.render.samples = 2;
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
        const TraceResult res = traceGeodesic(
            r.spacetime(), r.camera().ray((i + 0.5) * 8 / 12.0, (j + 0.5) * 8 / 12.0), opt);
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
  std::printf("max hit error: chords %.3g, refined %.3g (tolerance %.3g, %d hits)\n", errCoarse,
              errRefined, tol, n);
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
    const dvec3 d =
        glm::normalize(n.x * dvec3(-1, 0, 0) + n.y * dvec3(0, 1, 0) + n.z * dvec3(0, 0, 1));
    const dvec3 oc = -sphere.center;
    const double b = glm::dot(oc, d), c = glm::dot(oc, oc) - 4.0;
    const double t = -b - std::sqrt(b * b - c);
    EXPECT_LT(glm::length(res.hit.point - t * d), 1e-5 * t);
  }
}

TEST(CpuRenderer, TessellatedAndAnalyticSpheresGiveTheSameImageWithinTessellationError) {
  // An icosphere (icosahedron subdivided 4 times, 5120 triangles, vertices on the sphere)
  // and the analytic sphere, in flat space and beside a hole: hit masks may differ only
  // in a band as wide as the tessellation depth r (1 - cos(alpha)), alpha the angular
  // circumradius of a face.
  const double radius = 2.0;
  TriangleMesh ico;
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  for (const dvec3 v : {dvec3(-1, t, 0), dvec3(1, t, 0), dvec3(-1, -t, 0), dvec3(1, -t, 0),
                        dvec3(0, -1, t), dvec3(0, 1, t), dvec3(0, -1, -t), dvec3(0, 1, -t),
                        dvec3(t, 0, -1), dvec3(t, 0, 1), dvec3(-t, 0, -1), dvec3(-t, 0, 1)})
    ico.positions.push_back(vec3(glm::normalize(v)));
  const unsigned faces[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (const auto& f : faces) ico.triangles.emplace_back(f[0], f[1], f[2]);
  subdivideMidpoint(ico, 4);
  for (vec3& p : ico.positions) p = glm::normalize(p);
  const std::filesystem::path obj =
      std::filesystem::temp_directory_path() / "bendray_icosphere.obj";
  {
    std::FILE* out = std::fopen(obj.c_str(), "w");
    ASSERT_NE(out, nullptr);
    for (const vec3& p : ico.positions) std::fprintf(out, "v %.9g %.9g %.9g\n", p.x, p.y, p.z);
    for (const auto& f : ico.triangles)
      std::fprintf(out, "f %u %u %u\n", f.x + 1, f.y + 1, f.z + 1);
    std::fclose(out);
  }
  // Face angular circumradius: the largest vertex-to-centroid angle.
  double alpha = 0;
  for (const auto& f : ico.triangles) {
    const dvec3 a(ico.positions[f.x]), b(ico.positions[f.y]), c(ico.positions[f.z]);
    const dvec3 g = glm::normalize(a + b + c);
    alpha = std::max(alpha, std::acos(std::min(1.0, glm::dot(g, a))));
  }
  const double depth = radius * (1.0 - std::cos(alpha));
  for (ModelKind model : {ModelKind::Flat, ModelKind::Schwarzschild}) {
    const int n = 96;
    Scene s = baseScene(n, n);
    s.spacetime.model = model;
    if (model != ModelKind::Flat) {
      s.spacetime.masses = {hole()};
      s.spacetime.masses[0].position = dvec3(-3.5, 0, 2);
    }
    s.camera.position = dvec3(0, 0, -12);
    s.camera.lookAt = dvec3(0, 0, 0);
    s.camera.fov = 30;
    Scene analytic = s, mesh = s;
    ObjectSpec sphere;
    sphere.type = ObjectKind::Sphere;
    sphere.center = dvec3(1, 0, 0);
    sphere.radius = radius;
    analytic.objects.push_back(sphere);
    ObjectSpec m;
    m.type = ObjectKind::Mesh;
    m.path = obj;
    m.transform = glm::scale(glm::translate(dmat4(1.0), sphere.center), dvec3(radius));
    mesh.objects.push_back(m);
    RenderOptions opt;
    opt.quiet = true;
    const Film a = CpuRenderer(analytic).render(opt), b = CpuRenderer(mesh).render(opt);
    int differ = 0, hits = 0;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const bool ha = static_cast<int>(a.at(Aov::Fate, i, j)) == 2;
        const bool hb = static_cast<int>(b.at(Aov::Fate, i, j)) == 2;
        hits += ha;
        differ += ha != hb;
      }
    // The silhouette band: perimeter (2 pi R_px) times (depth in pixels + 1).
    const double pixelsPerUnit = 0.5 * n / std::tan(15.0 * kPi / 180.0) / 12.0;
    const double rPx = std::sqrt(hits / kPi);
    const double band = 2 * kPi * rPx * (depth * pixelsPerUnit + 1.0);
    EXPECT_GT(hits, 500);
    std::printf("%s: %d of %d hit pixels differ (band %.0f)\n", toString(model), differ, hits,
                band);
    EXPECT_LT(differ, band) << toString(model) << ": " << differ << " pixels differ, band " << band;
  }
  std::filesystem::remove(obj);
}

TEST(CpuRenderer, TightSegmentToleranceNearADiskNeverUnderflows) {
  // A sagitta retry must shrink the step just tried, not dopri5's (grown) next proposal:
  // with segment_tolerance 0.0065 around a Kerr disk that bug failed 58 of 5184 pixels at 96x54 (17
  // of 1296 here) with "step size underflow".
  const Scene s =
      loadScene(std::filesystem::path(BENDRAY_SOURCE_DIR) / "scenes/validation/kerr_disk.toml",
                {"render.width=48", "render.height=27", "spacetime.model=kerr",
                 "integrator.tolerance=2.5e-7", "integrator.segment_tolerance=0.0065"});
  CpuRenderer r(s);
  RenderOptions opt;
  opt.quiet = true;
  RenderStats stats;
  r.render(opt, &stats);
  EXPECT_EQ(stats.fates[static_cast<int>(Fate::NumericalFailure)], 0);
  EXPECT_GT(stats.fates[static_cast<int>(Fate::Hit)], 100);
}

TEST(CpuRenderer, ChordsNearTheDiskCutTheCurveInsteadOfShorteningSteps) {
  // Near geometry the step's dense output is cut into chords within the segment tolerance;
  // the integration itself never depends on the geometry. So a ray's steps up to its hit
  // are those of the same ray without geometry (bit for bit: the same states), whatever the
  // segment tolerance; tightening the tolerance 1000x costs queries, not steps; and the
  // hit points of the Kerr disk stay close to a tight reference's.
  const std::filesystem::path file =
      std::filesystem::path(BENDRAY_SOURCE_DIR) / "scenes/bench/kerr_disk.toml";
  const std::vector<std::string> common = {"render.width=32", "render.height=32",
                                           "integrator.tolerance=1e-6"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> o = common;
    o.insert(o.end(), extra.begin(), extra.end());
    return loadScene(file, o);
  };
  const double tight = 1e-5, loose = 1e-2;
  CpuRenderer tightR(with({"integrator.segment_tolerance=1e-5"}));
  CpuRenderer looseR(with({"integrator.segment_tolerance=1e-2"}));
  CpuRenderer refR(with({"integrator.tolerance=1e-12", "integrator.segment_tolerance=1e-7"}));
  TraceOptions bare = tightR.traceOptions();
  bare.intersector = nullptr;
  bare.recordPath = true;
  int hits = 0, missesChecked = 0;
  long stepsTight = 0, stepsLoose = 0, queriesTight = 0, queriesLoose = 0;
  double worst = 0;
  for (int j = 0; j < 32; ++j)
    for (int i = 0; i < 32; ++i) {
      const GeodesicState start = tightR.camera().ray(i + 0.5, j + 0.5);
      const TraceResult a = tightR.tracePixel(i + 0.5, j + 0.5, true);
      const TraceResult b = looseR.tracePixel(i + 0.5, j + 0.5, false);
      const TraceResult ref = refR.tracePixel(i + 0.5, j + 0.5, false);
      const TraceResult free = traceGeodesic(tightR.spacetime(), start, bare);
      if (a.fate != Fate::Hit) {
        // No geometry met: the same ray as without any.
        ASSERT_EQ(a.steps, free.steps) << i << "," << j;
        ASSERT_EQ(std::memcmp(&a.state, &free.state, sizeof(GeodesicState)), 0) << i << "," << j;
        ++missesChecked;
        continue;
      }
      ++hits;
      // Up to the hit, every accepted state is the geometry-free ray's.
      ASSERT_LE(a.steps, free.steps);
      for (int k = 0; k < a.steps; ++k)
        ASSERT_EQ(std::memcmp(&a.path[k], &free.path[k], sizeof(GeodesicState)), 0)
            << i << "," << j << " step " << k;
      ASSERT_EQ(b.fate, Fate::Hit) << i << "," << j;
      ASSERT_EQ(a.steps, b.steps) << "the segment tolerance changed the integration at " << i << ","
                                  << j;
      stepsTight += a.steps;
      stepsLoose += b.steps;
      queriesTight += a.segmentQueries;
      queriesLoose += b.segmentQueries;
      if (ref.fate == Fate::Hit) worst = std::max(worst, glm::length(a.hit.point - ref.hit.point));
    }
  EXPECT_GT(hits, 100);
  EXPECT_GT(missesChecked, 500);
  EXPECT_EQ(stepsTight, stepsLoose);
  EXPECT_GT(queriesTight, queriesLoose);
  std::printf(
      "hits %d: hit-point error at segment tolerance %g: %.3g (max); queries %ld vs %ld at %g\n",
      hits, tight, worst, queriesTight, queriesLoose, loose);
  // What remains is the integration error of dopri5 at 1e-6 accumulated from the camera at
  // r = 100 (measured 1.4e-4 M at most; the chords' share is below 1e-5 M).
  EXPECT_LT(worst, 3e-4);
}

namespace {

// Every primary ray of `renderer` traced by traceGeodesics (lockstep lanes where the
// spacetime allows) and one at a time by traceGeodesic: the same results bit for bit;
// and the rendered image's AOVs are those of the one-ray results. Returns the number of
// rays that hit geometry.
int expectLanesEqualOneRay(const CpuRenderer& renderer) {
  const Scene& s = renderer.scene();
  std::vector<GeodesicState> starts;
  for (int j = 0; j < s.render.height; ++j)
    for (int i = 0; i < s.render.width; ++i)
      starts.push_back(renderer.camera().ray(i + 0.5, j + 0.5));
  std::vector<TraceResult> lanes(starts.size());
  traceGeodesics(renderer.spacetime(), starts.data(), static_cast<int>(starts.size()),
                 renderer.traceOptions(), lanes.data());
  CpuRenderer copy(s);
  RenderOptions opt;
  opt.quiet = true;
  const Film film = copy.render(opt);
  int hits = 0;
  const auto same = [](const auto& a, const auto& b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  for (std::size_t k = 0; k < starts.size(); ++k) {
    const int i = static_cast<int>(k) % s.render.width, j = static_cast<int>(k) / s.render.width;
    const TraceResult one = traceGeodesic(renderer.spacetime(), starts[k], renderer.traceOptions());
    const TraceResult& lane = lanes[k];
    EXPECT_EQ(lane.fate, one.fate) << i << "," << j;
    EXPECT_EQ(lane.steps, one.steps) << i << "," << j;
    EXPECT_EQ(lane.rejectedSteps, one.rejectedSteps) << i << "," << j;
    EXPECT_EQ(lane.segmentQueries, one.segmentQueries) << i << "," << j;
    EXPECT_TRUE(same(lane.state, one.state)) << i << "," << j;
    EXPECT_TRUE(same(lane.hit.point, one.hit.point)) << i << "," << j;
    EXPECT_TRUE(same(lane.escapeDirection, one.escapeDirection)) << i << "," << j;
    EXPECT_TRUE(same(lane.constraintMax, one.constraintMax)) << i << "," << j;
    EXPECT_EQ(static_cast<int>(film.at(Aov::Fate, i, j)), static_cast<int>(one.fate))
        << i << "," << j;
    EXPECT_EQ(film.at(Aov::Steps, i, j), static_cast<float>(one.steps)) << i << "," << j;
    if (one.fate == Fate::Hit) {
      EXPECT_EQ(film.at(Aov::HitX, i, j), static_cast<float>(one.hit.point.x)) << i << "," << j;
      ++hits;
    }
    if (one.fate == Fate::Escaped) {
      EXPECT_EQ(film.at(Aov::EscapeX, i, j), static_cast<float>(one.escapeDirection.x))
          << i << "," << j;
    }
    EXPECT_EQ(film.at(Aov::Constraint, i, j), static_cast<float>(one.constraintMax))
        << i << "," << j;
  }
  return hits;
}

}  // namespace

TEST(CpuRenderer, LockstepLanesGiveTheOneRayImageBitForBit) {
  // The Gyoto comparison's frame (bench/kerr_disk at its settings), at 40 x 40.
  const std::filesystem::path file =
      std::filesystem::path(BENDRAY_SOURCE_DIR) / "scenes/bench/kerr_disk.toml";
  const CpuRenderer disk(loadScene(file, {"render.width=40", "render.height=40",
                                          "integrator.tolerance=1e-6", "render.accuracy=0.001"}));
  ASSERT_TRUE(kerrLanesSupported(disk.spacetime()));
  EXPECT_GT(expectLanesEqualOneRay(disk), 200);
  // Geometry close to the hole (a disk from 2.4 M, a sphere, a plane 3 M below), where
  // rays end on hits, captures and escapes next to each other in the lanes; and spin 0
  // (the Schwarzschild term).
  for (const double spin : {0.9, 0.0}) {
    Scene s = diskAndSphereNearHole(36, 24, spin, dvec3(4, 1, 3));
    ObjectSpec plane;
    plane.type = ObjectKind::Plane;
    plane.point = dvec3(0, -3, 0);
    plane.normal = dvec3(0, 1, 0);
    s.objects.push_back(plane);
    const CpuRenderer near(s);
    ASSERT_TRUE(kerrLanesSupported(near.spacetime()));
    EXPECT_GT(expectLanesEqualOneRay(near), 200) << "spin " << spin;
  }
}
