// The Vulkan backend against the CPU reference renderer and against the CPU physics
// (docs/vulkan.md). Every test that needs a device skips where none exists.
#include "core/error.h"
#include "cpu/cpu_renderer.h"
#include "geodesic/integrators.h"
#include "loader/scene_loader.h"
#include "spacetime/orbits.h"
#include "render/influence.h"
#include "vulkan/vulkan_context.h"
#include "vulkan/vulkan_renderer.h"
#include "../scene/scene_test_util.h"

#include <shared/straight_tail.h>

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

namespace bendray {
namespace {

std::string scenePath(const char* name) { return std::string(BENDRAY_SOURCE_DIR) + "/scenes/validation/" + name; }

bool haveDevice() {
  for (const vk::DeviceInfo& d : vk::listDevices())
    if (d.suitable && d.float64) return true;
  return false;
}

#define REQUIRE_DEVICE() \
  if (!haveDevice()) GTEST_SKIP() << "no Vulkan 1.2 device with shaderFloat64 and shaderInt64"

VulkanOptions validated() {
  VulkanOptions o;
  o.validation = true;
  return o;
}

struct Comparison {
  double fateOrIdMismatch = 0;  // fraction of pixels
  double meanEscapeError = 0;   // pixels, over pixels escaped in both
  int escapedBoth = 0;
};

Comparison compare(const Film& cpu, const Film& gpu, double pixelAngle) {
  Comparison c;
  int mismatch = 0;
  double sum = 0;
  for (int j = 0; j < cpu.height(); ++j)
    for (int i = 0; i < cpu.width(); ++i) {
      const PixelResult a = cpu.get(i, j), b = gpu.get(i, j);
      if (a.fate != b.fate || a.id != b.id) ++mismatch;
      if (a.fate == Fate::Escaped && b.fate == Fate::Escaped) {
        const double cosAngle = std::clamp(glm::dot(glm::normalize(a.escape), glm::normalize(b.escape)), -1.0, 1.0);
        sum += std::acos(cosAngle) / pixelAngle;
        ++c.escapedBoth;
      }
    }
  c.fateOrIdMismatch = static_cast<double>(mismatch) / static_cast<double>(cpu.pixelCount());
  c.meanEscapeError = c.escapedBoth ? sum / c.escapedBoth : 0;
  return c;
}

struct GpuVsCpu : ::testing::TestWithParam<const char*> {};

TEST_P(GpuVsCpu, AdaptiveMatchesTheReferenceAndUniformIsNoBetter) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(scenePath(GetParam()));
  CpuRenderer cpu(scene);
  RenderOptions ro;
  ro.quiet = true;
  const Film reference = cpu.render(ro);
  const double pixelAngle = cpu.camera().pixelAngle();

  VulkanRenderer adaptive(scene, validated());
  VulkanStats stats;
  const Film a = adaptive.render(&stats);
  const Comparison ca = compare(reference, a, pixelAngle);
  EXPECT_LE(ca.fateOrIdMismatch, 0.005) << GetParam();
  EXPECT_GT(ca.escapedBoth, 100);
  EXPECT_LE(ca.meanEscapeError, 0.25) << GetParam();
  EXPECT_EQ(stats.validationErrors, 0);
  EXPECT_EQ(stats.validationWarnings, 0);
  for (const auto& m : adaptive.context().validationMessages()) ADD_FAILURE() << m;

