// Sweeps on a small Schwarzschild scene: errors fall with the step and the tolerance,
// rk4's fitted order is near 4, the reference is cached, the table is complete.
#include "analysis/sweep.h"
#include "analysis/report.h"
#include "analysis/text_files.h"
#include "analysis_test_util.h"
#include "core/build_id.h"
#include "core/error.h"
#include "image/image_io.h"

#include <gtest/gtest.h>

#include <map>

namespace bendray {
namespace {

using testing::TempDir;

const char* kSweep = R"(scene = "scene.toml"
runs = 1

[reference]
integrator.method = "dopri5"
integrator.tolerance = 1e-12

[[grid]]
integrator.method = ["rk4"]
integrator.step = [0.2, 0.1, 0.05]

[[grid]]
integrator.method = "dopri5"
integrator.tolerance = [1e-4, 1e-5, 1e-6, 1e-7]
)";

class SweepTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::writeText(dir / "scene.toml", testing::schwarzschildScene(32, 24));
    testing::writeText(dir / "sweep.toml", kSweep);
  }
  TempDir dir{"sweep"};
};

TEST_F(SweepTest, ErrorsFallAndRk4HasOrderFour) {
  const SweepSpec spec = loadSweep(dir / "sweep.toml");
  ASSERT_EQ(spec.configs.size(), 7u);
  EXPECT_EQ(spec.keys, (std::vector<std::string>{"integrator.method", "integrator.step",
                                                 "integrator.tolerance"}));
  const SweepOutcome out = testing::quietSweep(spec, dir / "out");
  ASSERT_EQ(out.rows.size(), 7u);
  for (const SweepRow& r : out.rows) {
    ASSERT_TRUE(r.rendered);
    EXPECT_EQ(r.metrics.width, 32);
    EXPECT_GT(r.steps, 0);
    EXPECT_GT(r.metrics.escapeErrorPixels.count, 500);  // most of the 768 pixels escape
  }
  // rk4: h halves, the error falls by about 2^4 each time.
  for (int k = 1; k < 3; ++k) {
    const double ratio =
        out.rows[k - 1].metrics.escapeErrorPixels.mean / out.rows[k].metrics.escapeErrorPixels.mean;
    EXPECT_GT(ratio, 8.0) << "rk4 step " << out.rows[k].config.get("integrator.step");
    EXPECT_LT(ratio, 40.0);
  }
  // dopri5: each tenfold tighter tolerance lowers the error (and costs steps).
  for (int k = 4; k < 7; ++k) {
    EXPECT_LT(out.rows[k].metrics.escapeErrorPixels.mean,
              0.5 * out.rows[k - 1].metrics.escapeErrorPixels.mean)
        << "dopri5 tolerance " << out.rows[k].config.get("integrator.tolerance");
    EXPECT_GT(out.rows[k].steps, out.rows[k - 1].steps);
  }
  std::map<std::string, double> order;
  for (const OrderFit& f : out.orders) order[f.key + " " + f.series] = f.order;
  ASSERT_TRUE(order.count("integrator.step integrator.method=rk4"));
  EXPECT_GT(order["integrator.step integrator.method=rk4"], 3.3);
  EXPECT_LT(order["integrator.step integrator.method=rk4"], 5.0);
  // Error-per-step control: the global error of dopri5 scales as a power of the
  // tolerance a little below one.
  ASSERT_TRUE(order.count("integrator.tolerance integrator.method=dopri5"));
  EXPECT_GT(order["integrator.tolerance integrator.method=dopri5"], 0.5);
  EXPECT_LT(order["integrator.tolerance integrator.method=dopri5"], 1.2);

  // The table: a header and one line per configuration, every metric filled in.
  const auto csv = parseCsv(readWholeFile(out.resultsCsv));
  ASSERT_EQ(csv.size(), 8u);
  std::map<std::string, std::size_t> col;
  for (std::size_t k = 0; k < csv[0].size(); ++k) col[csv[0][k]] = k;
  for (const char* name :
       {"time_median_s", "time_min_s", "steps", "segment_queries", "rmse", "psnr_db", "ssim",
        "delta_e_mean", "escape_px_mean", "escape_px_p50", "escape_px_p99", "escape_px_max",
        "fate_disagreement", "constraint_max"}) {
    ASSERT_TRUE(col.count(name)) << name;
    for (std::size_t r = 1; r < csv.size(); ++r)
      EXPECT_FALSE(csv[r][col[name]].empty()) << name << " row " << r;
  }
  EXPECT_EQ(csv[1][col["integrator.method"]], "rk4");
  EXPECT_EQ(csv[1][col["integrator.step"]], "0.2");
  EXPECT_EQ(csv[7][col["integrator.tolerance"]], "1e-07");

  // One reference for all (same resolution), reused by a second sweep.
  int references = 0;
  std::filesystem::path refFile;
  for (const auto& e : std::filesystem::directory_iterator(dir / "out"))
    if (e.path().extension() == ".exr") {
      ++references;
      refFile = e.path();
    }
  EXPECT_EQ(references, 1);
  const auto written = std::filesystem::last_write_time(refFile);
  SweepSpec again = loadSweep(dir / "sweep.toml");
  again.configs.resize(1);
  testing::quietSweep(again, dir / "out");
  EXPECT_EQ(std::filesystem::last_write_time(refFile), written);
}

