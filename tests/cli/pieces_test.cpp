// Pieces of a render and their merge (docs/scale.md): tiles merged into the frame one
// process renders, bit for bit in every channel and byte for byte as PNG; camera paths
// and their frames; sweep rows merged into the sweep's table; `bendray slurm --dry-run`.
#include "analysis/pieces.h"
#include "common/process.h"
#include "common/temp_dir_test.h"
#include "image/image_io.h"
#include "scene/camera_path.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

namespace fs = std::filesystem;
using bendray::Aov;
using bendray::Film;

namespace {

using bendray::testing::RunResult;

RunResult run(const std::string& args) { return bendray::testing::runBendray(args); }

using bendray::testing::bytesOf;

// Every channel bit for bit, and the metadata but bendray:seconds.
void expectSameFilm(const Film& a, const Film& b, const std::string& what) {
  ASSERT_EQ(a.width(), b.width()) << what;
  ASSERT_EQ(a.height(), b.height()) << what;
  EXPECT_EQ(a.hasHitPoints, b.hasHitPoints) << what;
  for (int c = 0; c < bendray::kAovCount; ++c) {
    const auto& pa = a.plane(static_cast<Aov>(c));
    const auto& pb = b.plane(static_cast<Aov>(c));
    ASSERT_EQ(pa.size(), pb.size());
    EXPECT_EQ(std::memcmp(pa.data(), pb.data(), pa.size() * sizeof(float)), 0)
        << what << ": channel " << bendray::kAovNames[c] << " differs";
  }
  auto ma = a.metadata, mb = b.metadata;
  ma.erase("bendray:seconds");
  mb.erase("bendray:seconds");
  EXPECT_EQ(ma, mb) << what;
}

class Pieces : public bendray::testing::TempDirTest {
 protected:
  Pieces() : TempDirTest("bendray_pieces_") {}
  std::string demo() const { return std::string(BENDRAY_SOURCE_DIR) + "/scenes/demo.toml"; }
};

// Three uneven row bands (25 rows), rendered at different thread counts.
TEST_F(Pieces, MergedTilesEqualTheSingleRenderInEveryChannelAndThePngByteForByte) {
  const std::string size = " --width 40 --height 25 --quiet";
  ASSERT_EQ(
      run("render " + demo() + size + " --threads 2 -o " + (dir_ / "one.exr").string()).status, 0);
  ASSERT_EQ(run("render " + demo() + size + " -o " + (dir_ / "one.png").string()).status, 0);
  std::string pieces;
  for (int k = 0; k < 3; ++k) {
    const fs::path piece = dir_ / ("tile" + std::to_string(k) + ".exr");
    const RunResult r = run("render " + demo() + size + " --threads " + std::to_string(k + 1) +
                            " --tile " + std::to_string(k) + "/3 -o " + piece.string());
    ASSERT_EQ(r.status, 0) << r.output;
    const Film band = bendray::readFilm(piece);
    const bendray::RowBand rows = bendray::tileRows(k, 3, 25);
    EXPECT_EQ(band.height(), rows.end - rows.begin);
    EXPECT_EQ(band.metadata.at("bendray:tile"), std::to_string(k) + "/3");
    EXPECT_EQ(band.metadata.at("bendray:tile_window"),
              "0," + std::to_string(rows.begin) + ",40," + std::to_string(rows.end));
    EXPECT_EQ(band.metadata.at("bendray:version"), BENDRAY_VERSION);
    EXPECT_EQ(band.metadata.at("bendray:scene_hash").size(), 16u);
    pieces += " " + piece.string();
  }
  // Given in any order.
  const RunResult merged =
      run("merge -o " + (dir_ / "merged.exr").string() + " " + (dir_ / "tile2.exr").string() + " " +
          (dir_ / "tile0.exr").string() + " " + (dir_ / "tile1.exr").string());
  ASSERT_EQ(merged.status, 0) << merged.output;
  ASSERT_EQ(run("merge -q -o " + (dir_ / "merged.png").string() + pieces).status, 0);
  const Film one = bendray::readFilm(dir_ / "one.exr");
  const Film m = bendray::readFilm(dir_ / "merged.exr");
  expectSameFilm(one, m, "merged against single");
  EXPECT_GT(std::stoll(m.metadata.at("bendray:steps")), 1000);
  EXPECT_EQ(bytesOf(dir_ / "one.png"), bytesOf(dir_ / "merged.png"));
}

TEST_F(Pieces, MergeRefusesMissingTilesAndPiecesOfAnotherSceneOrBuildWritingNothing) {
  const std::string size = " --width 24 --height 12 --quiet";
  for (int k = 0; k < 4; k += 2)
    ASSERT_EQ(run("render " + demo() + size + " --tile " + std::to_string(k) + "/4 -o " +
                  (dir_ / ("t" + std::to_string(k) + ".exr")).string())
                  .status,
              0);
  const fs::path out = dir_ / "out.exr";
  RunResult r = run("merge -o " + out.string() + " " + (dir_ / "t0.exr").string() + " " +
                    (dir_ / "t2.exr").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("2 of 4 tiles missing"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("tile 1/4"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("tile 3/4"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));

  // Tile 1 of another scene (another override), tile 3 of another build.
  ASSERT_EQ(run("render " + demo() + size + " --set camera.fov=41 --tile 1/4 -o " +
                (dir_ / "t1.exr").string())
                .status,
            0);
  ASSERT_EQ(run("render " + demo() + size + " --tile 3/4 -o " + (dir_ / "t3.exr").string()).status,
            0);
  r = run("merge -o " + out.string() + " " + (dir_ / "t0.exr").string() + " " +
          (dir_ / "t1.exr").string() + " " + (dir_ / "t2.exr").string() + " " +
          (dir_ / "t3.exr").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("t1.exr"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("another scene"), std::string::npos) << r.output;
  ASSERT_EQ(run("render " + demo() + size + " --tile 1/4 -o " + (dir_ / "t1.exr").string()).status,
            0);
  Film other = bendray::readFilm(dir_ / "t3.exr");
  other.metadata["bendray:version"] = "0.0.1";
  bendray::writeFilm(other, dir_ / "t3.exr");
  r = run("merge -o " + out.string() + " " + (dir_ / "t0.exr").string() + " " +
          (dir_ / "t1.exr").string() + " " + (dir_ / "t2.exr").string() + " " +
          (dir_ / "t3.exr").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("t3.exr"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("another build"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  // A whole render is no tile.
  ASSERT_EQ(run("render " + demo() + size + " -o " + (dir_ / "whole.exr").string()).status, 0);
  r = run("merge -o " + out.string() + " " + (dir_ / "whole.exr").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("not a tile"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(Pieces, BadTilesExitWithStatusTwoAndCompletePiecesAreSkipped) {
  const std::string size = " --width 24 --height 12 --quiet";
  for (const char* bad : {"4/4", "-1/4", "1", "a/b", "0/0"}) {
    const RunResult r =
        run("render " + demo() + size + " --tile " + bad + " -o " + (dir_ / "t.exr").string());
    EXPECT_EQ(r.status, 2) << bad;
    EXPECT_NE(r.output.find("--tile"), std::string::npos) << r.output;
  }
  EXPECT_EQ(run("render " + demo() + size + " --tile 0/2 -o " + (dir_ / "t.png").string()).status,
            2);
  EXPECT_EQ(run("render " + demo() + size + " --tile 0/2 --backend vulkan -o " +
                (dir_ / "t.exr").string())
                .status,
            2);
  EXPECT_EQ(run("render " + demo() + size + " --tile 0/13 -o " + (dir_ / "t.exr").string()).status,
            2);
  EXPECT_FALSE(fs::exists(dir_ / "t.exr"));

  const fs::path piece = dir_ / "t.exr";
  ASSERT_EQ(run("render " + demo() + size + " --tile 1/2 -o " + piece.string()).status, 0);
  const auto written = fs::last_write_time(piece);
  const RunResult again =
      run("render " + demo() + " --width 24 --height 12 --tile 1/2 --skip-complete -o " +
          piece.string());
  EXPECT_EQ(again.status, 0);
  EXPECT_NE(again.output.find("complete, skipped"), std::string::npos) << again.output;
  EXPECT_EQ(fs::last_write_time(piece), written);
  // Another scene (an override) is not complete: rendered again.
  const RunResult other =
      run("render " + demo() +
          " --width 24 --height 12 --set render.seed=5 --tile 1/2 --skip-complete -o " +
          piece.string());
  EXPECT_EQ(other.status, 0);
  EXPECT_EQ(other.output.find("complete, skipped"), std::string::npos) << other.output;
}

TEST(CameraPath, CatmullRomIsExactForQuadraticMotionAndPassesThroughKeyframes) {
  // position.x = t^2 at t = 0, 1, 2, 3: the tangents (p[k+1] - p[k-1]) / 2 are the exact
  // derivatives at t = 1 and 2, and a cubic Hermite with exact end derivatives reproduces
  // a quadratic: x(1.5) = 2.25.
  bendray::CameraPath path;
  for (int k = 0; k < 4; ++k) {
    bendray::CameraKeyframe key;
    key.time = k;
    key.position = {k * k, 2, -30};
    key.lookAt = {0, 0, 0};
    key.fov = 30 + 10 * k;
    path.keyframes.push_back(key);
  }
  EXPECT_NEAR(path.at(1.5).position.x, 2.25, 1e-12);
  EXPECT_NEAR(path.at(1.25).position.x, 1.5625, 1e-12);
  EXPECT_DOUBLE_EQ(path.at(2).position.x, 4);
  EXPECT_DOUBLE_EQ(path.at(1.5).fov, 45);
  EXPECT_DOUBLE_EQ(path.at(-1).position.x, 0);  // clamped
  EXPECT_DOUBLE_EQ(path.at(9).position.x, 9);
  path.interpolation = bendray::PathInterpolation::Linear;
  EXPECT_NEAR(path.at(1.5).position.x, 2.5, 1e-12);
  path.fps = 2;
  EXPECT_EQ(path.frameCount(), 7);  // t = 0, 0.5, ..., 3
  EXPECT_DOUBLE_EQ(path.frameTime(3), 1.5);
}

TEST_F(Pieces, PathFramesAreTheRendersOfTheInterpolatedCamera) {
  // fps 2 over 1 s: frames at t = 0, 0.5, 1; linear, so frame 1 sits halfway.
  const fs::path path = write("path.toml", R"(fps = 2
interpolation = "linear"
[[keyframes]]
time = 0
position = [0, 3, -30]
look_at = [0, 0, 0]
[[keyframes]]
time = 1
position = [4, 3, -30]
look_at = [0, 0, 0]
fov = 50
)");
  const std::string size = " --width 24 --height 14 --quiet";
  const RunResult r = run("render " + demo() + size + " --path " + path.string() + " -o " +
                          (dir_ / "frames").string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (int f = 0; f < 3; ++f)
    EXPECT_TRUE(fs::exists(dir_ / "frames" / ("frame-000" + std::to_string(f) + ".exr")));
  EXPECT_FALSE(fs::exists(dir_ / "frames" / "frame-0003.exr"));
  ASSERT_EQ(
      run("render " + demo() + size + " --set camera.position=[2,3,-30] --set camera.fov=45 -o " +
          (dir_ / "mid.exr").string())
          .status,
      0);
  const Film frame = bendray::readFilm(dir_ / "frames" / "frame-0001.exr");
  const Film mid = bendray::readFilm(dir_ / "mid.exr");
  EXPECT_EQ(frame.metadata.at("bendray:frame"), "1");
  EXPECT_EQ(frame.metadata.at("bendray:camera_position"),
            mid.metadata.at("bendray:camera_position"));
  for (int c = 0; c < bendray::kAovCount; ++c)
    EXPECT_EQ(frame.plane(static_cast<Aov>(c)), mid.plane(static_cast<Aov>(c)))
        << bendray::kAovNames[c];

  // --frames 1:2 into a pattern, and a re-run skips them.
  const std::string pattern = (dir_ / "p" / "f%03d.exr").string();
  ASSERT_EQ(
      run("render " + demo() + size + " --path " + path.string() + " --frames 1:2 -o " + pattern)
          .status,
      0);
  EXPECT_FALSE(fs::exists(dir_ / "p" / "f000.exr"));
  EXPECT_TRUE(fs::exists(dir_ / "p" / "f001.exr"));
  EXPECT_TRUE(fs::exists(dir_ / "p" / "f002.exr"));
  const RunResult again = run("render " + demo() + " --width 24 --height 14 --path " +
                              path.string() + " --frames 1: --skip-complete -o " + pattern);
  EXPECT_EQ(again.status, 0);
  EXPECT_NE(again.output.find("f002.exr: complete, skipped"), std::string::npos) << again.output;
  EXPECT_EQ(
      run("render " + demo() + size + " --path " + path.string() + " --frames 2:3 -o " + pattern)
          .status,
      2);
}

TEST_F(Pieces, VulkanRendersTheFramesOfAPath) {
  const fs::path path =
      write("path.toml",
            "fps = 1\n[[keyframes]]\ntime = 0\nposition = [0, 3, -30]\nlook_at = [0, 0, 0]\n"
            "[[keyframes]]\ntime = 1\nposition = [3, 3, -30]\nlook_at = [0, 0, 0]\n");
  const RunResult r =
      run("render " + demo() + " --width 32 --height 18 --quiet --backend vulkan --path " +
          path.string() + " -o " + (dir_ / "v%02d.exr").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const Film f0 = bendray::readFilm(dir_ / "v00.exr");
  const Film f1 = bendray::readFilm(dir_ / "v01.exr");
  EXPECT_EQ(f0.metadata.at("bendray:backend"), "vulkan");
  EXPECT_EQ(f1.metadata.at("bendray:frame"), "1");
  EXPECT_NE(f0.plane(Aov::R), f1.plane(Aov::R)) << "the camera moved";
}

TEST_F(Pieces, BadPathFilesNameFileLineAndKey) {
  struct Case {
    const char* text;
    int line;
    const char* key;
  };
  const Case cases[] = {
      {"[[keyframes]]\ntime = 0\nposition = [0, 3, -30]\n", 1, "keyframes.0.look_at"},
      {"[[keyframes]]\ntime = 0\nposition = [0, 3, -30]\nlook_at = [0, 0, 0]\n[[keyframes]]\ntime = 0\n"
       "position = [1, 3, -30]\nlook_at = [0, 0, 0]\n",
       6, "keyframes.1.time"},
      {"fps = 0\n[[keyframes]]\ntime = 0\nposition = [0, 3, -30]\nlook_at = [0, 0, 0]\n", 1, "fps"},
      {"[[keyframes]]\ntime = 0\nposition = [0, 3]\nlook_at = [0, 0, 0]\n", 3,
       "keyframes.0.position"},
      {"[[keyframes]]\ntime = 0\nposition = [0, 3, -30]\nlook_at = [0, 0, 0]\nfov = 200\n", 5,
       "keyframes.0.fov"},
      {"speed = 3\n[[keyframes]]\ntime = 0\nposition = [0, 3, -30]\nlook_at = [0, 0, 0]\n", 1,
       "speed"},
  };
  int k = 0;
  for (const Case& c : cases) {
    const fs::path path = write("bad" + std::to_string(k++) + ".toml", c.text);
    const RunResult r = run("render " + demo() + " --width 8 --height 4 --quiet --path " +
                            path.string() + " -o " + (dir_ / "out").string());
    EXPECT_EQ(r.status, 2) << c.text << r.output;
    EXPECT_NE(r.output.find(path.filename().string() + ":" + std::to_string(c.line)),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find(c.key), std::string::npos) << r.output;
  }
  EXPECT_FALSE(fs::exists(dir_ / "out" / "frame-0000.exr"));
}

// A sweep of three configurations in two pieces merges into the table one sweep writes.
TEST_F(Pieces, SweepRowsMergeIntoTheTableOfOneSweep) {
  const fs::path sweep = write("sweep.toml", "scene = \"" + demo() + R"("
runs = 1
set = ["render.width=16", "render.height=10"]
[reference]
integrator.tolerance = 1e-10
[[grid]]
integrator.method = "rk4"
integrator.step = [0.2, 0.1, 0.05]
)");
  ASSERT_EQ(
      run("sweep " + sweep.string() + " -o " + (dir_ / "whole").string() + " --quiet --no-charts")
          .status,
      0);
  ASSERT_EQ(run("sweep " + sweep.string() + " -o " + (dir_ / "a").string() + " --quiet --rows 0:1")
                .status,
            0);
  EXPECT_TRUE(fs::exists(dir_ / "a" / "sweep-piece-000-001.json"));
  EXPECT_FALSE(fs::exists(dir_ / "a" / "results.csv"));
  const fs::path out = dir_ / "merged";
  RunResult r = run("merge --no-charts -o " + out.string() + " " + (dir_ / "a").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("configuration 2"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "results.csv"));
  ASSERT_EQ(
      run("sweep " + sweep.string() + " -o " + (dir_ / "b").string() + " --quiet --rows 2").status,
      0);
  const RunResult skipped = run("sweep " + sweep.string() + " -o " + (dir_ / "b").string() +
                                " --rows 2: --skip-complete");
  EXPECT_NE(skipped.output.find("complete, skipped"), std::string::npos) << skipped.output;
  EXPECT_EQ(run("sweep " + sweep.string() + " -o " + (dir_ / "b").string() + " --rows 3").status,
            2);
  r = run("merge --no-charts -o " + out.string() + " " + (dir_ / "a").string() + " " +
          (dir_ / "b" / "sweep-piece-002-002.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  // Every column but the timings is the single sweep's.
  auto table = [](const fs::path& csv) {
    std::ifstream in(csv);
    std::vector<std::vector<std::string>> rows;
    std::string line;
    while (std::getline(in, line)) {
      std::vector<std::string> fields;
      std::stringstream ss(line);
      std::string f;
      while (std::getline(ss, f, ',')) fields.push_back(f);
      rows.push_back(fields);
    }
    return rows;
  };
  const auto whole = table(dir_ / "whole" / "results.csv");
  const auto merged = table(out / "results.csv");
  ASSERT_EQ(whole.size(), 4u);
  ASSERT_EQ(merged.size(), whole.size());
  ASSERT_EQ(merged[0], whole[0]);
  for (std::size_t row = 1; row < whole.size(); ++row) {
    ASSERT_EQ(merged[row].size(), whole[row].size());
    for (std::size_t c = 0; c < whole[row].size(); ++c) {
      if (whole[0][c] == "time_median_s" || whole[0][c] == "time_min_s") continue;
      EXPECT_EQ(merged[row][c], whole[row][c]) << whole[0][c] << " of row " << row;
    }
  }
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_EQ(bytesOf(out / "images" / "config-002-test.png"),
            bytesOf(dir_ / "whole" / "images" / "config-002-test.png"));
  EXPECT_EQ(bytesOf(out / "summary.json"), bytesOf(dir_ / "whole" / "summary.json"));
}

TEST_F(Pieces, SlurmDryRunWritesTheArrayAndMergeScripts) {
  const fs::path out = dir_ / "big.exr";
  RunResult r =
      run("slurm render " + demo() + " --width 32 --height 16 --tiles 4 -o " + out.string() +
          " --cpus-per-task 8 --partition cpu --time 10:00 --sbatch=--account=lab --dry-run");
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path job = dir_ / "big.slurm";
  const std::string array = bytesOf(job / "array.sh");
  EXPECT_NE(array.find("#SBATCH --cpus-per-task=8"), std::string::npos) << array;
  EXPECT_NE(array.find("#SBATCH --partition=cpu"), std::string::npos) << array;
  EXPECT_NE(array.find("SLURM_CPUS_PER_TASK"), std::string::npos) << array;
  EXPECT_NE(array.find("--tile \"$task/4\""), std::string::npos) << array;
  EXPECT_NE(array.find("--skip-complete"), std::string::npos) << array;
  EXPECT_NE(r.output.find("sbatch --parsable --array=0-3 --account=lab"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("--dependency=afterok:"), std::string::npos) << r.output;
  EXPECT_NE(bytesOf(job / "merge.sh").find("merge --manifest"), std::string::npos);
  const nlohmann::json manifest = nlohmann::json::parse(bytesOf(job / "job.json"));
  EXPECT_EQ(manifest.at("kind"), "tiles");
  EXPECT_EQ(manifest.at("tasks").size(), 4u);

  // Tile 2 already complete: only the others are submitted.
  ASSERT_EQ(run("render " + demo() + " --width 32 --height 16 --tile 2/4 -q -o " +
                (job / "pieces" / "tile-2-of-4.exr").string())
                .status,
            0);
  r = run("slurm render " + demo() + " --width 32 --height 16 --tiles 4 -o " + out.string() +
          " --dry-run");
  EXPECT_NE(r.output.find("--array=0-1,3 "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 complete, 3 to run"), std::string::npos) << r.output;
  // The merge names the tasks of the missing tiles.
  r = run("merge --manifest " + (job / "job.json").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("tile 0/4 (Slurm task 0 was never submitted)"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out));

  // A GPU animation: frames with the Vulkan backend, two a task.
  const fs::path path =
      write("path.toml",
            "fps = 4\n[[keyframes]]\ntime = 0\nposition = [0, 3, -30]\nlook_at = [0, 0, 0]\n"
            "[[keyframes]]\ntime = 1\nposition = [3, 3, -30]\nlook_at = [0, 0, 0]\n");
  r = run("slurm render " + demo() + " --path " + path.string() + " --per-task 2 --gres gpu:1 -o " +
          (dir_ / "anim").string() + " --dry-run");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string frames = bytesOf(dir_ / "anim" / "slurm" / "array.sh");
  EXPECT_NE(frames.find("#SBATCH --gres=gpu:1"), std::string::npos) << frames;
  EXPECT_NE(frames.find("--backend vulkan"), std::string::npos) << frames;
  EXPECT_NE(frames.find("--frames \"$first:$last\""), std::string::npos) << frames;
  EXPECT_NE(r.output.find("--array=0-2 "), std::string::npos)
      << r.output;  // frames 0..4, two a task

  EXPECT_EQ(run("slurm render " + demo() + " --tiles 4 --backend vulkan -o " + out.string() +
                " --dry-run")
                .status,
            2);
  EXPECT_EQ(run("slurm render " + demo() + " -o " + out.string() + " --dry-run").status, 2);
}

}  // namespace