  Scene uniformScene = scene;
  uniformScene.vulkan.mode = VulkanMode::Uniform;
  VulkanRenderer uniform(uniformScene, validated());
  const Film u = uniform.render();
  const Comparison cu = compare(reference, u, pixelAngle);
  EXPECT_GE(cu.fateOrIdMismatch + cu.meanEscapeError / 100.0, ca.fateOrIdMismatch + ca.meanEscapeError / 100.0 - 1e-9)
      << "uniform " << cu.fateOrIdMismatch << " / " << cu.meanEscapeError << ", adaptive " << ca.fateOrIdMismatch
      << " / " << ca.meanEscapeError;
  EXPECT_EQ(uniform.context().validationErrors(), 0);
  EXPECT_EQ(uniform.context().validationWarnings(), 0);
  std::printf("%s: adaptive mismatch %.4f, escape error %.4f px, GPU %.2f ms; uniform mismatch %.4f, %.4f px\n",
              GetParam(), ca.fateOrIdMismatch, ca.meanEscapeError, stats.gpuMs, cu.fateOrIdMismatch,
              cu.meanEscapeError);
}

TEST(GpuPrecision, Fp32StaysCloseToFp64) {
  REQUIRE_DEVICE();
  // lavapipe takes over a minute to compile and run the fp64 kernel (its fp64 code
  // generation dominates): one scene, the Kerr one, as a 16 x 12 crop of the frame.
  Scene scene = loadScene(scenePath("kerr_disk.toml"));
  scene.render.width = 16;
  scene.render.height = 12;
  scene.vulkan.precision = VulkanPrecision::Fp64;
  VulkanRenderer fp64(scene, validated());
  const Film a = fp64.render();
  scene.vulkan.precision = VulkanPrecision::Fp32;
  VulkanRenderer fp32(scene, validated());
  const Film b = fp32.render();
  const Comparison c = compare(a, b, fp64.camera().pixelAngle());
  EXPECT_LE(c.fateOrIdMismatch, 0.01);
  EXPECT_LE(c.meanEscapeError, 0.1);
  EXPECT_EQ(fp32.context().validationErrors() + fp32.context().validationWarnings(), 0);
}

Film cpuReference(const Scene& scene) {
  CpuRenderer cpu(scene);
  RenderOptions ro;
  ro.quiet = true;
  return cpu.render(ro);
}

double colorSum(const PixelResult& p) { return p.color.x + p.color.y + p.color.z; }

// The star field on the GPU sums the CPU's stars (uploaded) with the same kernels: escaped
// pixels carry the same radiance up to float rounding and the escape-direction error.
TEST(GpuBackground, StarsMatchTheCpu) {
  REQUIRE_DEVICE();
  Scene scene = loadScene(scenePath("schwarzschild_checker.toml"));
  scene.background.type = BackgroundKind::Stars;
  scene.background.starDensity = 40;
  scene.background.intensity = 1;
  scene.render.width = 96;
  scene.render.height = 72;
  const Film reference = cpuReference(scene);
  VulkanRenderer gpu(scene, validated());
  const Film test = gpu.render();
  double sumRef = 0, sumDiff = 0;
  int lit = 0;
  for (int j = 0; j < reference.height(); ++j)
    for (int i = 0; i < reference.width(); ++i) {
      const PixelResult a = reference.get(i, j), b = test.get(i, j);
      if (a.fate != Fate::Escaped || b.fate != Fate::Escaped) continue;
      const double ya = colorSum(a), yb = colorSum(b);
      sumRef += ya;
      sumDiff += std::abs(ya - yb);
      if (ya > 1e-3 * (sumRef + 1e-30)) ++lit;
    }
  std::printf("stars: %d lit pixels, relative radiance difference %.2e\n", lit, sumDiff / sumRef);
  ASSERT_GT(sumRef, 0.0);
  EXPECT_GT(lit, 20);  // many pixels see a star
  EXPECT_LE(sumDiff / sumRef, 0.05) << "relative radiance difference";
  EXPECT_EQ(gpu.context().validationErrors() + gpu.context().validationWarnings(), 0);
}

// An equirectangular sky (a sampled image on the GPU, OpenImageIO's filtered texture on the
// CPU) seen past a hole, turned by background.rotation: escaped pixels carry the CPU's
// radiance. The map's colours change with longitude and latitude on every axis, so a
// swapped, mirrored or unrotated lookup, or a texel off by a row, is far outside the bound.
TEST(GpuBackground, ImageSkyMatchesTheCpu) {
  REQUIRE_DEVICE();
  test::TempDir dir;
  const auto file = dir.path() / "sky.exr";
  constexpr int kW = 256, kH = 128;
  std::vector<float> texels(static_cast<std::size_t>(kW) * kH * 3);
  for (int j = 0; j < kH; ++j)
    for (int i = 0; i < kW; ++i) {
      const double phi = 2 * kPi * (i + 0.5) / kW, theta = kPi * (j + 0.5) / kH;
      float* t = &texels[(static_cast<std::size_t>(j) * kW + i) * 3];
      t[0] = static_cast<float>(1.0 + 0.8 * std::cos(phi));
      t[1] = static_cast<float>(1.0 + 0.8 * std::sin(phi) * std::sin(theta));
      t[2] = static_cast<float>(0.2 + theta);
    }
  auto out = OIIO::ImageOutput::create(file.string());
  ASSERT_TRUE(out);
  ASSERT_TRUE(out->open(file.string(), OIIO::ImageSpec(kW, kH, 3, OIIO::TypeDesc::FLOAT)) &&
              out->write_image(OIIO::TypeDesc::FLOAT, texels.data()) && out->close())
      << out->geterror();
  Scene scene = loadScene(scenePath("schwarzschild_checker.toml"));
  scene.background = BackgroundSettings{};
  scene.background.type = BackgroundKind::Image;
  scene.background.path = file;
  scene.background.rotation = 40;
  scene.background.intensity = 2;
  scene.render.width = 96;
  scene.render.height = 72;
  const Film reference = cpuReference(scene);
  VulkanRenderer gpu(scene, validated());
  const Film test = gpu.render();
  double sumRef = 0, sumDiff = 0, worst = 0;
  int escaped = 0;
  for (int j = 0; j < reference.height(); ++j)
    for (int i = 0; i < reference.width(); ++i) {
      const PixelResult a = reference.get(i, j), b = test.get(i, j);
      if (a.fate != Fate::Escaped || b.fate != Fate::Escaped) continue;
      ++escaped;
      for (int k = 0; k < 3; ++k) {
        sumRef += a.color[k];
        sumDiff += std::abs(a.color[k] - b.color[k]);
        worst = std::max(worst, std::abs(a.color[k] - b.color[k]) / a.color[k]);
      }
    }
  std::printf("image sky: %d escaped pixels, relative radiance difference mean %.2e, worst %.2e\n", escaped,
              sumDiff / sumRef, worst);
  ASSERT_GT(escaped, reference.width() * reference.height() / 2);
  EXPECT_LE(sumDiff / sumRef, 1e-3);  // 1.4e-5 on lavapipe
  EXPECT_LE(worst, 0.02);             // 1.6e-3
  EXPECT_EQ(gpu.context().validationErrors() + gpu.context().validationWarnings(), 0);
}

// Diffuse walls lit by a point light through shadow geodesics, a mirror sphere and a hole
// (the paper's figure 3, GR twin): pixels of the same fate and object carry the CPU's
// radiance. A wrong shadow or mirror path turns whole patches dark (a state-passing bug
// once left 3 % of the pixels of the furnished-room scene off by more than 10 %).
TEST(GpuShading, LightsShadowsAndMirrorsMatchTheCpu) {
  REQUIRE_DEVICE();
  Scene scene = loadScene(std::string(BENDRAY_SOURCE_DIR) + "/scenes/paper/fig3_cornell_hole_gr.toml");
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
  EXPECT_LE(off, same / 100);
  EXPECT_EQ(gpu.context().validationErrors() + gpu.context().validationWarnings(), 0);
}

// A frame's samples may come in several dispatches (VulkanOptions::samplesPerDispatch):
// chunks of 1, of 3 (uneven: 3 + 3 + 2) and all 8 at once give the same fates, ids, hit
// points, escape directions and step counts, and the same colours to float rounding.
TEST(GpuSamples, ChunkedDispatchesGiveTheImageOfOne) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(std::string(BENDRAY_SOURCE_DIR) + "/scenes/demo.toml",
                                {"render.width=32", "render.height=18", "render.samples=8"});
  const auto render = [&](int perDispatch, VulkanStats& stats) {
    VulkanOptions o = validated();
    o.samplesPerDispatch = perDispatch;
    VulkanRenderer gpu(scene, o);
    Film film = gpu.render(&stats);
    EXPECT_EQ(gpu.context().validationErrors() + gpu.context().validationWarnings(), 0);
    return film;
  };
  VulkanStats all, threes, ones;
  const Film a = render(8, all), b = render(3, threes), c = render(1, ones);
  // One band at this size: its dispatches are the sample chunks.
  EXPECT_EQ(all.tiles, 1);
  EXPECT_EQ(threes.tiles, 3);
  EXPECT_EQ(ones.tiles, 8);
  EXPECT_EQ(all.samplesPerDispatch, 8);
  EXPECT_EQ(ones.samplesPerDispatch, 1);
  EXPECT_EQ(all.loopCapPixels + threes.loopCapPixels + ones.loopCapPixels, 0);
  for (const VulkanStats* s : {&threes, &ones}) {
    EXPECT_EQ(s->steps, all.steps);
    EXPECT_EQ(s->queries, all.queries);
    EXPECT_EQ(s->stepsInside, all.stepsInside);
    EXPECT_EQ(s->rejected, all.rejected);
  }
  double worst = 0, lit = 0;
  for (const Film* f : {&b, &c})
    for (int j = 0; j < a.height(); ++j)
      for (int i = 0; i < a.width(); ++i) {
        const PixelResult p = a.get(i, j), q = f->get(i, j);
        ASSERT_EQ(p.fate, q.fate) << i << "," << j;
        ASSERT_EQ(p.id, q.id) << i << "," << j;
        ASSERT_EQ(p.steps, q.steps) << i << "," << j;
        ASSERT_EQ(p.hit, q.hit) << i << "," << j;
        ASSERT_EQ(p.escape, q.escape) << i << "," << j;
        worst = std::max(worst, std::abs(colorSum(p) - colorSum(q)) / (colorSum(p) + 1e-3));
        lit += colorSum(p);
      }
  EXPECT_GT(lit, 0.0);
  EXPECT_LT(worst, 1e-5);
}

