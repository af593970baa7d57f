// A real one-node Slurm cluster (tests/slurm/cluster.sh: munged, slurmctld and slurmd on
// loopback, started here and stopped at the end): `bendray slurm` submits a 4-tile render
// and a 3-frame camera path as job arrays with dependent merges; the merged frame and the
// frames equal the single-process renders bit for bit; a killed task is named by the
// merge and a re-run of the same command completes it. Where the cluster cannot start,
// the tests fail with the daemons' logs.
#include "common/process.h"
#include "image/image_io.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

namespace fs = std::filesystem;
using bendray::testing::bytesOf;
using bendray::testing::RunResult;
using bendray::testing::shell;

namespace {

class Slurm : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cluster_ = fs::temp_directory_path() / ("bendray_slurm_" + std::to_string(::getpid()));
    fs::remove_all(cluster_);
    fs::create_directories(cluster_);
    const RunResult r = shell("bash " + std::string(BENDRAY_SOURCE_DIR) +
                              "/tests/slurm/cluster.sh start " + cluster_.string());
    started_ = r.status == 0;
    startLog_ = r.output;
    ::setenv("SLURM_CONF", (cluster_ / "slurm.conf").c_str(), 1);
    const std::string path =
        std::string(std::getenv("PATH") ? std::getenv("PATH") : "/usr/bin:/bin") +
        ":/usr/sbin:/sbin";
    ::setenv("PATH", path.c_str(), 1);
  }
  static void TearDownTestSuite() {
    shell("bash " + std::string(BENDRAY_SOURCE_DIR) + "/tests/slurm/cluster.sh stop " +
          cluster_.string());
    fs::remove_all(cluster_);
  }
  void SetUp() override {
    ASSERT_TRUE(started_)
        << "the Slurm cluster did not start (tools/setup.sh installs slurm-wlm and munge):\n"
        << startLog_;
    dir_ = cluster_ / ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::create_directories(dir_);
  }

  static std::string bendray(const std::string& args) {
    return std::string(BENDRAY_BINARY) + " " + args;
  }
  static std::string demo() { return std::string(BENDRAY_SOURCE_DIR) + "/scenes/demo.toml"; }

  // The last submission of a job folder: its array and merge job ids.
  static std::pair<std::string, std::string> lastSubmission(const fs::path& jobDir) {
    const nlohmann::json j = nlohmann::json::parse(bytesOf(jobDir / "job.json"));
    const auto& s = j.at("submissions").back();
    return {s.at("array_job").get<std::string>(), s.at("merge_job").get<std::string>()};
  }

  // Waits until none of `jobs` is pending or running (at most 90 s).
  static void waitFor(const std::string& jobs) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(90);
    while (std::chrono::steady_clock::now() < deadline) {
      const RunResult q = shell("squeue -h -j " + jobs + " -o %i");
      if (q.status == 0 && q.output.find_first_not_of(" \n") == std::string::npos) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    const RunResult q = shell("squeue -a -j " + jobs);
    const RunResult logs = shell("bash " + std::string(BENDRAY_SOURCE_DIR) +
                                 "/tests/slurm/cluster.sh logs " + cluster_.string());
    FAIL() << "jobs " << jobs << " still queued after 90 s:\n" << q.output << logs.output;
  }

  static void expectSameFilm(const fs::path& a, const fs::path& b) {
    const bendray::Film fa = bendray::readFilm(a), fb = bendray::readFilm(b);
    ASSERT_EQ(fa.width(), fb.width());
    ASSERT_EQ(fa.height(), fb.height());
    for (int c = 0; c < bendray::kAovCount; ++c) {
      const auto& pa = fa.plane(static_cast<bendray::Aov>(c));
      const auto& pb = fb.plane(static_cast<bendray::Aov>(c));
      EXPECT_EQ(std::memcmp(pa.data(), pb.data(), pa.size() * sizeof(float)), 0)
          << a << " and " << b << " differ in channel " << bendray::kAovNames[c];
    }
    auto ma = fa.metadata, mb = fb.metadata;
    ma.erase("bendray:seconds");
    mb.erase("bendray:seconds");
    EXPECT_EQ(ma, mb);
  }

  static inline fs::path cluster_;
  static inline bool started_ = false;
  static inline std::string startLog_;
  fs::path dir_;
};