TEST_F(SweepTest, BadSweepFilesNameTheFileLineAndKey) {
  testing::writeText(dir / "bad.toml",
                     "scene = \"scene.toml\"\n[[grid]]\nintegrator.methd = [\"rk4\"]\n");
  try {
    loadSweep(dir / "bad.toml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("methd"), std::string::npos) << e.what();
  }
  testing::writeText(dir / "bad2.toml",
                     "scene = \"missing.toml\"\n[[grid]]\nintegrator.step = [0.1]\n");
  EXPECT_THROW(loadSweep(dir / "bad2.toml"), InputError);
  testing::writeText(dir / "bad3.toml",
                     "scene = \"scene.toml\"\nrun = 2\n[[grid]]\nintegrator.step = [0.1]\n");
  EXPECT_THROW(loadSweep(dir / "bad3.toml"), InputError);
  const auto log = dir / "log.txt";
  EXPECT_EQ(testing::runBendray(
                "sweep " + (dir / "bad.toml").string() + " -o " + (dir / "o").string(), log),
            2);
}

// The cache key covers what the scene text does not hold: a referenced mesh whose
// content changes gets a new reference, an unchanged one keeps the cached file, and the
// key and the build are in the reference EXR's metadata.
TEST_F(SweepTest, ChangingAReferencedFileInvalidatesTheCachedReference) {
  testing::writeText(dir / "tri.obj", "v -4 -4 8\nv 4 -4 8\nv 0 4 8\nf 1 2 3\n");
  testing::writeText(dir / "mesh.toml", testing::schwarzschildScene(16, 12) +
                                            "[[objects]]\ntype = \"mesh\"\npath = \"tri.obj\"\n");
  testing::writeText(dir / "mesh_sweep.toml",
                     "scene = \"mesh.toml\"\nruns = 1\n[reference]\n"
                     "integrator.tolerance = 1e-10\n[[grid]]\nintegrator.tolerance = [1e-6]\n");
  auto referenceOf = [&] {
    const SweepOutcome out =
        testing::quietSweep(loadSweep(dir / "mesh_sweep.toml"), dir / "mesh_out");
    EXPECT_EQ(out.rows.size(), 1u);
    return out.rows.empty() ? std::string() : out.rows[0].referencePng;
  };
  const std::string first = referenceOf();
  ASSERT_EQ(first.rfind("images/reference-", 0), 0u) << first;
  const std::string key = first.substr(17, 16);
  const auto refFile = dir / "mesh_out" / ("reference-" + key + ".exr");
  ASSERT_TRUE(std::filesystem::exists(refFile));
  const Film film = readFilm(refFile);
  EXPECT_EQ(film.metadata.at("bendray:reference_key"), key);
  EXPECT_EQ(film.metadata.at("bendray:build"), buildSourceHash());
  EXPECT_EQ(std::string(buildSourceHash()).size(), 16u);
  const auto written = std::filesystem::last_write_time(refFile);

  EXPECT_EQ(referenceOf(), first) << "nothing changed: the same reference";
  EXPECT_EQ(std::filesystem::last_write_time(refFile), written)
      << "and it was read, not rendered again";

  // Same size, same scene text, one vertex moved: a new reference.
  testing::writeText(dir / "tri.obj", "v -4 -4 8\nv 4 -4 8\nv 1 4 8\nf 1 2 3\n");
  const std::string moved = referenceOf();
  EXPECT_NE(moved, first);
  EXPECT_TRUE(
      std::filesystem::exists(dir / "mesh_out" / ("reference-" + moved.substr(17, 16) + ".exr")));
  // A stale file under the new name (from elsewhere) is not trusted: rendered anew.
  const auto movedFile = dir / "mesh_out" / ("reference-" + moved.substr(17, 16) + ".exr");
  std::filesystem::copy_file(refFile, movedFile, std::filesystem::copy_options::overwrite_existing);
  EXPECT_EQ(referenceOf(), moved);
  EXPECT_EQ(readFilm(movedFile).metadata.at("bendray:reference_key"), moved.substr(17, 16));
}

// The committed sweeps (docs/accuracy.md reproduces its tables and charts from them)
// load, and each fixed-step sweep has the grid tools/fit_fixed_step.py reads: rk4 and
// gl4 at six steps, euler at three.
TEST(SweepFiles, CommittedSweepsLoadWithTheGridsTheirScriptsRead) {
  int fixed = 0;
  for (const auto& e : std::filesystem::directory_iterator(
           std::filesystem::path(BENDRAY_SOURCE_DIR) / "scenes/sweeps")) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() != ".toml" || name.rfind("auto_scene", 0) == 0) continue;
    SCOPED_TRACE(name);
    const bool fixedStep = name.rfind("fixed_step_", 0) == 0;
    fixed += fixedStep;
    SweepSpec spec;
    try {
      spec = loadSweep(e.path());
    } catch (const InputError& error) {
      // A scene of meshes or skies from assets/ (tools/fetch_assets.sh) not fetched here.
      if (std::string(error.what()).find("/assets/") != std::string::npos &&
          std::string(error.what()).find("not found") != std::string::npos)
        continue;
      throw;
    }
    EXPECT_FALSE(spec.configs.empty());
    if (!fixedStep) continue;
    std::map<std::string, int> perMethod;
    for (const SweepConfig& c : spec.configs) ++perMethod[c.get("integrator.method")];
    EXPECT_EQ(perMethod, (std::map<std::string, int>{{"euler", 3}, {"gl4", 6}, {"rk4", 6}}));
  }
  EXPECT_EQ(fixed, 9);
}