// Lavapipe's loop cap counts every sample of an invocation: 64 samples of the demo in one
// dispatch are cut short there, and before samples were dispatched apart such a frame
// came out silently wrong (18 dB PSNR against the CPU). One sample a dispatch, the
// default on a CPU device, traces them all and matches the CPU's 64-sample image.
TEST(GpuSamples, ManySamplesMatchTheCpu) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(std::string(BENDRAY_SOURCE_DIR) + "/scenes/demo.toml",
                                {"render.width=32", "render.height=18", "render.samples=64"});
  const Film reference = cpuReference(scene);
  VulkanRenderer gpu(scene, validated());
  VulkanStats stats;
  const Film test = gpu.render(&stats);
  EXPECT_EQ(stats.loopCapPixels, 0);
  const bool lavapipe = stats.device.find("llvmpipe") != std::string::npos;
  if (lavapipe) {
    EXPECT_EQ(stats.samplesPerDispatch, 1);
  }
  double diff = 0, lit = 0;
  for (int j = 0; j < reference.height(); ++j)
    for (int i = 0; i < reference.width(); ++i) {
      diff += std::abs(colorSum(reference.get(i, j)) - colorSum(test.get(i, j)));
      lit += colorSum(reference.get(i, j));
    }
  std::printf("64 samples: mean colour difference %.3g of the mean colour\n", diff / lit);
  EXPECT_GT(lit, 0.1 * static_cast<double>(reference.pixelCount()));
  EXPECT_LT(diff / lit, 0.01);
  if (lavapipe) {
    VulkanOptions once = validated();
    once.samplesPerDispatch = 64;
    VulkanRenderer whole(scene, once);
    VulkanStats cut;
    const Film bad = whole.render(&cut);
    EXPECT_GT(cut.loopCapPixels, reference.pixelCount() / 2);  // detected, not silent
    double badDiff = 0;
    for (int j = 0; j < reference.height(); ++j)
      for (int i = 0; i < reference.width(); ++i)
        badDiff += std::abs(colorSum(reference.get(i, j)) - colorSum(bad.get(i, j)));
    std::printf("64 samples in one dispatch on lavapipe: %lld pixels cut short, colour off by %.3g\n",
                static_cast<long long>(cut.loopCapPixels), badDiff / lit);
    EXPECT_GT(badDiff / lit, 0.05);
  }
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
        obj += fmt::format("f {0}//{0} {1}//{1} {2}//{2}\nf {0}//{0} {2}//{2} {3}//{3}\n", a, b, c, d);
      else
        obj += fmt::format("f {} {} {}\nf {} {} {}\n", a, b, c, a, c, d);
    }
  return obj;
}

