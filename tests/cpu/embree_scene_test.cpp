// EmbreeScene against analytic geometry: exact hits on spheres, planes and disks, the SDF
// disk against the thin disk, a tessellated sphere against the exact one within its
// tessellation error, instancing (hits and memory), and nearGeometry.
#include "cpu/embree_scene.h"

#include "core/error.h"

#include <shared/primitives.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace bendray {
namespace {

namespace fs = std::filesystem;

class EmbreeSceneTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { EmbreeScene::enableFlushToZero(); }

  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("bendray_embree_scene_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

// A unit icosphere: the icosahedron with every triangle split in four `levels` times,
// new vertices pushed to the unit sphere. 20 * 4^levels triangles, counter-clockwise
// seen from outside.
struct Icosphere {
  std::vector<dvec3> vertices;
  std::vector<glm::uvec3> triangles;
};

Icosphere makeIcosphere(int levels) {
  const double g = (1 + std::sqrt(5.0)) / 2;
  Icosphere s;
  for (const dvec3& v : {dvec3(-1, g, 0), dvec3(1, g, 0), dvec3(-1, -g, 0), dvec3(1, -g, 0),
                         dvec3(0, -1, g), dvec3(0, 1, g), dvec3(0, -1, -g), dvec3(0, 1, -g),
                         dvec3(g, 0, -1), dvec3(g, 0, 1), dvec3(-g, 0, -1), dvec3(-g, 0, 1)})
    s.vertices.push_back(glm::normalize(v));
  s.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<unsigned, unsigned>, unsigned> midpoints;
    const auto midpoint = [&](unsigned a, unsigned b) {
      const auto key = std::minmax(a, b);
      const auto it = midpoints.find(key);
      if (it != midpoints.end()) return it->second;
      s.vertices.push_back(glm::normalize(s.vertices[a] + s.vertices[b]));
      const auto index = static_cast<unsigned>(s.vertices.size() - 1);
      midpoints.emplace(key, index);
      return index;
    };
    std::vector<glm::uvec3> finer;
    for (const glm::uvec3& t : s.triangles) {
      const unsigned ab = midpoint(t.x, t.y), bc = midpoint(t.y, t.z), ca = midpoint(t.z, t.x);
      finer.insert(finer.end(), {{t.x, ab, ca}, {t.y, bc, ab}, {t.z, ca, bc}, {ab, bc, ca}});
    }
    s.triangles = std::move(finer);
  }
  return s;
}

// Largest angular circumradius of the icosphere's triangles: the face plane is at most
// 1 - cos(that) below the unit sphere (the deepest point is the circumcentre, deeper
// than an edge's midpoint).
double maxCircumAngle(const Icosphere& s) {
  double worst = 0;
  for (const glm::uvec3& t : s.triangles) {
    const dvec3 a = s.vertices[t.x], b = s.vertices[t.y], c = s.vertices[t.z];
    const dvec3 axis = glm::normalize(glm::cross(b - a, c - a));
    worst = std::max(worst, std::acos(std::clamp(glm::dot(axis, a), -1.0, 1.0)));
  }
  return worst;
}

double maxEdgeAngle(const Icosphere& s) {
  double worst = 0;
  for (const glm::uvec3& t : s.triangles)
    for (int e = 0; e < 3; ++e)
      worst = std::max(
          worst,
          std::acos(std::clamp(glm::dot(s.vertices[t[e]], s.vertices[t[(e + 1) % 3]]), -1.0, 1.0)));
  return worst;
}

void writeObj(const fs::path& file, const Icosphere& s, bool withNormals) {
  std::ofstream out(file);
  out.precision(17);
  for (const dvec3& v : s.vertices) out << "v " << v.x << ' ' << v.y << ' ' << v.z << '\n';
  if (withNormals)
    for (const dvec3& v : s.vertices) out << "vn " << v.x << ' ' << v.y << ' ' << v.z << '\n';
  for (const glm::uvec3& t : s.triangles) {
    out << 'f';
    for (int c = 0; c < 3; ++c) {
      out << ' ' << t[c] + 1;
      if (withNormals) out << "//" << t[c] + 1;
    }
    out << '\n';
  }
}

ObjectSpec sphereSpec(const dvec3& center, double radius) {
  ObjectSpec o;
  o.type = ObjectKind::Sphere;
  o.center = center;
  o.radius = radius;
  return o;
}

ObjectSpec planeSpec(const dvec3& point, const dvec3& normal) {
  ObjectSpec o;
  o.type = ObjectKind::Plane;
  o.point = point;
  o.normal = normal;
  return o;
}

ObjectSpec diskSpec(int around, double inner, double outer, DiskShape shape, double thickness) {
  ObjectSpec o;
  o.type = ObjectKind::Disk;
  o.around = around;
  o.inner = inner;
  o.outer = outer;
  o.shape = shape;
  o.thickness = thickness;
  return o;
}

dvec3 randomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  return glm::normalize(dvec3(normal(rng), normal(rng), normal(rng)));
}