TEST_F(SweepTest, WidthAloneKeepsTheAspectRatioAndGetsItsOwnReference) {
  testing::writeText(dir / "res.toml",
                     "scene = \"scene.toml\"\nruns = 1\n[[grid]]\nrender.width = [16, 32]\n"
                     "integrator.tolerance = 1e-6\n");
  const SweepSpec spec = loadSweep(dir / "res.toml");
  ASSERT_EQ(spec.configs.size(), 2u);
  EXPECT_EQ(spec.configs[0].get("render.height"), "12");
  const SweepOutcome out = testing::quietSweep(spec, dir / "res");
  EXPECT_EQ(out.rows[0].metrics.width, 16);
  EXPECT_EQ(out.rows[0].metrics.height, 12);
  EXPECT_EQ(out.rows[1].metrics.width, 32);
  EXPECT_NE(out.rows[0].referencePng, out.rows[1].referencePng);
}

}  // namespace
}  // namespace bendray

namespace bendray {
namespace {

// Hit points in results.csv: a sphere seen past a hole, rk4 at two steps; the hit-point
// error is reported (compare's hit channels) and falls as the step shrinks.
TEST(SweepHits, HitPointColumnsAreFilledAndFallWithTheStep) {
  testing::TempDir dir{"sweep_hits"};
  testing::writeText(
      dir / "scene.toml",
      "[render]\nwidth = 32\nheight = 24\n[camera]\nposition = [0, 0, -30]\nlook_at = [0, 0, 0]\n"
      "up = [0, 1, 0]\nfov = 30\n[spacetime]\nmodel = \"schwarzschild\"\n[[spacetime.masses]]\n"
      "position = [0, 0, 0]\nmass = 1\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 12]\nradius = 5\n"
      "[background]\ntype = \"color\"\ncolor = [0.1, 0.1, 0.1]\n");
  testing::writeText(
      dir / "sweep.toml",
      "scene = \"scene.toml\"\nruns = 1\n[reference]\nintegrator.method = \"dopri5\"\n"
      "integrator.tolerance = 1e-12\n[[grid]]\nintegrator.method = [\"rk4\"]\n"
      "integrator.step = [0.4, 0.1]\n");
  const SweepOutcome out = testing::quietSweep(loadSweep(dir / "sweep.toml"), dir / "out");
  const auto csv = parseCsv(readWholeFile(out.resultsCsv));
  ASSERT_EQ(csv.size(), 3u);
  std::map<std::string, std::size_t> col;
  for (std::size_t k = 0; k < csv[0].size(); ++k) col[csv[0][k]] = k;
  for (const char* name : {"hit_pixels", "hit_px_mean", "hit_px_p50", "hit_px_p99", "hit_px_max"}) {
    ASSERT_TRUE(col.count(name)) << name;
    for (std::size_t r = 1; r < csv.size(); ++r)
      EXPECT_FALSE(csv[r][col[name]].empty()) << name << " row " << r;
  }
  EXPECT_GT(std::stoi(csv[1][col["hit_pixels"]]), 50);
  const double coarse = std::stod(csv[1][col["hit_px_mean"]]),
               fine = std::stod(csv[2][col["hit_px_mean"]]);
  EXPECT_GT(coarse, 0.0);
  EXPECT_LT(fine, coarse);
}

}  // namespace
}  // namespace bendray