TEST(GpuShading, SmoothMeshNormalsMatchTheCpu) {
  REQUIRE_DEVICE();
  test::TempDir dir;
  const auto smooth = dir.write("smooth.obj", sphereObj(true)), flat = dir.write("flat.obj", sphereObj(false));
  const auto sceneWith = [&](const std::filesystem::path& mesh) {
    Scene scene = loadScene(scenePath("schwarzschild_checker.toml"), {"render.width=64", "render.height=48"});
    scene.lights.push_back(Light{LightKind::Point, dvec3(-20, 20, -30), dvec3(900)});
    ObjectSpec plain;
    plain.type = ObjectKind::Mesh;
    plain.path = mesh;
    plain.transform = glm::translate(dmat4(1.0), dvec3(-5.5, 1, 0)) * glm::scale(dmat4(1.0), dvec3(3.0));
    scene.objects.push_back(plain);
    ObjectSpec placed;
    placed.type = ObjectKind::Instances;
    placed.path = mesh;
    placed.instances = {glm::translate(dmat4(1.0), dvec3(5.5, -1, 0)) *
                        glm::rotate(dmat4(1.0), 0.7, dvec3(0, 0, 1)) * glm::scale(dmat4(1.0), dvec3(3.0, 2.0, 3.0))};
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
      if (a.fate != Fate::Hit || a.id < 0 || a.fate != b.fate || a.id != b.id || c.fate != a.fate) continue;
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
  std::printf("smooth normals: %d lit mesh pixels, mean colour difference %.4f, %d off by > 10 %% (flat shading: %.4f, %d)\n",
              lit, error, off, flatError, facetedOff);
  ASSERT_GT(lit, 150);
  EXPECT_LT(error, 0.02);
  EXPECT_LE(off, lit / 50);
  EXPECT_GT(flatError, 5 * error);  // the comparison can tell smooth from faceted shading
  EXPECT_GT(facetedOff, lit / 5);
  EXPECT_EQ(gpu.context().validationErrors() + gpu.context().validationWarnings(), 0);
}

// Lane occupancy by hand: two 8x8 workgroups of a 16x8 frame (or 12x8, whose second
// workgroup has four idle columns), subgroups of 32 lanes (four rows of eight).
TEST(LaneOccupancy, CountsTheLongestRayOfEverySubgroup) {
  Film film(16, 8);
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 16; ++i) film.at(Aov::Steps, i, j) = 10;
  const std::vector<std::pair<int, int>> oneBand{{0, 8}};
  EXPECT_DOUBLE_EQ(laneOccupancy(film, oneBand, 32), 1.0);
  film.at(Aov::Steps, 3, 2) = 40;  // subgroup 0 of workgroup 0: 31 x 10 + 40 over 32 x 40
  EXPECT_NEAR(laneOccupancy(film, oneBand, 32), (350.0 + 3 * 320) / (1280.0 + 3 * 320), 1e-12);
  // Subgroups of 8 lanes (one row each): only row 2 of workgroup 0 waits for the long ray.
  EXPECT_NEAR(laneOccupancy(film, oneBand, 8), (110.0 + 15 * 80) / (320.0 + 15 * 80), 1e-12);
  // Bands of 2 and 6 rows: subgroups that hold rows past their band's end run with
  // those lanes idle (16 of 32 in four of the six busy subgroups).
  const std::vector<std::pair<int, int>> twoBands{{0, 2}, {2, 6}};
  EXPECT_NEAR(laneOccupancy(film, twoBands, 32), (4 * 160.0 + 350 + 320) / (4 * 320.0 + 1280 + 320), 1e-12);
  Film narrow(12, 8);
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 12; ++i) narrow.at(Aov::Steps, i, j) = 10;
  EXPECT_NEAR(laneOccupancy(narrow, oneBand, 32), 960.0 / 1280.0, 1e-12);
  EXPECT_DOUBLE_EQ(laneOccupancy(Film(16, 8), oneBand, 32), 1.0);
}

