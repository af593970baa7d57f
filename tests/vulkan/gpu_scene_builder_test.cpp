// The GPU scene builder (src/vulkan/gpu_scene_builder.h) on the host alone: what it packs
// for the kernels, member by member, with no Vulkan device.
#include "vulkan/gpu_scene_builder.h"
#include "loader/scene_loader.h"
#include "render/influence.h"
#include "render/render_setup.h"
#include "spacetime/orbits.h"
#include "vulkan/bvh_builder.h"
#include "vulkan_test_util.h"

#include <shared/gpu_scene.h>
#include <shared/primitives.h>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace bendray {
namespace {

// A Kerr hole off the origin with a tilted spin axis, each analytic primitive, a checker
// sky and a light; coordinates that no float holds exactly.
constexpr const char* kKerrScene = R"(
[render]
width = 40
height = 30
samples = 3
seed = 78187493520

[camera]
position = [0.1, 2.3, -30.7]
look_at = [0, 0, 0]
up = [0, 1, 0]
fov = 50

[spacetime]
model = "kerr"

[[spacetime.masses]]
position = [0.123456789012345, -0.0987654321, 0.2]
mass = 1.1
spin = 0.7
axis = [0.3, 1, 0.2]

[integrator]
method = "dopri5"
tolerance = 1e-9

[background]
type = "checker"
color = [0.1, 0.2, 0.3]
color2 = [0.5, 0.6, 0.7]
size = 12
intensity = 2

[[materials]]
name = "hot"
type = "emissive"
color = [1.0, 0.6, 0.2]
emission = 3

[[materials]]
name = "white"
type = "diffuse"
color = [0.8, 0.8, 0.8]

[[lights]]
type = "point"
position = [10, 15, -20]
intensity = 600

[[objects]]
type = "sphere"
center = [9, 1, 4]
radius = 1.5
material = "white"

[[objects]]
type = "plane"
point = [0, -20, 0]
normal = [0, 2, 0]
material = "white"

[[objects]]
type = "disk"
around = 0
inner = 4
outer = 12
material = "hot"

[[objects]]
type = "disk"
around = 0
inner = 13
outer = 15
shape = "sdf"
thickness = 0.4
material = "hot"
)";

std::string triangleMesh() { return test::sourceDir() + "/tests/fuzz/data/tri.obj"; }

// The double a hi/lo float pair stands for (gpu_scene.h).
double hiLo(float hi, float lo) { return static_cast<double>(hi) + static_cast<double>(lo); }

// hi + lo holds x to 48 significant bits: a relative error below 2^-48 (gpu_scene.h).
void expectHiLo(float hi, float lo, double x, const char* what) {
  EXPECT_EQ(hi, static_cast<float>(x)) << what;
  EXPECT_LE(std::abs(hiLo(hi, lo) - x), 0x1p-48 * std::abs(x)) << what;
}

