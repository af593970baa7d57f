// `bendray view --headless` (the contract): the camera path's frames through the same
// loop, one line at the end with p50, p99, max and the resolution it held; and a camera
// path rendered offline by the CPU and by Vulkan agrees frame by frame (`compare`).
#include "image/film.h"
#include "image/image_io.h"
#include "viewer_test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>

#include <chrono>
#include <fstream>
#include <regex>
#include <thread>

namespace fs = std::filesystem;
using namespace viewer_test;

namespace {

class ViewerHeadless : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("bendray_headless_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = dir_ / "flight.toml";
    // Two seconds at 6 frames a second: 13 frames, past the hole and around it.
    std::ofstream(path_)
        << "fps = 6\n"
           "[[keyframes]]\ntime = 0\nposition = [0, 3, -30]\nlook_at = [0, 0, 0]\n"
           "[[keyframes]]\ntime = 1\nposition = [12, 4, -20]\nlook_at = [0, 0, 0]\n"
           "[[keyframes]]\ntime = 2\nposition = [20, 2, -5]\nlook_at = [0, 0, 0]\nfov = 50\n";
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string demo() const { return std::string(BENDRAY_SOURCE_DIR) + "/scenes/demo.toml"; }
  fs::path dir_, path_;
};

TEST_F(ViewerHeadless, PrintsP50P99MaxAndTheResolution) {
  const RunResult r = runBendray("view " + demo() + " --headless --path " + path_.string() +
                                 " --width 64 --height 36");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::regex line(
      R"(view: (\d+) frames at (\d+)x(\d+): p50 ([0-9.]+) ms, p99 ([0-9.]+) ms, max ([0-9.]+) ms)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, line)) << r.output;
  EXPECT_EQ(std::stoi(m[1]), 13);
  EXPECT_EQ(std::stoi(m[2]), 64);
  EXPECT_EQ(std::stoi(m[3]), 36);
  const double p50 = std::stod(m[4]), p99 = std::stod(m[5]), mx = std::stod(m[6]);
  EXPECT_GT(p50, 0);
  EXPECT_LE(p50, p99);
  EXPECT_LE(p99, mx);
  EXPECT_LT(mx, 60000);
  // The line is the last one.
  EXPECT_EQ(r.output.find('\n', static_cast<std::size_t>(m.position(0))), r.output.size() - 1)
      << r.output;
}

// SIGINT in the middle of a flight, while a frame's dispatches run (uniform marching: every
// frame is dispatches, half a second each at 32 x 18 on lavapipe), ends it with status 0
// and the frame-time line of the frames done.
TEST_F(ViewerHeadless, SigintMidFlightExitsZeroWithTheFramesDone) {
  const fs::path longPath = dir_ / "long.toml";
  std::ofstream(longPath)
      << "fps = 6\n"
         "[[keyframes]]\ntime = 0\nposition = [0, 3, -30]\nlook_at = [0, 0, 0]\n"
         "[[keyframes]]\ntime = 10\nposition = [20, 2, -5]\nlook_at = [0, 0, 0]\n";
  Background view(std::string(BENDRAY_BINARY) + " view " + demo() + " --headless --path " +
                      longPath.string() + " --width 32 --height 18 --set vulkan.mode=uniform",
                  dir_ / "view.log");
  std::this_thread::sleep_for(std::chrono::seconds(6));
  ASSERT_TRUE(view.running()) << "the flight ended before the signal:\n" << view.log();
  kill(view.pid(), SIGINT);
  ASSERT_EQ(view.wait(std::chrono::seconds(30)), 0) << view.log();
  const std::regex line(R"(view: (\d+) frames at 32x18: p50)");
  std::smatch m;
  const std::string log = view.log();
  ASSERT_TRUE(std::regex_search(log, m, line)) << log;
  EXPECT_GE(std::stoi(m[1]), 1);
  EXPECT_LT(std::stoi(m[1]), 61);
}

TEST_F(ViewerHeadless, BadInputExitsTwoAndNamesTheOption) {
  RunResult r = runBendray("view " + demo() + " --headless");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--path"), std::string::npos) << r.output;
  std::ofstream(dir_ / "bad.toml")
      << "[[keyframes]]\ntime = 0\nposition = [0, 3]\nlook_at = [0, 0, 0]\n";
  r = runBendray("view " + demo() + " --headless --path " + (dir_ / "bad.toml").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("bad.toml:3"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("keyframes.0.position"), std::string::npos) << r.output;
  r = runBendray("view " + demo() + " --headless --path " + path_.string() + " --set camera.fov=0");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("camera.fov"), std::string::npos) << r.output;
}

// The path's frames by both backends, compared frame by frame.
TEST_F(ViewerHeadless, APathRenderedByCpuAndVulkanAgreesFrameByFrame) {
  const std::string size = " --width 48 --height 27 --quiet --path " + path_.string();
  RunResult r = runBendray("render " + demo() + size + " --backend cpu -o " +
                           (dir_ / "cpu%02d.exr").string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = runBendray("render " + demo() + size + " --backend vulkan -o " +
                 (dir_ / "gpu%02d.exr").string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (int f = 0; f < 13; ++f) {
    char a[32], b[32];
    std::snprintf(a, sizeof a, "cpu%02d.exr", f);
    std::snprintf(b, sizeof b, "gpu%02d.exr", f);
    r = runBendray("compare --json " + (dir_ / a).string() + " " + (dir_ / b).string());
    ASSERT_EQ(r.status, 0) << r.output;
    const nlohmann::json j = nlohmann::json::parse(r.output.substr(r.output.find('{')));
    SCOPED_TRACE("frame " + std::to_string(f));
    EXPECT_EQ(j["pixels"].get<int>(), 48 * 27);
    // Measured at 48x27: at most 2 of 1296 pixels change fate (silhouettes), PSNR 31 to 39
    // dB, escape and hit errors at p99 under 0.06 px; neighbouring frames differ in 38 % of
    // the fates at 8 dB.
    EXPECT_LE(j["fates"]["disagreement"].get<double>(), 0.005);
    EXPECT_GT(j["color"]["psnr_db"].get<double>(), 28.0);
    EXPECT_LT(j["escape_error_pixels"]["p99"].get<double>(), 0.25);
    EXPECT_LT(j["hit_error_pixels"]["p99"].get<double>(), 0.25);
  }
}

// --compare-every 6: frames 0, 6 and 12 compared with the CPU reference at 48x27 (the
// frame's aspect at 27 rows), within compare's tolerances; frame 6's numbers are the ones
// `bendray compare` gives for that frame of `render --path` by both backends, so the view
// compared is the frame's (a wrong camera gives pixels of error: CpuReference.*).
TEST_F(ViewerHeadless, CompareEveryPrintsTheCpuComparisonOfSampledFrames) {
  RunResult r = runBendray("view " + demo() + " --headless --path " + path_.string() +
                           " --width 64 --height 36 --compare-every 6 --compare-height 27");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::regex line(
      R"(compare: frame (\d+) \(([0-9.]+) s\) at 48x27: fates (\d+) of 1296 differ \([0-9.]+%\), )"
      R"(escape p99 ([0-9.e+-]+) px \((\d+) px\), hit p99 ([0-9.e+-]+) px \((\d+) px\))");
  std::vector<int> frames;
  double frame6Escape = -1, frame6Hit = -1;
  int frame6Fates = -1;
  for (auto it = std::sregex_iterator(r.output.begin(), r.output.end(), line);
       it != std::sregex_iterator(); ++it) {
    const std::smatch& m = *it;
    frames.push_back(std::stoi(m[1]));
    SCOPED_TRACE(m.str());
    EXPECT_LE(std::stoi(m[3]), 6);  // 0.5 % of the pixels
    EXPECT_LT(std::stod(m[4]), 0.25);
    EXPECT_GT(std::stoi(m[5]), 300);
    EXPECT_LT(std::stod(m[6]), 0.25);
    EXPECT_GT(std::stoi(m[7]), 100);
    if (frames.back() == 6) {
      EXPECT_EQ(m[2], "1.000");
      frame6Fates = std::stoi(m[3]);
      frame6Escape = std::stod(m[4]);
      frame6Hit = std::stod(m[6]);
    }
  }
  EXPECT_EQ(frames, (std::vector<int>{0, 6, 12})) << r.output;
  EXPECT_NE(r.output.find("compare: 3 frames at 48x27 against the CPU reference: fates differ in "
                          "at most "),
            std::string::npos)
      << r.output;
  // The frame-time line stays the last.
  const std::size_t view = r.output.rfind("view: 13 frames at 64x36: p50 ");
  ASSERT_NE(view, std::string::npos) << r.output;
  EXPECT_EQ(r.output.find('\n', view), r.output.size() - 1) << r.output;

  const std::string frame6 =
      " --width 48 --height 27 --quiet --frames 6:6 --path " + path_.string();
  r = runBendray("render " + demo() + frame6 + " --backend cpu -o " +
                 (dir_ / "c%02d.exr").string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = runBendray("render " + demo() + frame6 + " --backend vulkan -o " +
                 (dir_ / "v%02d.exr").string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = runBendray("compare --json " + (dir_ / "c06.exr").string() + " " +
                 (dir_ / "v06.exr").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  EXPECT_EQ(j["fates"]["mismatches"].get<int>(), frame6Fates);
  const double escape = j["escape_error_pixels"]["p99"].get<double>();
  const double hit = j["hit_error_pixels"]["p99"].get<double>();
  EXPECT_NEAR(frame6Escape, escape, 0.02 * escape + 1e-4);
  EXPECT_NEAR(frame6Hit, hit, 0.02 * hit + 1e-4);

  // In the window V compares the view: --compare-every is headless only.
  r = runBendray("view " + demo() + " --compare-every 6");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--compare-every"), std::string::npos) << r.output;
}

// The README's flight (tests/viewer/flights/demo.toml, docs/benchmarks.md "The viewer on
// lavapipe"): 4 s at 15 fps through the demo, every camera one the renderer takes; the GIF
// script refuses an output that is not a .gif before it installs or renders anything.
TEST_F(ViewerHeadless, TheReadmeFlightFliesTheDemo) {
  const std::string root = BENDRAY_SOURCE_DIR;
  RunResult r = runBendray("view " + demo() + " --headless --width 8 --height 4 --path " + root +
                           "/tests/viewer/flights/demo.toml");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("view: 61 frames at 8x4: p50 "), std::string::npos) << r.output;
  r = shell("bash " + root + "/tools/flight_gif.sh " + demo() + " " + root +
            "/tests/viewer/flights/demo.toml " + (dir_ / "flight.png").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("must be a .gif"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "flight.png"));
}

// The benchmark flights (docs/viewer.md, "On the GPU machine"): ten seconds at 30 fps
// through each scene, flown headless at a few pixels (every frame's camera one the
// renderer accepts: none inside a horizon).
TEST_F(ViewerHeadless, EveryBenchmarkFlightLastsTenSeconds) {
  const std::string root = BENDRAY_SOURCE_DIR;
  const std::pair<const char*, const char*> flights[] = {
      {"scenes/bench/schwarzschild_sky.toml", "schwarzschild_sky.toml"},
      {"scenes/bench/kerr_disk.toml", "kerr_disk.toml"},
      {"scenes/bench/dragon_gpu.toml", "dragon_gpu.toml"},
      {"scenes/paper/fig5_three_holes.toml", "fig5_three_holes.toml"}};
  for (const auto& [scene, flight] : flights) {
    SCOPED_TRACE(flight);
    const RunResult r =
        runBendray("view " + root + "/" + scene + " --headless --width 8 --height 4 --path " +
                   root + "/tests/viewer/flights/" + flight);
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("view: 301 frames at 8x4: p50 "), std::string::npos) << r.output;
  }
}

}  // namespace