TEST(LaneOccupancy, RenderReportsTheOccupancyOfItsFilm) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(scenePath("kerr_disk.toml"), {"render.width=40", "render.height=24"});
  VulkanRenderer gpu(scene, validated());
  VulkanStats stats;
  const Film film = gpu.render(&stats);
  EXPECT_GT(stats.subgroupSize, 0);
  EXPECT_GT(stats.laneOccupancy, 0.2);
  EXPECT_LT(stats.laneOccupancy, 1.0);  // the disk's edge and the shadow mix short and long rays
  EXPECT_NEAR(stats.laneOccupancy, laneOccupancy(film, {{0, 24}}, stats.subgroupSize), 1e-12);
  EXPECT_EQ(film.metadata.at("bendray:lane_occupancy"), fmt::format("{:.4f}", stats.laneOccupancy));
}

// lavapipe ends all loops of a group of SIMD lanes once they have run 65535 passes in all
// (render.comp's loop-cap probe): there the checker scene's uniform rays at a step of 0.1
// (about 1400 steps each) are cut short at about 960 steps and flagged, while a GPU traces
// them to escape. No device flags the step of 0.25 (about 560 steps) or the adaptive frame.
TEST(LoopCap, PixelsCutShortByTheDeviceAreCountedAndReported) {
  REQUIRE_DEVICE();
  const auto render = [](std::vector<std::string> overrides) {
    overrides.insert(overrides.end(), {"render.width=32", "render.height=24", "integrator.max_steps=100000"});
    VulkanRenderer gpu(loadScene(scenePath("schwarzschild_checker.toml"), overrides), validated());
    VulkanStats stats;
    const Film film = gpu.render(&stats);
    EXPECT_EQ(film.metadata.at("bendray:loop_cap_pixels"), std::to_string(stats.loopCapPixels));
    return stats;
  };
  constexpr int kBudget = static_cast<int>(Fate::BudgetExhausted);
  const VulkanStats adaptive = render({});
  EXPECT_EQ(adaptive.loopCapPixels, 0);
  EXPECT_EQ(loopCapWarning(adaptive), "");
  const VulkanStats coarse = render({"vulkan.mode=uniform", "vulkan.uniform_step=0.25"});
  EXPECT_EQ(coarse.loopCapPixels, 0);
  EXPECT_EQ(coarse.fates[kBudget], 0);
  const VulkanStats fine = render({"vulkan.mode=uniform", "vulkan.uniform_step=0.1"});
  if (fine.device.find("llvmpipe") != std::string::npos) {
    // Every escaping ray is cut short; the captured ones share groups with them.
    EXPECT_EQ(fine.fates[static_cast<int>(Fate::Escaped)], 0);
    EXPECT_GT(fine.fates[kBudget], 600);
    EXPECT_GE(fine.loopCapPixels, fine.fates[kBudget]);
    EXPECT_LE(fine.loopCapPixels, 32 * 24);
    EXPECT_NE(loopCapWarning(fine).find(fmt::format("{} of 768 pixels were cut short by llvmpipe", fine.loopCapPixels)),
              std::string::npos)
        << loopCapWarning(fine);
  } else {
    EXPECT_EQ(fine.loopCapPixels, 0) << fine.device;
    EXPECT_EQ(fine.fates[kBudget], 0) << fine.device;
  }
}