TEST(GpuSceneBuilder, MassesHoldCentreSpinCaptureAndHorizonInNamedMembers) {
  const RenderSetup setup = makeRenderSetup(parseScene(kKerrScene, "kerr.toml"));
  const GpuScene g = buildGpuScene(setup);
  const std::vector<MassTerm>& terms = setup.spacetime->masses();
  ASSERT_EQ(terms.size(), 1u);
  ASSERT_EQ(g.masses.size(), 1u);
  const gpu::GpuMass& m = g.masses[0];
  const MassTerm& t = terms[0];
  for (int k = 0; k < 3; ++k) {
    expectHiLo(m.centerHi[k], m.centerLo[k], t.center[k], "centre");
    // Far closer than float: a centre of 0.12 held to 1e-15.
    EXPECT_NEAR(hiLo(m.centerHi[k], m.centerLo[k]), t.center[k], 1e-15);
  }
  expectHiLo(m.massHi, m.massLo, 1.1, "mass");
  expectHiLo(m.spinHi, m.spinLo, 0.7 * 1.1, "a = spin * mass");
  ASSERT_GT(t.captureRadius, 0);
  expectHiLo(m.captureHi, m.captureLo, t.captureRadius, "capture radius");
  EXPECT_EQ(m.horizonRadius, static_cast<float>(horizonRadius(1.1, 0.7)));
  EXPECT_NEAR(m.horizonRadius, 1.1 * (1 + std::sqrt(1 - 0.49)), 1e-6);
  EXPECT_EQ(m.bodyRadius, 0.0f);
  EXPECT_EQ(m.object, -1);
  // The frame's third column is the unit spin axis.
  const dvec3 axis = glm::normalize(dvec3(0.3, 1, 0.2));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(hiLo(m.frameHi[2][k], m.frameLo[2][k]), axis[k], 1e-15);
  // The influence radius is the render layer's, the one the profile reports.
  const std::vector<double> radii =
      sceneInfluenceRadii(setup.scene, *setup.spacetime, setup.camera->pixelAngle());
  ASSERT_EQ(g.influenceRadii.size(), 1u);
  EXPECT_EQ(g.influenceRadii[0], radii[0]);
  EXPECT_EQ(m.influenceRadius, static_cast<float>(radii[0]));
  EXPECT_EQ(g.params.massCount, 1);
  EXPECT_EQ(g.params.model, BR_MODEL_KERR_SCHILD);
}

TEST(GpuSceneBuilder, PrimitivesAreThePrimitivesInSceneOrder) {
  const GpuScene g = buildGpuScene(makeRenderSetup(parseScene(kKerrScene, "kerr.toml")));
  ASSERT_EQ(g.primitives.size(), 4u);
  EXPECT_EQ(g.params.primitiveCount, 4);
  const gpu::GpuPrimitive &sphere = g.primitives[0], &plane = g.primitives[1];
  const gpu::GpuPrimitive &thin = g.primitives[2], &sdf = g.primitives[3];
  EXPECT_EQ(sphere.kind, BR_PRIM_SPHERE);
  EXPECT_EQ(sphere.center, gpu::vec3(9, 1, 4));
  EXPECT_EQ(sphere.radius, 1.5f);
  EXPECT_EQ(sphere.material, 1);
  EXPECT_EQ(plane.kind, BR_PRIM_PLANE);
  EXPECT_EQ(plane.center, gpu::vec3(0, -20, 0));
  EXPECT_EQ(plane.axis, gpu::vec3(0, 1, 0));  // the normal, made unit
  EXPECT_EQ(thin.kind, BR_PRIM_THIN_DISK);
  EXPECT_EQ(sdf.kind, BR_PRIM_SDF_DISK);
  const gpu::vec3 axis(glm::normalize(dvec3(0.3, 1, 0.2)));
  for (const gpu::GpuPrimitive* disk : {&thin, &sdf}) {
    EXPECT_EQ(disk->center, gpu::vec3(gpu::vec3(dvec3(0.123456789012345, -0.0987654321, 0.2))));
    EXPECT_NEAR(glm::length(disk->axis - axis), 0.0f, 1e-7f);
    EXPECT_NEAR(glm::dot(disk->e1, disk->axis), 0.0f, 1e-7f);
    EXPECT_NEAR(glm::dot(disk->e2, disk->axis), 0.0f, 1e-7f);
    EXPECT_EQ(disk->material, 0);
  }
  EXPECT_EQ(thin.innerRadius, 4.0f);
  EXPECT_EQ(thin.radius, 12.0f);
  EXPECT_EQ(thin.halfThickness, 0.0f);
  EXPECT_EQ(sdf.innerRadius, 13.0f);
  EXPECT_EQ(sdf.radius, 15.0f);
  EXPECT_EQ(sdf.halfThickness, 0.2f);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(g.primitives[static_cast<std::size_t>(k)].object, k);
  // A plane makes the geometry unbounded; the finite box holds the sphere and the disks.
  EXPECT_EQ(g.params.hasGeometry, 1);
  EXPECT_EQ(g.params.unboundedGeometry, 1);
  EXPECT_LE(g.params.geometryLower.x, -14.8f);
  EXPECT_GE(g.params.geometryUpper.x, 15.1f);
  EXPECT_EQ(g.params.planeExtent, static_cast<float>(shared::kPlaneExtent));
  EXPECT_EQ(g.params.sdfTolerance, static_cast<float>(shared::kSdfTolerance));
}

