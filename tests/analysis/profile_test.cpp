// bendray profile on both backends (steps inside and outside the influence regions, fate
// counts against the render's EXR, the measured time split) and sweeps that drive the
// Vulkan backend. Tests that need a Vulkan device skip where none exists.
#include "analysis/profile.h"
#include "analysis/report.h"
#include "analysis/sweep.h"
#include "analysis/text_files.h"
#include "analysis_test_util.h"
#include "core/error.h"
#include "image/image_io.h"
#include "loader/scene_loader.h"
#include "render/influence.h"
#include "vulkan/context.h"
#include "vulkan/vulkan_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <numeric>
#include <optional>
#include <utility>
#include <vector>

namespace bendray {
namespace {

using testing::quoted;
using testing::TempDir;

// Whether any Vulkan device exists (what bendray info lists): the only reason to skip.
bool haveDevice() { return !vk::listDevices().empty(); }

#define REQUIRE_DEVICE() \
  if (!haveDevice()) GTEST_SKIP() << "bendray info lists no Vulkan device"

std::string demoScene() { return std::string(BENDRAY_SOURCE_DIR) + "/scenes/demo.toml"; }

// Sums of the EXR's planes: fates counted, steps summed.
struct ExrCounts {
  std::array<long long, kFateCount> fates{};
  double steps = 0;
};
ExrCounts countExr(const std::filesystem::path& file) {
  const Film film = readFilm(file);
  ExrCounts c;
  for (float f : film.plane(Aov::Fate)) ++c.fates[static_cast<std::size_t>(std::lround(f))];
  for (float s : film.plane(Aov::Steps)) c.steps += s;
  return c;
}

void expectFatesMatch(const nlohmann::json& p, const ExrCounts& exr) {
  for (int f = 0; f < kFateCount; ++f)
    EXPECT_EQ(p["fates"][toString(static_cast<Fate>(f))].get<long long>(),
              exr.fates[static_cast<std::size_t>(f)])
        << toString(static_cast<Fate>(f));
}

TEST(Profile, CpuStepsInsideAndOutsideTheRegionsAddUpAndTheSplitIsMeasured) {
  TempDir dir("profile-cpu");
  const auto log = dir / "log.txt";
  ASSERT_EQ(testing::runBendray("profile " + quoted(demoScene()) +
                                    " --width 80 --height 48 -q -o " + quoted((dir / "p").string()),
                                log),
            0)
      << testing::readText(log);
  const nlohmann::json p = nlohmann::json::parse(testing::readText(dir / "p" / "profile.json"));
  EXPECT_EQ(p["backend"], "cpu");
  const ExrCounts exr = countExr(dir / "p" / "render.exr");
  expectFatesMatch(p, exr);
  const auto& r = p["influence_regions"];
  ASSERT_TRUE(r["measured"].get<bool>());
  ASSERT_EQ(r["radii"].size(), 1u);
  EXPECT_GT(r["radii"][0].get<double>(), 10.0);  // at least 10 M
  const long long inside = r["steps_inside"].get<long long>(),
                  outside = r["steps_outside"].get<long long>();
  EXPECT_GT(inside, 0);
  EXPECT_EQ(inside + outside, r["steps_total"].get<long long>());
  // samples = 1: the second pass traces the renderer's primary rays exactly.
  EXPECT_EQ(static_cast<double>(inside + outside), exr.steps);
  const auto& t = p["time_split"];
  EXPECT_GE(t["integration_seconds"].get<double>(), 0.0);
  EXPECT_GE(t["intersection_seconds"].get<double>(), 0.0);
  // The two shares are parts of the pass that measured them: together no more than its
  // wall time (sampled bounds tests scaled up past the tracer's own time would exceed it).
  // other_seconds compares two runs, the render and the pass, and carries their noise
  // (docs/analysis.md): on busy cores it went to -0.2 s.
  EXPECT_LE(t["integration_seconds"].get<double>() + t["intersection_seconds"].get<double>(),
            t["primary_pass"]["wall_seconds"].get<double>() + 1e-9);
  // The demo has a disk and two spheres: some calls are timed. Its queries are cheap
  // (about 1% of the tracer's time at 160x90), within the timer's noise at this size.
  EXPECT_GT(t["primary_pass"]["timed_queries"].get<long long>(), 0);
  EXPECT_GT(t["primary_pass"]["bounds_tests"].get<long long>(),
            t["primary_pass"]["timed_bounds_tests"].get<long long>());
  EXPECT_GE(t["intersection_fraction"].get<double>(), 0.0);
  EXPECT_LT(t["intersection_fraction"].get<double>(), 0.5);
  EXPECT_TRUE(std::filesystem::exists(dir / "p" / "steps_outside_regions.png"));

  // Flat space: every ray is one straight query and nothing else to integrate, so the
  // query is a large share of the tracer's time (about 0.55 measured). The frame is large
  // enough (about 35 ms of tracer time) that a thread preempted now and then on a loaded
  // machine adds to both shares in proportion: at 64x48 (0.3 ms) one preemption outside
  // a query took the share to 0.19, at 320x240 under load to 0.14.
  ASSERT_EQ(testing::runBendray(
                "profile " +
                    quoted(std::string(BENDRAY_SOURCE_DIR) + "/scenes/validation/flat_hits.toml") +
                    " --width 640 --height 480 -q -o " + quoted((dir / "flat").string()),
                log),
            0)
      << testing::readText(log);
  const nlohmann::json flat =
      nlohmann::json::parse(testing::readText(dir / "flat" / "profile.json"));
  EXPECT_EQ(flat["time_split"]["primary_pass"]["timed_queries"].get<long long>(), 640 * 480);
  EXPECT_GT(flat["time_split"]["intersection_fraction"].get<double>(), 0.15);  // the demo's: 0.04
  EXPECT_EQ(flat["influence_regions"]["steps_total"].get<long long>(), 0);
}

TEST(Profile, TracerCountersAreFreeOfSideEffects) {
  // The same ray with and without the profiling options: the same steps and fate.
  const Scene scene = loadScene(demoScene(), {"render.width=16", "render.height=9"});
  const CpuRenderer renderer(scene);
  const std::vector<dvec4> regions = {dvec4(0, 0, 0, 20.0)};
  long long inside = 0, steps = 0;
  for (int k = 0; k < 16; ++k) {
    const GeodesicState ray = renderer.camera().ray(k + 0.5, 4.5);
    TraceOptions opt = renderer.traceOptions();
    const TraceResult plain = traceGeodesic(renderer.spacetime(), ray, opt);
    opt.regions = &regions;
    opt.timeQueries = true;
    const TraceResult counted = traceGeodesic(renderer.spacetime(), ray, opt);
    EXPECT_EQ(plain.steps, counted.steps);
    EXPECT_EQ(plain.fate, counted.fate);
    EXPECT_EQ(plain.segmentQueries, counted.segmentQueries);
    EXPECT_EQ(plain.stepsInRegions, 0);
    EXPECT_EQ(plain.timedQueries, 0);
    EXPECT_EQ(plain.boundsTests, 0);
    EXPECT_EQ(plain.querySeconds, 0.0);
    EXPECT_LE(counted.stepsInRegions, counted.steps);
    EXPECT_EQ(counted.timedQueries, counted.segmentQueries);
    EXPECT_EQ(counted.timedBoundsTests,
              (counted.boundsTests + kBoundsTestSample - 1) / kBoundsTestSample);
    inside += counted.stepsInRegions;
    steps += counted.steps;
  }
  // The camera is 30 M from the hole: the rays start outside r = 20 and most enter it.
  EXPECT_GT(inside, 0);
  EXPECT_LT(inside, steps);
}

// A hole with a sphere, a disk, a transformed mesh and two instances (a tetrahedron).
void writeMeshScene(const TempDir& dir) {
  testing::writeText(dir / "tet.obj",
                     "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n");
  testing::writeText(dir / "scene.toml", R"([render]
width = 32
height = 18
[camera]
position = [0, 2, -30]
look_at = [0, 0, 0]
fov = 40
[spacetime]
model = "schwarzschild"
[[spacetime.masses]]
position = [1, 0, 0]
mass = 1
[integrator]
method = "rk4"
step = 0.1
[[materials]]
name = "m"
type = "diffuse"
[[objects]]
type = "sphere"
center = [0, 0, 12]
radius = 2
material = "m"
[[objects]]
type = "disk"
around = 0
inner = 6
outer = 14
material = "m"
[[objects]]
type = "mesh"
path = "tet.obj"
translate = [150, 0, 5]
rotate = [10, 20, 30]
scale = 2
material = "m"
[[objects]]
type = "instances"
path = "tet.obj"
transforms = [{translate = [-40, 3, 0], scale = 3}, {translate = [0, 170, 10], rotate = [0, 45, 0]}]
material = "m"
)");
}

TEST(Profile, InfluenceRadiiAreTheVulkanRenderers) {
  REQUIRE_DEVICE();
  TempDir dir("profile-radii");
  writeMeshScene(dir);
  for (const std::string& file : {(dir / "scene.toml").string(), demoScene()}) {
    const Scene scene = loadScene(file);
    const CpuRenderer cpu(scene);
    const std::vector<double> mine =
        sceneInfluenceRadii(cpu.scene(), cpu.spacetime(), cpu.camera().pixelAngle());
    const VulkanRenderer gpu(scene);
    const std::vector<double>& theirs = gpu.influenceRadii();
    ASSERT_EQ(mine.size(), theirs.size()) << file;
    for (std::size_t k = 0; k < mine.size(); ++k)
      EXPECT_NEAR(mine[k], theirs[k], 1e-9 * theirs[k]) << file;
  }
}

TEST(Profile, VulkanFatesMatchTheExrAndStepsAddUp) {
  REQUIRE_DEVICE();
  TempDir dir("profile-vk");
  const auto log = dir / "log.txt";
  // The demo scene: a disk, two spheres and a light (shadow rays).
  ASSERT_EQ(testing::runBendray("profile " + quoted(demoScene()) +
                                    " --backend vulkan --width 32 --height 18 -q -o " +
                                    quoted((dir / "demo").string()),
                                log),
            0)
      << testing::readText(log);
  nlohmann::json p = nlohmann::json::parse(testing::readText(dir / "demo" / "profile.json"));
  EXPECT_EQ(p["backend"], "vulkan");
  ExrCounts exr = countExr(dir / "demo" / "render.exr");
  expectFatesMatch(p, exr);
  long long pixels = 0;
  for (const auto& [fate, count] : p["fates"].items()) pixels += count.get<long long>();
  EXPECT_EQ(pixels, 32 * 18);
  const auto& r = p["influence_regions"];
  ASSERT_TRUE(r["measured"].get<bool>());
  EXPECT_EQ(r["steps_inside"].get<long long>() + r["steps_outside"].get<long long>(),
            r["steps_total"].get<long long>());
  EXPECT_EQ(static_cast<double>(r["steps_total"].get<long long>()), exr.steps);
  EXPECT_EQ(r["steps_total"].get<long long>(), p["render"]["steps"].get<long long>());
  EXPECT_GE(r["straight_queries"].get<long long>(), 0);
  EXPECT_GT(r["secondary_queries"].get<long long>(), 0);  // shadow rays toward the light
  EXPECT_EQ(r["primary_queries"].get<long long>() + r["secondary_queries"].get<long long>(),
            p["render"]["scene_queries"].get<long long>());
  EXPECT_GT(p["time_split"]["gpu_ms"].get<double>(), 0.0);
  EXPECT_TRUE(p["time_split"]["primary_rendered_separately"].get<bool>());
  EXPECT_EQ(p["slowest_percent"]["pixels"].size(), 6u);  // ceil(1% of 576)
  const auto& split = p["time_split"];
  if (split["clocked"].get<bool>()) {  // the device has VK_KHR_shader_clock (lavapipe does)
    const double integration = split["integration_fraction"].get<double>();
    const double intersection = split["intersection_fraction"].get<double>();
    EXPECT_GT(integration, 0.0);
    EXPECT_GT(intersection, 0.0);
    // Queries and steps are parts of an invocation's cycles: together no more than all.
    EXPECT_GE(split["other_fraction"].get<double>(), -1e-9);
    EXPECT_NEAR(split["integration_ms"].get<double>(), integration * split["gpu_ms"].get<double>(),
                1e-9);
    EXPECT_TRUE(std::filesystem::exists(dir / "demo" / "gpu_cycles_heatmap.png"));
  } else {
    EXPECT_TRUE(split["integration_fraction"].is_null());
    EXPECT_FALSE(split["clock_note"].get<std::string>().empty());
  }

  // The Schwarzschild checker: the camera (30 M) is inside the region and nothing is in
  // the way, so every escaping ray makes exactly one straight query, to infinity.
  ASSERT_EQ(testing::runBendray("profile " +
                                    quoted(std::string(BENDRAY_SOURCE_DIR) +
                                           "/scenes/validation/schwarzschild_checker.toml") +
                                    " --backend vulkan --width 24 --height 18 -q -o " +
                                    quoted((dir / "bh").string()),
                                log),
            0)
      << testing::readText(log);
  p = nlohmann::json::parse(testing::readText(dir / "bh" / "profile.json"));
  exr = countExr(dir / "bh" / "render.exr");
  expectFatesMatch(p, exr);
  EXPECT_GT(exr.fates[0], 0);
  EXPECT_GT(exr.fates[1], 0);
  EXPECT_EQ(p["influence_regions"]["straight_queries"].get<long long>(), exr.fates[0]);
  EXPECT_EQ(p["influence_regions"]["secondary_queries"].get<long long>(), 0);
  EXPECT_FALSE(p["time_split"]["primary_rendered_separately"].get<bool>());
}

// Uniform mode marches everywhere inside the world sphere, so part of its steps start
// outside every region; the kernel counts them per pixel. Adaptive mode has none.
TEST(Profile, VulkanUniformModeCountsTheStepsOutsideTheRegions) {
  REQUIRE_DEVICE();
  const std::string file =
      std::string(BENDRAY_SOURCE_DIR) + "/scenes/validation/schwarzschild_checker.toml";
  const Scene scene = loadScene(file, {"render.width=16", "render.height=12",
                                       "vulkan.mode=\"uniform\"", "vulkan.uniform_step=1.0"});
  ProfileOptions options;
  options.backend = "vulkan";
  const ProfileResult p = profileScene(scene, options);
  ASSERT_TRUE(p.regions.measured);
  EXPECT_GT(p.regions.inside, 0);
  EXPECT_GT(p.regions.outside, 0);
  EXPECT_EQ(p.regions.inside + p.regions.outside, p.regions.total);
  double perPixel = 0;
  for (float v : p.regions.outsidePerPixel) perPixel += v;
  EXPECT_EQ(perPixel, static_cast<double>(p.regions.outside));
  const nlohmann::json j = toJson(p);
  EXPECT_EQ(j["influence_regions"]["steps_outside"].get<long long>(), p.regions.outside);
  EXPECT_EQ(j["render"]["mode"], "uniform");

  const ProfileResult a =
      profileScene(loadScene(file, {"render.width=16", "render.height=12"}), options);
  ASSERT_TRUE(a.regions.measured);
  EXPECT_GT(a.regions.total, 0);
  EXPECT_EQ(a.regions.outside, 0);
  EXPECT_EQ(a.regions.inside, a.regions.total);
}

TEST(Sweep, TheVulkanExampleLoads) {
  const SweepSpec spec =
      loadSweep(std::string(BENDRAY_SOURCE_DIR) + "/scenes/sweeps/vulkan_adaptive_uniform.toml");
  ASSERT_EQ(spec.configs.size(), 14u);
  EXPECT_EQ(spec.configs[0].backend, "cpu");
  for (std::size_t k = 1; k < spec.configs.size(); ++k)
    EXPECT_EQ(spec.configs[k].backend, "vulkan") << k;
  EXPECT_EQ(spec.configs.back().get("vulkan.precision"), "fp64");
}

// A Vulkan row is skipped only where no Vulkan device exists at all; with one, a row the
// backend cannot render (here a device index past the list) ends the sweep with a
// RuntimeError (exit 1) instead of a quiet "skipped". The loader is pointed at no driver
// (VK_DRIVER_FILES, VK_ICD_FILENAMES) to see the first case on a machine with a device.
TEST(Sweep, VulkanRowsAreSkippedOnlyWithoutAnyDevice) {
  TempDir dir("sweep-vk-skip");
  testing::writeText(dir / "scene.toml", testing::schwarzschildScene(8, 6));
  testing::writeText(dir / "sweep.toml",
                     "scene = \"scene.toml\"\nruns = 1\n[[grid]]\nbackend = \"vulkan\"\n"
                     "vulkan.device = 999\n");
  if (haveDevice()) {
    EXPECT_THROW(testing::quietSweep(loadSweep(dir / "sweep.toml"), dir / "out-device"),
                 RuntimeError);
  }
  const std::string noDriver = (dir / "no-driver.json").string();
  std::vector<std::pair<const char*, std::optional<std::string>>> saved;
  for (const char* name : {"VK_DRIVER_FILES", "VK_ICD_FILENAMES"}) {
    const char* value = std::getenv(name);
    saved.emplace_back(name, value ? std::optional<std::string>(value) : std::nullopt);
    setenv(name, noDriver.c_str(), 1);
  }
  const bool deviceLeft = haveDevice();
  const SweepOutcome out = testing::quietSweep(loadSweep(dir / "sweep.toml"), dir / "out");
  for (const auto& [name, value] : saved) {
    if (value) setenv(name, value->c_str(), 1);
    else unsetenv(name);
  }
  ASSERT_FALSE(deviceLeft) << "the loader still finds a driver";
  ASSERT_EQ(out.rows.size(), 1u);
  EXPECT_FALSE(out.rows[0].rendered);
  EXPECT_EQ(out.rows[0].note.rfind("skipped: no Vulkan device", 0), 0u) << out.rows[0].note;
  const auto csv = parseCsv(readWholeFile(out.resultsCsv));
  ASSERT_EQ(csv.size(), 2u);
  std::map<std::string, std::size_t> col;
  for (std::size_t k = 0; k < csv[0].size(); ++k) col[csv[0][k]] = k;
  EXPECT_TRUE(csv[1][col["time_median_s"]].empty());
  EXPECT_EQ(csv[1][col["note"]], out.rows[0].note);
  // Skipped before its reference: nothing was rendered.
  for (const auto& e : std::filesystem::directory_iterator(dir / "out"))
    EXPECT_NE(e.path().extension(), ".exr");
}

// A Vulkan row whose pixels the device cut short (lavapipe's loop cap, docs/vulkan.md)
// says so in its note, in the row and in results.csv; on a GPU the note stays empty.
TEST(Sweep, VulkanRowCutShortByTheDeviceSaysSoInItsNote) {
  REQUIRE_DEVICE();
  TempDir dir("sweep-cap");
  testing::writeText(dir / "sweep.toml",
                     "scene = \"" + std::string(BENDRAY_SOURCE_DIR) +
                         "/scenes/validation/schwarzschild_checker.toml\"\n"
                         "runs = 1\n"
                         "set = [\"render.width=32\", \"render.height=24\"]\n"
                         "[reference]\nintegrator.tolerance = 1e-8\n"
                         "[[grid]]\nbackend = \"vulkan\"\nvulkan.mode = \"uniform\"\n"
                         "vulkan.uniform_step = [0.1, 0.25]\n");
  const SweepOutcome out = testing::quietSweep(loadSweep(dir / "sweep.toml"), dir / "out");
  ASSERT_EQ(out.rows.size(), 2u);
  ASSERT_TRUE(out.rows[0].rendered) << out.rows[0].note;
  // Whether the device cut the fine row short is what it detected, not its name.
  const bool cut = out.rows[0].loopCapPixels > 0;
  EXPECT_EQ(out.rows[0].note.find(std::to_string(out.rows[0].loopCapPixels) +
                                  " of 768 pixels were cut short by") != std::string::npos,
            cut)
      << out.rows[0].note;
  if (!cut) {  // then the rays finished: their fates are the reference's
    EXPECT_LT(out.rows[0].metrics.fateDisagreement, 0.02) << out.rows[0].device;
  }
  EXPECT_EQ(out.rows[1].note, "");  // the step of 0.25 is cut short nowhere
  EXPECT_EQ(out.rows[1].loopCapPixels, 0);
  // The cut row is left out of the order fit, which then has one point and no fit.
  EXPECT_EQ(out.orders.empty(), cut);
  const auto csv = parseCsv(readWholeFile(out.resultsCsv));
  ASSERT_EQ(csv.size(), 3u);
  EXPECT_EQ(csv[1].back(), out.rows[0].note);
  EXPECT_EQ(csv[0].back(), "note");
}

TEST(Sweep, VulkanRowsHaveErrorsAndTimes) {
  REQUIRE_DEVICE();
  TempDir dir("sweep-vk");
  testing::writeText(dir / "scene.toml", testing::schwarzschildScene(24, 18));
  testing::writeText(dir / "sweep.toml", R"(scene = "scene.toml"
runs = 2
[reference]
integrator.tolerance = 1e-12
[[grid]]
backend = ["cpu", "vulkan"]
integrator.method = "rk4"
integrator.step = 0.1
[[grid]]
backend = "vulkan"
vulkan.mode = "uniform"
vulkan.uniform_step = [1.0, 0.5]
vulkan.precision = "fp32"
)");
  const SweepSpec spec = loadSweep(dir / "sweep.toml");
  ASSERT_EQ(spec.configs.size(), 4u);
  const SweepOutcome out = testing::quietSweep(spec, dir / "out");
  ASSERT_EQ(out.rows.size(), 4u);
  for (const SweepRow& r : out.rows) {
    ASSERT_TRUE(r.rendered) << r.note;
    EXPECT_EQ(r.note, "");  // no device cuts these short
    EXPECT_GT(r.timeMedian, 0);
    EXPECT_GT(r.steps, 0);
    EXPECT_GT(r.metrics.escapeErrorPixels.count, 200);  // most of the 432 pixels escape
    EXPECT_TRUE(std::isfinite(r.metrics.escapeErrorPixels.mean));
    EXPECT_LT(r.metrics.fateDisagreement, 0.1);
  }
  EXPECT_EQ(out.rows[0].method, "rk4");
  EXPECT_TRUE(std::isnan(out.rows[0].gpuMsMedian));
  EXPECT_EQ(out.rows[1].method, "vulkan adaptive rk4 fp32");
  EXPECT_EQ(out.rows[2].method, "vulkan uniform fp32");
  for (std::size_t k = 1; k < 4; ++k) {
    EXPECT_GT(out.rows[k].gpuMsMedian, 0);
    EXPECT_LE(out.rows[k].gpuMsMin, out.rows[k].gpuMsMedian);
    EXPECT_FALSE(out.rows[k].device.empty());
  }
  // The same rk4 step inside the region: the GPU is as accurate as the CPU, to float.
  EXPECT_LT(out.rows[1].metrics.escapeErrorPixels.mean,
            3 * out.rows[0].metrics.escapeErrorPixels.mean + 1e-3);
  // Uniform mode: halving the step lowers the error and doubles the steps.
  EXPECT_LT(out.rows[3].metrics.escapeErrorPixels.mean, out.rows[2].metrics.escapeErrorPixels.mean);
  EXPECT_GT(out.rows[3].steps, out.rows[2].steps * 3 / 2);

  const auto csv = parseCsv(readWholeFile(out.resultsCsv));
  ASSERT_EQ(csv.size(), 5u);
  std::map<std::string, std::size_t> col;
  for (std::size_t k = 0; k < csv[0].size(); ++k) col[csv[0][k]] = k;
  for (const char* name :
       {"method", "gpu_ms_median", "gpu_ms_min", "device", "vulkan.mode", "vulkan.uniform_step"})
    ASSERT_TRUE(col.count(name)) << name;
  EXPECT_TRUE(csv[1][col["gpu_ms_median"]].empty());
  for (std::size_t r = 2; r < csv.size(); ++r) {
    EXPECT_FALSE(csv[r][col["gpu_ms_median"]].empty()) << r;
    EXPECT_FALSE(csv[r][col["escape_px_mean"]].empty()) << r;
    EXPECT_EQ(csv[r][col["backend"]], "vulkan");
  }
  EXPECT_EQ(csv[3][col["vulkan.uniform_step"]], "1");
  std::map<std::string, double> order;
  for (const OrderFit& f : out.orders) order[f.key] = f.order;
  EXPECT_TRUE(order.count("vulkan.uniform_step"));
}

}  // namespace
}  // namespace bendray