// The timed kernel (VK_KHR_shader_clock) renders the same image as the untimed one and
// splits each invocation's cycles: integration steps take none in flat spacetime, and
// the steps and queries together never take more than the whole invocation.
TEST(GpuClock, SplitsCyclesWithoutChangingTheImage) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(scenePath("kerr_disk.toml"), {"render.width=40", "render.height=24"});
  VulkanOptions timed = validated();
  timed.clock = true;
  VulkanRenderer clocked(scene, timed);
  VulkanStats c;
  const Film a = clocked.render(&c);
  if (!c.clocked) GTEST_SKIP() << c.device << " has no VK_KHR_shader_clock subgroup clock";
  VulkanRenderer plain(scene, validated());
  VulkanStats u;
  const Film b = plain.render(&u);
  EXPECT_FALSE(u.clocked);
  EXPECT_EQ(u.cyclesTotal, 0.0);
  EXPECT_EQ(c.steps, u.steps);
  EXPECT_EQ(c.queries, u.queries);
  for (int j = 0; j < a.height(); ++j)
    for (int i = 0; i < a.width(); ++i) {
      ASSERT_EQ(a.at(Aov::Fate, i, j), b.at(Aov::Fate, i, j)) << i << "," << j;
      ASSERT_EQ(a.at(Aov::Steps, i, j), b.at(Aov::Steps, i, j)) << i << "," << j;
      ASSERT_EQ(a.at(Aov::R, i, j), b.at(Aov::R, i, j)) << i << "," << j;
    }
  EXPECT_GT(c.cyclesSteps, 0.0);
  EXPECT_GT(c.cyclesQueries, 0.0);
  EXPECT_LT(c.cyclesSteps + c.cyclesQueries, c.cyclesTotal);
  ASSERT_EQ(c.pixelCycles.size(), a.pixelCount());
  double sum = 0;
  for (float v : c.pixelCycles) {
    EXPECT_GT(v, 0.0f);
    sum += v;
  }
  EXPECT_NEAR(sum, c.cyclesTotal, 1e-6 * c.cyclesTotal);
  EXPECT_EQ(c.validationErrors + c.validationWarnings, 0);

  Scene flat = scene;
  flat.spacetime.model = ModelKind::Flat;
  VulkanRenderer straight(flat, timed);
  VulkanStats f;
  straight.render(&f);
  ASSERT_TRUE(f.clocked);
  EXPECT_EQ(f.steps, 0);
  EXPECT_EQ(f.cyclesSteps, 0.0);
  EXPECT_GT(f.cyclesQueries, 0.0);
}