TEST(GpuSceneBuilder, FrameParametersHaveTheirNames) {
  const RenderSetup setup = makeRenderSetup(parseScene(kKerrScene, "kerr.toml"));
  const GpuScene g = buildGpuScene(setup);
  const gpu::GpuParams& p = g.params;
  EXPECT_EQ(p.width, 40.0f);
  EXPECT_EQ(p.height, 30.0f);
  EXPECT_EQ(p.aspect, static_cast<float>(40.0 / 30.0));
  EXPECT_EQ(p.tanHalfFov, static_cast<float>(std::tan(25.0 * kPi / 180.0)));
  EXPECT_EQ(p.samples, 3);
  EXPECT_EQ((static_cast<std::uint64_t>(static_cast<std::uint32_t>(p.seedHi)) << 32) |
                static_cast<std::uint32_t>(p.seedLo),
            78187493520u);
  EXPECT_EQ(p.tolerance, 1e-6f);  // 1e-9 asked, the fp32 kernel's floor
  EXPECT_EQ(p.tolerance, static_cast<float>(gpuToleranceFloor(VulkanPrecision::Fp32)));
  EXPECT_GT(p.segmentTolerance, 0.0f);
  EXPECT_EQ(p.constraintLimit, 1e-2f);
  EXPECT_EQ(p.skyFootprint, static_cast<float>(0.5 * setup.camera->pixelAngle()));
  EXPECT_EQ(p.mode, BR_MODE_ADAPTIVE);
  EXPECT_EQ(p.loopProbe, 2);
  // The checker sky: colours times intensity, the square size in degrees.
  EXPECT_EQ(p.backgroundKind, BR_BACKGROUND_CHECKER);
  EXPECT_EQ(p.backgroundColor, gpu::vec3(gpu::vec3(dvec3(0.1, 0.2, 0.3) * 2.0)));
  EXPECT_EQ(p.checkerColor2, gpu::vec3(gpu::vec3(dvec3(0.5, 0.6, 0.7) * 2.0)));
  EXPECT_EQ(p.checkerSize, 12.0f);
  EXPECT_EQ(p.skyIntensity, 2.0f);
  // The camera's position, hi and lo, and the world sphere around regions and geometry.
  for (int k = 0; k < 3; ++k)
    expectHiLo(p.cameraHi[k + 1], p.cameraLo[k + 1], dvec3(0.1, 2.3, -30.7)[k], "camera");
  EXPECT_GT(p.worldRadius, 15.0f);
  // Materials and lights.
  ASSERT_EQ(g.materials.size(), 2u);
  EXPECT_EQ(g.materials[0].type, BR_MAT_EMISSIVE);
  EXPECT_EQ(g.materials[0].color, gpu::vec3(1.0f, 0.6f, 0.2f));
  EXPECT_EQ(g.materials[0].emission, 3.0f);
  EXPECT_EQ(g.materials[1].type, BR_MAT_DIFFUSE);
  ASSERT_EQ(g.lights.size(), 1u);
  EXPECT_EQ(g.lights[0].position, gpu::vec3(10, 15, -20));
  EXPECT_EQ(g.lights[0].intensity, gpu::vec3(600));
  // The chunk shifts are the device's to set.
  EXPECT_EQ(p.nodeChunkShift, 0);
  EXPECT_EQ(p.triangleChunkShift, 0);
}

// Every reference under a BVH reference, each leaf item counted once.
void countLeafItems(const std::vector<gpu::GpuBvhNode>& nodes, int ref, std::vector<int>& seen) {
  if (ref < 0) {
    for (int k = bvhLeafFirst(ref); k < bvhLeafFirst(ref) + bvhLeafCount(ref); ++k) {
      ASSERT_GE(k, 0);
      ASSERT_LT(k, static_cast<int>(seen.size()));
      ++seen[static_cast<std::size_t>(k)];
    }
    return;
  }
  ASSERT_LT(ref, static_cast<int>(nodes.size()));
  const gpu::GpuBvhNode& n = nodes[static_cast<std::size_t>(ref)];
  countLeafItems(nodes, n.child0, seen);
  countLeafItems(nodes, n.child1, seen);
}