// Resident set size of this process, bytes (/proc/self/statm, second field in pages).
double residentBytes() {
  std::ifstream statm("/proc/self/statm");
  long sizePages = 0, residentPages = 0;
  statm >> sizePages >> residentPages;
  return static_cast<double>(residentPages) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

TEST_F(EmbreeSceneTest, SphereAndPlaneHitAtAnalyticPoints) {
  Scene scene;
  const dvec3 center(1, 2, 3);
  const double radius = 2;
  scene.objects = {planeSpec(dvec3(0, -5, 0), dvec3(0, 1, 0)), sphereSpec(center, radius)};
  const EmbreeScene es(scene);

  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uniform(0, 1);
  for (int i = 0; i < 200; ++i) {
    // A surface point p with outward normal n and an origin on n's side: the ray from
    // there toward p enters the (convex) sphere at p.
    const dvec3 n = randomUnit(rng);
    const dvec3 p = center + radius * n;
    dvec3 w = randomUnit(rng);
    if (glm::dot(w, n) < 0.2) w = glm::normalize(w + 1.5 * n);
    const double distance = 1 + 9 * uniform(rng);
    if (p.y + distance * w.y < -4.9) continue;  // keep the origin above the plane
    const dvec3 origin = p + distance * w;
    const dvec3 dir = -w;
    SegmentHit hit;
    ASSERT_TRUE(es.intersectSegment(origin, origin + (distance + 0.5) * dir, hit)) << i;
    EXPECT_EQ(hit.object, 1);
    EXPECT_NEAR(hit.t, distance, 1e-5 * distance);
    EXPECT_NEAR(glm::length(hit.point - p), 0.0, 1e-5 * radius);
    EXPECT_NEAR(glm::length(hit.normal), 1.0, 1e-12);
    EXPECT_GT(glm::dot(hit.normal, n), 1 - 1e-9);

    // Stopping short of the surface: no hit.
    EXPECT_FALSE(es.intersectSegment(origin, origin + (distance - 1e-3) * dir, hit)) << i;
  }

  // The plane y = -5, from above and from below: the normal as stored (+y) both times.
  for (int i = 0; i < 100; ++i) {
    const dvec3 p(20 * uniform(rng) - 10 + 40, -5, 20 * uniform(rng) - 10);
    const dvec3 w =
        glm::normalize(dvec3(uniform(rng) - 0.5, i % 2 ? 1.0 : -1.0, uniform(rng) - 0.5));
    const double distance = 0.5 + 20 * uniform(rng);
    const dvec3 origin = p + distance * w;
    SegmentHit hit;
    ASSERT_TRUE(es.intersectRay(origin, -w, kInfinity, hit));
    EXPECT_EQ(hit.object, 0);
    EXPECT_NEAR(hit.t, distance, 1e-5 * distance);
    EXPECT_NEAR(hit.point.y, -5.0, 1e-9);
    EXPECT_NEAR(glm::length(hit.point - p), 0.0, 1e-5 * distance);
    EXPECT_EQ(hit.normal, dvec3(0, 1, 0));
    EXPECT_FALSE(es.intersectRay(origin, -w, distance * (1 - 1e-6), hit));
  }
}

TEST_F(EmbreeSceneTest, SegmentFromInsideTheSphereHitsItsFarSide) {
  Scene scene;
  const dvec3 center(-3, 0.5, 7);
  scene.objects = {sphereSpec(center, 1.5)};
  const EmbreeScene es(scene);
  std::mt19937_64 rng(3);
  for (int i = 0; i < 50; ++i) {
    const dvec3 d = randomUnit(rng);
    const dvec3 a = center + 0.3 * randomUnit(rng);
    // |a + t d - c| = r for the root t > 0.
    const dvec3 oc = a - center;
    const double b = glm::dot(oc, d);
    const double expected = -b + std::sqrt(b * b - glm::dot(oc, oc) + 1.5 * 1.5);
    SegmentHit hit;
    ASSERT_TRUE(es.intersectSegment(a, a + 4.0 * d, hit));
    EXPECT_EQ(hit.object, 0);
    EXPECT_NEAR(hit.t, expected, 1e-9);
    EXPECT_NEAR(glm::length(hit.point - center), 1.5, 1e-9);
    // Outward, as stored: it points along the ray here.
    EXPECT_GT(glm::dot(hit.normal, d), 0);
    EXPECT_FALSE(es.intersectSegment(a, a + 0.9 * expected * d, hit));
  }
}

// Float traversal, double answers: a short chord 1e4 from the origin still hits where
// the double-precision sphere is (float alone would be off by ~1e-3 here).
TEST_F(EmbreeSceneTest, ShortSegmentFarFromTheOriginIsExact) {
  Scene scene;
  const dvec3 center(1e4, -2e3, 5e3);
  scene.objects = {sphereSpec(center, 1.0)};
  const EmbreeScene es(scene);
  const dvec3 n = glm::normalize(dvec3(-1, 0.3, 0.2));
  const dvec3 surface = center + n;
  const dvec3 a = surface + 1.234567e-3 * n;
  SegmentHit hit;
  ASSERT_TRUE(es.intersectSegment(a, a - 2e-3 * n, hit));
  EXPECT_NEAR(hit.t, 1.234567e-3, 1e-10);
  EXPECT_NEAR(glm::length(hit.point - surface), 0.0, 1e-10);
  EXPECT_FALSE(es.intersectSegment(a, a - 1.2e-3 * n, hit));
}

TEST_F(EmbreeSceneTest, ThinDiskHitsInsideTheAnnulusOnly) {
  Scene scene;
  MassSpec mass;
  mass.position = dvec3(3, -1, 2);
  mass.axis = glm::normalize(dvec3(1, 2, 0.5));
  scene.spacetime.masses = {MassSpec{}, mass};
  const double inner = 6, outer = 20;
  scene.objects = {sphereSpec(dvec3(0, 100, 0), 1), diskSpec(1, inner, outer, DiskShape::Thin, 0)};
  const EmbreeScene es(scene);
  const Frame frame = Frame::fromAxis(mass.axis);

  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> uniform(0, 1);
  for (int i = 0; i < 300; ++i) {
    const double phi = 2 * kPi * uniform(rng);
    const dvec3 radial = frame.toWorld(dvec3(std::cos(phi), std::sin(phi), 0));
    const double rho = i % 3 == 0   ? inner * uniform(rng) * 0.999            // in the hole
                       : i % 3 == 1 ? inner + (outer - inner) * uniform(rng)  // on the disk
                                    : outer * (1.001 + uniform(rng));         // beyond it
    const dvec3 p = mass.position + rho * radial;
    // From either side, at least 10 degrees off the plane.
    dvec3 w = randomUnit(rng);
    if (std::abs(glm::dot(w, mass.axis)) < 0.2)
      w = glm::normalize(w + (i % 2 ? 0.5 : -0.5) * mass.axis);
    const double distance = 5 + 10 * uniform(rng);
    const dvec3 origin = p + distance * w;
    SegmentHit hit;
    const bool hitIt = es.intersectSegment(origin, origin - 2 * distance * w, hit);
    if (i % 3 != 1) {
      EXPECT_FALSE(hitIt && hit.object == 1) << "rho " << rho;
      continue;
    }
    ASSERT_TRUE(hitIt) << "rho " << rho;
    EXPECT_EQ(hit.object, 1);
    EXPECT_NEAR(hit.t, distance, 1e-9 * distance);
    EXPECT_NEAR(glm::length(hit.point - p), 0.0, 1e-9 * distance);
    EXPECT_NEAR(glm::length(hit.normal - mass.axis), 0.0, 1e-12);  // as stored, either side
  }
}

TEST_F(EmbreeSceneTest, SdfDiskAgreesWithThinDiskWithinItsThickness) {
  Scene thinScene, sdfScene;
  MassSpec mass;
  mass.position = dvec3(-2, 1, 4);
  mass.axis = glm::normalize(dvec3(0.2, 1, -0.4));
  thinScene.spacetime.masses = sdfScene.spacetime.masses = {mass};
  const double inner = 3, outer = 10, thickness = 0.2, half = thickness / 2;
  thinScene.objects = {diskSpec(0, inner, outer, DiskShape::Thin, 0)};
  sdfScene.objects = {diskSpec(0, inner, outer, DiskShape::Sdf, thickness)};
  const EmbreeScene thin(thinScene), sdf(sdfScene);
  const Frame frame = Frame::fromAxis(mass.axis);
  const double tolerance = shared::kSdfTolerance * outer;

  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uniform(0, 1);
  int hits = 0;
  for (int i = 0; i < 300; ++i) {
    const double phi = 2 * kPi * uniform(rng);
    const double rho = inner + 0.5 + (outer - inner - 1.5) * uniform(rng);
    const dvec3 p =
        mass.position + frame.toWorld(dvec3(rho * std::cos(phi), rho * std::sin(phi), 0));
    dvec3 w = randomUnit(rng);
    if (std::abs(glm::dot(w, mass.axis)) < 0.5)
      w = glm::normalize(w + (i % 2 ? 1.0 : -1.0) * mass.axis);
    const double distance = 4 + 4 * uniform(rng);
    const dvec3 origin = p + distance * w;
    SegmentHit hitThin, hitSdf;
    ASSERT_TRUE(thin.intersectSegment(origin, origin - 2 * distance * w, hitThin));
    ASSERT_TRUE(sdf.intersectSegment(origin, origin - 2 * distance * w, hitSdf)) << i;
    ++hits;
    // The SDF disk's face sits half the thickness in front of the midplane.
    const double cosine = std::abs(glm::dot(w, mass.axis));
    EXPECT_NEAR(hitThin.t - hitSdf.t, half / cosine, 2 * tolerance / cosine + 1e-9);
    const double height = glm::dot(hitSdf.point - mass.position, mass.axis);
    EXPECT_NEAR(std::abs(height), half, 2 * tolerance);
    EXPECT_LE(glm::length(hitSdf.point - hitThin.point), thickness / cosine);
    // The face's normal, the side facing the ray.
    EXPECT_NEAR(glm::dot(hitSdf.normal, mass.axis), height > 0 ? 1.0 : -1.0, 1e-12);
  }
  EXPECT_EQ(hits, 300);

  // The outer rim (the ball) along the midplane, and the inner wall (the cylinder) from
  // the centre; a ray leaving from inside the slab exits through the face.
  const dvec3 radial = frame.toWorld(dvec3(1, 0, 0));
  SegmentHit hit;
  const dvec3 outside = mass.position + 15.0 * radial;
  ASSERT_TRUE(sdf.intersectSegment(outside, mass.position, hit));
  EXPECT_NEAR(hit.t, 15 - outer, 2 * tolerance);
  EXPECT_NEAR(glm::dot(hit.normal, radial), 1.0, 1e-9);
  ASSERT_TRUE(sdf.intersectSegment(mass.position, outside, hit));
  EXPECT_NEAR(hit.t, inner, 2 * tolerance);
  EXPECT_NEAR(glm::dot(hit.normal, radial), -1.0, 1e-9);
  const dvec3 within = mass.position + 6.0 * radial;
  ASSERT_TRUE(sdf.intersectSegment(within, within + mass.axis, hit));
  EXPECT_NEAR(hit.t, half, 2 * tolerance);
  EXPECT_NEAR(glm::dot(hit.normal, mass.axis), 1.0, 1e-9);
  // Inside the hole along the axis: nothing (no false surface on the axis).
  EXPECT_FALSE(sdf.intersectSegment(mass.position - mass.axis, mass.position + mass.axis, hit));
  // A segment that ends before the face does not reach it.
  EXPECT_FALSE(sdf.intersectSegment(within + mass.axis, within + (half + 1e-3) * mass.axis, hit));
}

TEST_F(EmbreeSceneTest, TessellatedSphereWithinTessellationErrorOfAnalyticSphere) {
  const Icosphere ico = makeIcosphere(4);  // 5120 triangles
  ASSERT_EQ(ico.triangles.size(), 5120u);
  writeObj(dir_ / "ico_normals.obj", ico, true);
  writeObj(dir_ / "ico_flat.obj", ico, false);
  const dvec3 center(0.5, -1, 2);
  const double radius = 2;
  // Deepest point of a face below the sphere; the edge sagitta r (1 - cos(edge / 2)) is
  // smaller than this (a face's circumcentre is deeper than its edges' midpoints).
  const double circum = maxCircumAngle(ico);
  const double depth = radius * (1 - std::cos(circum));
  EXPECT_GT(depth, radius * (1 - std::cos(maxEdgeAngle(ico) / 2)));

  Scene analyticScene, meshScene, flatScene;
  analyticScene.objects = {sphereSpec(center, radius)};
  ObjectSpec mesh;
  mesh.type = ObjectKind::Mesh;
  mesh.path = dir_ / "ico_normals.obj";
  mesh.transform = glm::scale(glm::translate(dmat4(1.0), center), dvec3(radius));
  meshScene.objects = {sphereSpec(dvec3(50, 0, 0), 1), mesh};
  mesh.path = dir_ / "ico_flat.obj";
  flatScene.objects = {mesh};
  const EmbreeScene analytic(analyticScene), smooth(meshScene), flat(flatScene);
  EXPECT_EQ(smooth.triangleCount(), 5120u);

  std::mt19937_64 rng(13);
  double worstGap = 0;
  for (int i = 0; i < 2000; ++i) {
    // Head-on rays (aimed at the centre): the gap along the ray is the radial gap.
    const dvec3 w = randomUnit(rng);
    const dvec3 origin = center + 6.0 * w;
    SegmentHit exact, smoothHit, flatHit;
    ASSERT_TRUE(analytic.intersectSegment(origin, center, exact));
    ASSERT_TRUE(smooth.intersectSegment(origin, center, smoothHit));
    ASSERT_TRUE(flat.intersectSegment(origin, center, flatHit));
    EXPECT_EQ(smoothHit.object, 1);
    EXPECT_EQ(flatHit.object, 0);
    const double gap = smoothHit.t - exact.t;
    worstGap = std::max(worstGap, gap);
    EXPECT_GE(gap, -1e-6);  // the polyhedron is inscribed
    EXPECT_LE(gap, depth + 1e-6);
    EXPECT_NEAR(flatHit.t, smoothHit.t, 1e-9);
    // Shading normals interpolate the sphere's normals: within a face's angular size;
    // flat ones are the face normal, further off but outward.
    EXPECT_NEAR(glm::length(smoothHit.normal), 1.0, 1e-9);
    EXPECT_NEAR(glm::length(flatHit.normal), 1.0, 1e-9);
    // For this unit icosphere the vertex normals are the vertices, so the interpolated
    // normal points at the flat hit point, which lies on the head-on ray: the exact normal.
    EXPECT_GT(glm::dot(smoothHit.normal, exact.normal), 1 - 1e-6);
    EXPECT_GT(glm::dot(flatHit.normal, exact.normal), std::cos(circum) - 1e-9);
  }
  EXPECT_GT(worstGap, 0.3 * depth);  // the test sees the tessellation at all

  // A mirroring transform keeps normals outward (M^-T n, not the flipped winding), for
  // geometric and for shading normals.
  for (const char* file : {"ico_flat.obj", "ico_normals.obj"}) {
    Scene mirrored;
    mesh.path = dir_ / file;
    mesh.transform = glm::scale(glm::translate(dmat4(1.0), center), dvec3(-radius, radius, radius));
    mirrored.objects = {mesh};
    const EmbreeScene mirror(mirrored);
    for (int i = 0; i < 50; ++i) {
      const dvec3 w = randomUnit(rng);
      SegmentHit hit;
      ASSERT_TRUE(mirror.intersectSegment(center + 6.0 * w, center, hit));
      EXPECT_GT(glm::dot(hit.normal, w), 0.99) << file;
    }
  }
  EXPECT_NEAR(smooth.bounds().lower.x, center.x - radius, 1e-5);
  EXPECT_NEAR(smooth.bounds().upper.x, 51.0, 1e-12);
}

TEST_F(EmbreeSceneTest, ThousandInstancesShareOneMesh) {
  const Icosphere ico = makeIcosphere(5);  // 20480 triangles, 10242 vertices
  writeObj(dir_ / "ico.obj", ico, true);
  ObjectSpec instances;
  instances.type = ObjectKind::Instances;
  instances.path = dir_ / "ico.obj";
  const double radius = 1.5, spacing = 5;
  std::vector<dvec3> centers;
  for (int i = 0; i < 1000; ++i) {
    const dvec3 c(spacing * (i % 10), spacing * ((i / 10) % 10), spacing * (i / 100));
    centers.push_back(c);
    dmat4 m = glm::translate(dmat4(1.0), c);
    m = glm::rotate(m, 0.37 * i, glm::normalize(dvec3(1, 2, 3)));
    instances.instances.push_back(glm::scale(m, dvec3(radius)));
  }
  Scene scene;
  scene.objects = {sphereSpec(dvec3(-100, 0, 0), 1), instances};

  // Warm up what Embree and oneTBB set up once per process (threads, allocator arenas),
  // then measure a one-instance scene and the 1000-instance scene, each with its own
  // device, the first kept alive so the second cannot reuse its memory.
  Scene one;
  one.objects = {scene.objects[1]};
  one.objects[0].instances.resize(1);
  { const EmbreeScene warmUp(one); }
  const double before = residentBytes();
  const EmbreeScene single(one);
  const double singleGrowth = residentBytes() - before;
  const EmbreeScene es(scene);
  const double growth = residentBytes() - before - singleGrowth;
  // One copy of the mesh is at least its indices and vertices in float; 1000 copies
  // (without BVHs) would be 1000 times that.
  const double oneCopy = 20480.0 * 12 + 10242.0 * 12;
  std::printf(
      "[ memory ] 20480-triangle mesh: 1 instance RSS +%.1f MiB, 1000 instances +%.1f MiB "
      "(1000 copies >= %.0f MiB)\n",
      singleGrowth / (1 << 20), growth / (1 << 20), 1000 * oneCopy / (1 << 20));
  RecordProperty("instances_rss_growth_bytes", std::to_string(static_cast<long long>(growth)));
#if defined(__SANITIZE_ADDRESS__)
  // ASan's redzones, shadow memory and free-list quarantine make RSS no measure of the
  // scene's own memory (docs/stability.md); the rest of the test still runs.
  const bool measured = false;
#else
  const bool measured = true;
#endif
  if (measured) {
    EXPECT_LT(growth, 0.05 * 1000 * oneCopy);
    // What the 999 more instances cost: under 4 KiB each.
    EXPECT_LT(growth - singleGrowth, 1000 * 4096.0);
  }
  EXPECT_EQ(es.triangleCount(), 1000u * 20480u);

  const double depth = radius * (1 - std::cos(maxCircumAngle(ico)));
  for (int k : {0, 137, 500, 999}) {
    // From the gap below instance k (no other sphere reaches there), straight up +z.
    const dvec3 origin = centers[k] - dvec3(0, 0, spacing / 2);
    SegmentHit hit;
    ASSERT_TRUE(es.intersectSegment(origin, origin + dvec3(0, 0, spacing), hit)) << k;
    EXPECT_EQ(hit.object, 1);
    EXPECT_GE(hit.t, spacing / 2 - radius - 1e-6);
    EXPECT_LE(hit.t, spacing / 2 - radius + depth + 1e-6);
    EXPECT_NEAR(glm::length(hit.point - centers[k]), radius, depth + 1e-6);
    EXPECT_NEAR(glm::length(hit.normal), 1.0, 1e-9);
    EXPECT_GT(glm::dot(hit.normal, dvec3(0, 0, -1)), 0.999);  // rotated back to world
    EXPECT_GE(hit.primitive, 0);
    EXPECT_LT(hit.primitive, 20480);
  }
  // Between the spheres of the grid nothing is hit. The nearest four surfaces are
  // sqrt(2) * 2.5 - 1.5 = 2.04 away; rotated instances have loose boxes (up to
  // 1.5 sqrt(3) = 2.6 from the centre), so the bounding spheres decide.
  const dvec3 gap = centers[555] + dvec3(spacing / 2, spacing / 2, 0) - dvec3(0, 0, 0.5);
  SegmentHit hit;
  EXPECT_FALSE(es.intersectSegment(gap, gap + dvec3(0, 0, 1), hit));
  EXPECT_FALSE(es.nearGeometry(gap, gap + dvec3(0, 0, 1), 1.9));
  EXPECT_TRUE(es.nearGeometry(gap, gap + dvec3(0, 0, 1), 2.1));

  // Conservative over the whole grid: a segment nearGeometry rules out hits nothing, and
  // one that hits an instance is near it.
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> uniform(-3, 48);
  int ruledOut = 0, hits = 0;
  for (int i = 0; i < 20000; ++i) {
    const dvec3 a(uniform(rng), uniform(rng), uniform(rng));
    const dvec3 b = a + 0.5 * randomUnit(rng);
    const bool near = es.nearGeometry(a, b, 0.01);
    const bool hitIt = es.intersectSegment(a, b, hit);
    ruledOut += !near;
    hits += hitIt;
    EXPECT_TRUE(near || !hitIt) << i;
  }
  EXPECT_GT(ruledOut, 5000);
  EXPECT_GT(hits, 500);
}

TEST_F(EmbreeSceneTest, NearGeometryIsFalseFarAndTrueNearEachKind) {
  const Icosphere ico = makeIcosphere(2);
  writeObj(dir_ / "ico.obj", ico, false);
  Scene scene;
  MassSpec mass;
  mass.position = dvec3(0, 0, 0);
  mass.axis = dvec3(0, 1, 0);
  scene.spacetime.masses = {mass};
  ObjectSpec mesh;
  mesh.type = ObjectKind::Mesh;
  mesh.path = dir_ / "ico.obj";
  mesh.transform = glm::translate(dmat4(1.0), dvec3(0, 0, 40));  // unit sphere at z = 40
  scene.objects = {sphereSpec(dvec3(30, 0, 0), 2), planeSpec(dvec3(0, -50, 0), dvec3(0, 1, 0)),
                   diskSpec(0, 6, 20, DiskShape::Thin, 0), mesh};
  const EmbreeScene es(scene);

  // Far from everything (the segment's box overlaps no object's).
  EXPECT_FALSE(es.nearGeometry(dvec3(-30, 10, -30), dvec3(-29, 11, -30), 1.0));
  // The sphere: a segment 0.5 from its surface (its box overlaps the sphere's box at
  // either margin; the exact distance decides).
  const dvec3 s0(30, 0, 2.5), s1(31, 0, 2.5);
  EXPECT_TRUE(es.nearGeometry(s0, s1, 0.6));
  EXPECT_FALSE(es.nearGeometry(s0, s1, 0.4));
  // The plane: 0.5 above it, and a segment crossing it.
  EXPECT_TRUE(es.nearGeometry(dvec3(-80, -49.5, 90), dvec3(-79, -49.5, 91), 0.6));
  EXPECT_FALSE(es.nearGeometry(dvec3(-80, -49.5, 90), dvec3(-79, -49.5, 91), 0.4));
  EXPECT_TRUE(es.nearGeometry(dvec3(-80, -49, 90), dvec3(-80, -51, 90), 0.0));
  // The disk: 0.5 above its plane over the annulus.
  EXPECT_TRUE(es.nearGeometry(dvec3(10, 0.5, 0), dvec3(11, 0.5, 0), 0.6));
  EXPECT_FALSE(es.nearGeometry(dvec3(10, 0.5, 0), dvec3(11, 0.5, 0), 0.4));
  // The mesh: 0.5 outside its box.
  EXPECT_TRUE(es.nearGeometry(dvec3(0, 0, 41.5), dvec3(0, 0.2, 41.6), 0.6));
  EXPECT_FALSE(es.nearGeometry(dvec3(0, 0, 41.5), dvec3(0, 0.2, 41.6), 0.4));
  // Whatever nearGeometry rules out is indeed not hit.
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> uniform(-60, 60);
  int ruledOut = 0;
  for (int i = 0; i < 20000; ++i) {
    const dvec3 a(uniform(rng), uniform(rng), uniform(rng));
    const dvec3 b = a + 3.0 * randomUnit(rng);
    SegmentHit hit;
    if (!es.nearGeometry(a, b, 0.01)) {
      ++ruledOut;
      EXPECT_FALSE(es.intersectSegment(a, b, hit)) << i;
    }
  }
  EXPECT_GT(ruledOut, 10000);

  // Bounds hold every finite object (the plane excluded), triangles count the mesh.
  EXPECT_NEAR(es.bounds().lower.x, -20, 1e-9);
  EXPECT_NEAR(es.bounds().upper.x, 32, 1e-9);
  EXPECT_NEAR(es.bounds().upper.z, 41, 1e-6);
  EXPECT_NEAR(es.bounds().lower.y, -2, 1e-6);
  EXPECT_EQ(es.triangleCount(), 320u);
}

// Scenes come validated from the loader (tests/loader); what the renderer still reports
// as bad input is what only reading the files shows.
TEST_F(EmbreeSceneTest, UnreadableMeshIsAnInputError) {
  Scene scene;
  ObjectSpec mesh;
  mesh.type = ObjectKind::Mesh;
  mesh.path = dir_ / "missing.obj";
  scene.objects = {mesh};
  EXPECT_THROW(EmbreeScene{scene}, InputError);
}

}  // namespace
}  // namespace bendray