TEST(GpuChunks, ShiftFitsTheLimitAndAtMostFourChunks) {
  EXPECT_EQ(gpuChunkShift(10, 32, 1000), 30);   // 320 bytes fit: one buffer
  EXPECT_EQ(gpuChunkShift(1, 4000, 1000), 30);  // a single element cannot be split
  EXPECT_EQ(gpuChunkShift(50, 32, 1000), 4);    // 16 per chunk (512 bytes), 4 chunks hold 64
  EXPECT_EQ(gpuChunkShift(100, 32, 1000), 5);   // 16 per chunk would need 7: grown to 32
  EXPECT_EQ(gpuChunkShift(3240320, 96, 134217728), 20);  // the 3.2M-triangle dragon on lavapipe
  EXPECT_EQ(gpuChunkShift(6480639, 32, 134217728), 22);  // its BVH nodes
}

// A mesh placed twice (two-level BVH) beside the hole, its nodes and triangles split into
// several buffers: the image is the one of the unsplit upload, bit for bit.
TEST(GpuChunks, SplitBuffersRenderTheSameImage) {
  REQUIRE_DEVICE();
  Scene scene = loadScene(scenePath("schwarzschild_checker.toml"), {"render.width=48", "render.height=36"});
  ObjectSpec mesh;
  mesh.type = ObjectKind::Instances;
  mesh.path = std::string(BENDRAY_SOURCE_DIR) + "/tests/fuzz/data/tri.obj";
  mesh.subdivide = 4;  // 2 x 256 triangles
  mesh.instances = {glm::translate(dmat4(1.0), dvec3(4, -2, 0)) * glm::scale(dmat4(1.0), dvec3(5.0)),
                    glm::translate(dmat4(1.0), dvec3(-9, -1, 3)) * glm::scale(dmat4(1.0), dvec3(4.0))};
  scene.objects.push_back(mesh);
  VulkanRenderer whole(scene, validated());
  EXPECT_EQ(whole.nodeChunks(), 1);
  EXPECT_EQ(whole.triangleChunks(), 1);
  VulkanOptions small = validated();
  small.chunkBytes = 4096;  // 64 nodes, 85 -> 64 triangle records per chunk, grown to fit four chunks
  VulkanRenderer split(scene, small);
  EXPECT_GT(split.nodeChunks(), 1);
  EXPECT_GT(split.triangleChunks(), 1);
  EXPECT_LE(split.triangleChunks(), BR_CHUNKS);
  VulkanStats sa, sb;
  const Film a = whole.render(&sa), b = split.render(&sb);
  int hits = 0;
  for (int j = 0; j < a.height(); ++j)
    for (int i = 0; i < a.width(); ++i) {
      for (Aov aov : {Aov::Fate, Aov::Id, Aov::Steps, Aov::R, Aov::HitX, Aov::HitY})
        ASSERT_EQ(a.at(aov, i, j), b.at(aov, i, j)) << i << "," << j;
      hits += static_cast<int>(a.at(Aov::Fate, i, j)) == 2;
    }
  EXPECT_GT(hits, 50);  // the mesh is in view
  EXPECT_EQ(sb.validationErrors + sb.validationWarnings, 0);
}

// Bands: the first frame starts small and grows (here at most 2x per band), a second
// frame of the same renderer starts from the first one's slowest rows and, with a budget
// no band can reach, is one dispatch; the image is the same bit for bit.
TEST(GpuBands, LaterFramesStartFromTheLastFramesTiming) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(scenePath("kerr_disk.toml"), {"render.width=40", "render.height=48"});
  VulkanOptions o = validated();
  o.firstBandPixels = 1;  // one row, rounded up to a workgroup's 8
  o.bandGrowth = 2;
  o.dispatchMs = 1e9;
  VulkanRenderer gpu(scene, o);
  VulkanStats first, second;
  const Film a = gpu.render(&first), b = gpu.render(&second);
  EXPECT_EQ(first.tiles, 3);  // rows 8, 16, 24
  EXPECT_EQ(second.tiles, 1);
  EXPECT_EQ(first.steps, second.steps);
  for (int j = 0; j < a.height(); ++j)
    for (int i = 0; i < a.width(); ++i)
      for (Aov aov : {Aov::Fate, Aov::Id, Aov::Steps, Aov::R, Aov::G, Aov::B, Aov::EscapeX, Aov::HitX})
        ASSERT_EQ(a.at(aov, i, j), b.at(aov, i, j)) << i << "," << j;
  EXPECT_EQ(second.validationErrors + second.validationWarnings, 0);
}