TEST(GpuSceneBuilder, MeshesAreInstancesOverOneBvhEach) {
  Scene scene = parseScene(kKerrScene, "kerr.toml");
  ObjectSpec plain;
  plain.type = ObjectKind::Mesh;
  plain.path = triangleMesh();
  plain.transform = glm::translate(dmat4(1.0), dvec3(-8, 0, 3));
  scene.objects.push_back(plain);
  ObjectSpec placed;
  placed.type = ObjectKind::Instances;
  placed.path = triangleMesh();
  placed.subdivide = 2;  // 2 x 16 triangles
  placed.material = 1;
  placed.instances = {glm::translate(dmat4(1.0), dvec3(4, -2, 0)),
                      glm::translate(dmat4(1.0), dvec3(-9, -1, 3)),
                      glm::scale(dmat4(1.0), dvec3(2.0))};
  scene.objects.push_back(placed);
  const GpuScene g = buildGpuScene(makeRenderSetup(scene));

  // One identity instance for the plain mesh, three for the instanced one.
  ASSERT_EQ(g.instances.size(), 4u);
  EXPECT_EQ(g.params.instanceCount, 4);
  int identities = 0, placedCopies = 0;
  for (const gpu::GpuInstance& inst : g.instances) {
    if (inst.identity) {
      ++identities;
      EXPECT_EQ(inst.object, 4);
    } else {
      ++placedCopies;
      EXPECT_EQ(inst.object, 5);
      EXPECT_EQ(inst.material, 1);
    }
  }
  EXPECT_EQ(identities, 1);
  EXPECT_EQ(placedCopies, 3);
  // The instanced mesh is stored once: 2 + 32 vertex records, no normal records.
  ASSERT_EQ(g.triangles.size(), 34u);
  for (const gpu::GpuTriangle& t : g.triangles) EXPECT_EQ(t.normalRecord, -1);
  // The plain mesh's vertices are in world space (its transform baked in).
  bool shifted = false;
  for (const gpu::GpuTriangle& t : g.triangles) shifted = shifted || t.v0 == gpu::vec3(-8, 0, 3);
  EXPECT_TRUE(shifted);
  // Each instance's bottom-level BVH covers its mesh's triangles once; the top level
  // covers every instance once.
  std::vector<int> triangleSeen(g.triangles.size(), 0), instanceSeen(g.instances.size(), 0);
  std::vector<int> roots;
  for (const gpu::GpuInstance& inst : g.instances)
    if (std::find(roots.begin(), roots.end(), inst.blasRoot) == roots.end())
      roots.push_back(inst.blasRoot);
  EXPECT_EQ(roots.size(), 2u);
  for (int root : roots) countLeafItems(g.nodes, root, triangleSeen);
  for (int seen : triangleSeen) EXPECT_EQ(seen, 1);
  countLeafItems(g.nodes, g.params.tlasRoot, instanceSeen);
  for (int seen : instanceSeen) EXPECT_EQ(seen, 1);
  // The scene's geometry box now holds the meshes too.
  EXPECT_LE(g.params.geometryLower.x, -14.8f);
  EXPECT_LE(g.params.geometryLower.z, -0.1f);
}

TEST(GpuSceneBuilder, NewtonianHorizonIsTwiceTheMass) {
  Scene scene = parseScene(kKerrScene, "kerr.toml", {"spacetime.model=newtonian"});
  const GpuScene g = buildGpuScene(makeRenderSetup(scene));
  ASSERT_EQ(g.masses.size(), 1u);
  EXPECT_EQ(g.params.model, BR_MODEL_NEWTONIAN);
  EXPECT_EQ(g.masses[0].horizonRadius, static_cast<float>(2.0 * 1.1));
}

}  // namespace
}  // namespace bendray