TEST_F(Slurm, FourTilesAndThreeFramesMergeIntoTheSingleProcessRendersBitForBit) {
  const std::string size = " --width 48 --height 26";
  ASSERT_EQ(
      shell(bendray("render " + demo() + size + " -q -o " + (dir_ / "one.exr").string())).status,
      0);
  const fs::path path = dir_ / "path.toml";
  std::ofstream(path)
      << "fps = 2\n[[keyframes]]\ntime = 0\nposition = [0, 3, -30]\nlook_at = [0, 0, 0]\n"
         "[[keyframes]]\ntime = 0.5\nposition = [2, 4, -28]\nlook_at = [0, 0, 0]\n"
         "[[keyframes]]\ntime = 1\nposition = [3, 3, -26]\nlook_at = [1, 0, 0]\n";
  ASSERT_EQ(shell(bendray("render " + demo() + size + " -q --path " + path.string() + " -o " +
                          (dir_ / "single").string()))
                .status,
            0);

  const RunResult tiles =
      shell(bendray("slurm render " + demo() + size + " --tiles 4 --cpus-per-task 1 -o " +
                    (dir_ / "merged.exr").string()));
  ASSERT_EQ(tiles.status, 0) << tiles.output;
  const RunResult frames = shell(bendray("slurm render " + demo() + size + " --path " +
                                         path.string() + " -o " + (dir_ / "frames").string()));
  ASSERT_EQ(frames.status, 0) << frames.output;
  const auto [tileArray, tileMerge] = lastSubmission(dir_ / "merged.slurm");
  const auto [frameArray, frameMerge] = lastSubmission(dir_ / "frames" / "slurm");
  waitFor(tileArray + "," + tileMerge + "," + frameArray + "," + frameMerge);

  ASSERT_TRUE(fs::exists(dir_ / "merged.exr"))
      << bytesOf(dir_ / "merged.slurm" / "logs" / ("merge-" + tileMerge + ".log"));
  expectSameFilm(dir_ / "one.exr", dir_ / "merged.exr");
  for (int f = 0; f < 3; ++f) {
    const std::string name = "frame-000" + std::to_string(f) + ".exr";
    ASSERT_TRUE(fs::exists(dir_ / "frames" / name)) << name;
    expectSameFilm(dir_ / "single" / name, dir_ / "frames" / name);
  }
  EXPECT_FALSE(fs::exists(dir_ / "frames" / "frame-0003.exr"));
  const std::string frameLog =
      bytesOf(dir_ / "frames" / "slurm" / "logs" / ("merge-" + frameMerge + ".log"));
  EXPECT_NE(frameLog.find("3 frames complete"), std::string::npos) << frameLog;
  // Each task got the threads Slurm gave it.
  EXPECT_NE(bytesOf(dir_ / "merged.slurm" / "array.sh").find("--threads \"$threads\""),
            std::string::npos);
}

TEST_F(Slurm, AKilledTaskIsNamedByTheMergeAndRunningTheCommandAgainCompletesIt) {
  const std::string size = " --width 40 --height 20";
  ASSERT_EQ(
      shell(bendray("render " + demo() + size + " -q -o " + (dir_ / "one.exr").string())).status,
      0);
  const fs::path out = dir_ / "k.exr";
  // Held at submission so that task 2 is killed before it can run.
  const std::string submit = bendray("slurm render " + demo() + size + " --tiles 4 -o " +
                                     out.string() + " --sbatch=--hold");
  const RunResult first = shell(submit);
  ASSERT_EQ(first.status, 0) << first.output;
  const auto [array, merge] = lastSubmission(dir_ / "k.slurm");
  ASSERT_EQ(shell("scancel " + array + "_2").status, 0);
  ASSERT_EQ(shell("scontrol release " + array + " && scontrol release " + merge).status, 0);
  waitFor(array + "," + merge);
  EXPECT_FALSE(fs::exists(out)) << "the merge ran although a task was killed";
  const RunResult named =
      shell(bendray("merge --manifest " + (dir_ / "k.slurm" / "job.json").string()));
  EXPECT_EQ(named.status, 2);
  EXPECT_NE(named.output.find("1 of 4 tiles missing"), std::string::npos) << named.output;
  EXPECT_NE(named.output.find("tile 2/4 (Slurm task " + array + "_2"), std::string::npos)
      << named.output;
  EXPECT_FALSE(fs::exists(out));

  const RunResult again = shell(submit);
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find("3 complete, 1 to run"), std::string::npos) << again.output;
  const auto [array2, merge2] = lastSubmission(dir_ / "k.slurm");
  EXPECT_NE(array2, array);
  EXPECT_NE(again.output.find("tasks 2 (tile 2/4)"), std::string::npos) << again.output;
  ASSERT_EQ(shell("scontrol release " + array2 + " && scontrol release " + merge2).status, 0);
  waitFor(array2 + "," + merge2);
  ASSERT_TRUE(fs::exists(out)) << bytesOf(dir_ / "k.slurm" / "logs" / ("merge-" + merge2 + ".log"));
  expectSameFilm(dir_ / "one.exr", out);
}

}  // namespace