// Device-local buffers filled and read back through staging copies (a discrete GPU's
// path, forced here): the same image bit for bit, with the validation layer quiet about
// the copies and their barriers.
TEST(GpuMemory, StagedBuffersRenderTheSameImage) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(scenePath("kerr_disk.toml"), {"render.width=40", "render.height=24"});
  VulkanRenderer mapped(scene, validated());
  VulkanOptions staged = validated();
  staged.forceStaging = true;
  VulkanRenderer copied(scene, staged);
  VulkanStats a, b;
  const Film fa = mapped.render(&a), fb = copied.render(&b);
  EXPECT_TRUE(b.readbackStaged);
  EXPECT_GT(a.steps, 0);
  EXPECT_EQ(a.steps, b.steps);
  for (int j = 0; j < fa.height(); ++j)
    for (int i = 0; i < fa.width(); ++i)
      for (Aov aov : {Aov::Fate, Aov::Id, Aov::Steps, Aov::R, Aov::G, Aov::EscapeX, Aov::HitZ})
        ASSERT_EQ(fa.at(aov, i, j), fb.at(aov, i, j)) << i << "," << j;
  EXPECT_EQ(b.validationErrors, 0);
  EXPECT_EQ(b.validationWarnings, 0);
  // A second frame reads back the new pixels, not the first frame's.
  const Film again = copied.render(&b);
  EXPECT_EQ(again.at(Aov::Steps, 20, 12), fb.at(Aov::Steps, 20, 12));
}

INSTANTIATE_TEST_SUITE_P(ValidationScenes, GpuVsCpu,
                         ::testing::Values("schwarzschild_checker.toml", "kerr_disk.toml"));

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

// The driver's compiler statistics of the render kernel (VK_KHR_pipeline_executable_properties):
// reported, each with a name and a value, exactly where the device offers them (NVIDIA;
// lavapipe does not, so there the list is empty).
TEST(Device, KernelStatisticsWhereTheDriverReportsThem) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(scenePath("kerr_disk.toml"), {"render.width=16", "render.height=8"});
  VulkanRenderer gpu(scene, validated());
  const auto& statistics = gpu.kernelStatistics();
  EXPECT_EQ(statistics.empty(), !gpu.context().kernelStatistics());
  for (const auto& [name, value] : statistics) {
    EXPECT_FALSE(name.empty());
    EXPECT_FALSE(value.empty()) << name;
  }
  EXPECT_EQ(gpu.context().validationErrors() + gpu.context().validationWarnings(), 0);
}

TEST(Device, AbsentDeviceIsAClearRuntimeError) {
  // Point the loader at no driver: creating the context must fail with a message that
  // suggests the CPU backend, never crash.
  const char* old = std::getenv("VK_ICD_FILENAMES");
  const std::string saved = old ? old : "";
  setenv("VK_ICD_FILENAMES", "/nonexistent-icd.json", 1);
  setenv("VK_DRIVER_FILES", "/nonexistent-icd.json", 1);
  bool threw = false;
  try {
    const Scene scene = loadScene(scenePath("schwarzschild_checker.toml"));
    VulkanRenderer renderer(scene);
  } catch (const RuntimeError& e) {
    threw = true;
    EXPECT_NE(std::string(e.what()).find("--backend cpu"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(threw);
  EXPECT_TRUE(vk::listDevices().empty());
  if (old) setenv("VK_ICD_FILENAMES", saved.c_str(), 1);
  else unsetenv("VK_ICD_FILENAMES");
  unsetenv("VK_DRIVER_FILES");
}

TEST(Device, MissingDeviceIndexIsARuntimeError) {
  REQUIRE_DEVICE();
  const Scene scene = loadScene(scenePath("schwarzschild_checker.toml"));
  VulkanOptions o;
  o.device = 99;
  EXPECT_THROW(VulkanRenderer(scene, o), RuntimeError);
}

}  // namespace
}  // namespace bendray
