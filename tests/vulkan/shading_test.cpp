// The GPU's shading against the CPU's: point lights through shadow geodesics, mirrors,
// and interpolated mesh normals.
#include "../scene/scene_test_util.h"
#include "loader/scene_loader.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

namespace bendray {
namespace {

using test::colorSum;
using test::cpuReference;
using test::scenePath;
using test::validated;

// Diffuse walls lit by a point light through shadow geodesics, a mirror sphere and a hole
// (the paper's figure 3, GR twin): pixels of the same fate and object carry the CPU's
// radiance. A wrong shadow or mirror path turns whole patches dark (a state-passing bug
// once left 3 % of the pixels of the furnished-room scene off by more than 10 %).
TEST(GpuShading, LightsShadowsAndMirrorsMatchTheCpu) {
  REQUIRE_DEVICE();
  Scene scene = loadScene(test::sourceDir() + "/scenes/paper/fig3_cornell_hole_gr.toml");
  scene.render.width = 96;
  scene.render.height = 54;
  const Film reference = cpuReference(scene);
  VulkanRenderer gpu(scene, validated());
  const Film test = gpu.render();
  int same = 0, off = 0;
  double lit = 0;
  for (int j = 0; j < reference.height(); ++j)
    for (int i = 0; i < reference.width(); ++i) {
      const PixelResult a = reference.get(i, j), b = test.get(i, j);
      if (a.fate != b.fate || a.id != b.id) continue;
      const double ya = colorSum(a), yb = colorSum(b);
      ++same;
      lit += ya;
      if (std::abs(ya - yb) > 0.1 * ya + 1e-3) ++off;
    }
  std::printf("shading: %d of %d same-fate pixels off by more than 10 %%\n", off, same);
  ASSERT_GT(same, reference.pixelCount() * 9 / 10);
  EXPECT_GT(lit, 0.1 * same);  // the room is lit
  EXPECT_LE(off, 64);          // 16 of 5182 on lavapipe
  EXPECT_EQ(gpu.context().validationErrors() + gpu.context().validationWarnings(), 0);
}

// A coarse sphere (12 x 8 quads) whose OBJ carries per-vertex normals, placed as a plain
// mesh and as an instance (the normal mapped by the inverse transpose), lit beside the
// hole: the GPU's interpolated shading normals (normal records, gpu_scene.h) give the
// CPU's colours. Without the normals the facets are flat-shaded, and those colours are
// far from the smooth ones, so a kernel that ignored or misread the records would fail.
std::string sphereObj(bool normals) {
  constexpr int kRings = 8, kSegments = 12;
  constexpr double kPi = 3.14159265358979323846;
  std::string obj;
  for (int i = 0; i <= kRings; ++i)
    for (int j = 0; j < kSegments; ++j) {
      const double th = kPi * i / kRings, ph = 2 * kPi * j / kSegments;
      const dvec3 n(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph));
      obj += fmt::format("v {} {} {}\n", n.x, n.y, n.z);
      if (normals) obj += fmt::format("vn {} {} {}\n", n.x, n.y, n.z);
    }
  const auto index = [&](int i, int j) { return i * kSegments + j % kSegments + 1; };
  for (int i = 0; i < kRings; ++i)
    for (int j = 0; j < kSegments; ++j) {
      const int a = index(i, j), b = index(i + 1, j), c = index(i + 1, j + 1), d = index(i, j + 1);
      if (normals)
        obj +=
            fmt::format("f {0}//{0} {1}//{1} {2}//{2}\nf {0}//{0} {2}//{2} {3}//{3}\n", a, b, c, d);
      else obj += fmt::format("f {} {} {}\nf {} {} {}\n", a, b, c, a, c, d);
    }
  return obj;
}

TEST(GpuShading, SmoothMeshNormalsMatchTheCpu) {
  REQUIRE_DEVICE();
  test::TempDir dir;
  const auto smooth = dir.write("smooth.obj", sphereObj(true)),
             flat = dir.write("flat.obj", sphereObj(false));
  const auto sceneWith = [&](const std::filesystem::path& mesh) {
    Scene scene =
        loadScene(scenePath("schwarzschild_checker.toml"), {"render.width=64", "render.height=48"});
    scene.lights.push_back(Light{LightKind::Point, dvec3(-20, 20, -30), dvec3(900)});
    ObjectSpec plain;
    plain.type = ObjectKind::Mesh;
    plain.path = mesh;
    plain.transform =
        glm::translate(dmat4(1.0), dvec3(-5.5, 1, 0)) * glm::scale(dmat4(1.0), dvec3(3.0));
    scene.objects.push_back(plain);
    ObjectSpec placed;
    placed.type = ObjectKind::Instances;
    placed.path = mesh;
    placed.instances = {glm::translate(dmat4(1.0), dvec3(5.5, -1, 0)) *
                        glm::rotate(dmat4(1.0), 0.7, dvec3(0, 0, 1)) *
                        glm::scale(dmat4(1.0), dvec3(3.0, 2.0, 3.0))};
    scene.objects.push_back(placed);
    return scene;
  };
  const Scene smoothScene = sceneWith(smooth), flatScene = sceneWith(flat);
  const Film reference = cpuReference(smoothScene), faceted = cpuReference(flatScene);
  VulkanRenderer gpu(smoothScene, validated());
  const Film test = gpu.render();
  int lit = 0, off = 0, facetedOff = 0;
  double error = 0, flatError = 0;  // mean relative colour difference to the CPU's smooth image
  for (int j = 0; j < reference.height(); ++j)
    for (int i = 0; i < reference.width(); ++i) {
      const PixelResult a = reference.get(i, j), b = test.get(i, j), c = faceted.get(i, j);
      if (a.fate != Fate::Hit || a.id < 0 || a.fate != b.fate || a.id != b.id || c.fate != a.fate)
        continue;
      const double ya = colorSum(a);
      if (ya < 0.05) continue;  // in shadow or facing away: nothing to compare
      ++lit;
      error += std::abs(ya - colorSum(b)) / ya;
      flatError += std::abs(ya - colorSum(c)) / ya;
      off += std::abs(ya - colorSum(b)) > 0.1 * ya;
      facetedOff += std::abs(ya - colorSum(c)) > 0.1 * ya;
    }
  error /= std::max(lit, 1);
  flatError /= std::max(lit, 1);
  std::printf(
      "smooth normals: %d lit mesh pixels, mean colour difference %.4f, %d off by > 10 %% (flat shading: %.4f, %d)\n",
      lit, error, off, flatError, facetedOff);
  ASSERT_GT(lit, 150);
  EXPECT_LT(error, 0.03);           // 0.0102 on lavapipe
  EXPECT_LE(off, 4);                // 1 of 202
  EXPECT_GT(flatError, 5 * error);  // the comparison can tell smooth from faceted shading
  EXPECT_GT(facetedOff, lit / 5);
  EXPECT_EQ(gpu.context().validationErrors() + gpu.context().validationWarnings(), 0);
}

}  // namespace
}  // namespace bendray
