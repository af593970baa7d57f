// Vulkan faults (docs/vulkan.md, "Faults"): no device, a lost device, a hung submission,
// out-of-memory and failed maps. Real faults cannot be produced on lavapipe, so these run
// the bendray binary with the testing hook BENDRAY_VK_FAULT=KIND[:N] and check the exit
// status (1), the message, that the process ends promptly, and that no output file (and
// no temporary file) is left behind. Tests that need a device skip where none exists.
#include "core/error.h"
#include "image/image_io.h"
#include "vulkan/context.h"
#include "vulkan_test_util.h"

#include <shared/gpu_scene.h>

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace bendray {
namespace {

struct RunResult {
  int status = -1;
  std::string output;  // stdout and stderr together
  double seconds = 0;
};

// Runs `env ENV bendray ARGS` through the shell.
RunResult runBendray(const std::string& env, const std::string& args) {
  const std::string cmd = "env " + env + " " + test::bendrayBinary() + " " + args + " 2>&1";
  RunResult r;
  const auto start = std::chrono::steady_clock::now();
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) r.output += buf;
  const int st = pclose(p);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string validationScene() {
  return test::sourceDir() + "/scenes/validation/schwarzschild_checker.toml";
}

class VulkanFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("bendray_vkfault_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // bendray render (the validation scene, small) --backend vulkan -o DIR/out.exr.
  RunResult render(const std::string& env, const std::string& extra = "--width 16 --height 12") {
    return runBendray(env, "render " + validationScene() + " --backend vulkan --quiet -o " +
                               out().string() + " " + extra);
  }
  fs::path out() const { return dir_ / "out.exr"; }
  int fileCount() const {
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir_)) {
      (void)e;
      ++n;
    }
    return n;
  }
  fs::path dir_;
};

// Exit 1, the message, prompt, nothing written.
void expectCleanFailure(const RunResult& r, const std::string& text, int filesLeft, int files) {
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find(text), std::string::npos) << "expected '" << text << "' in:\n"
                                                    << r.output;
  EXPECT_LT(r.seconds, 300.0) << r.output;  // no hang (generous: lavapipe, sanitizers, busy cores)
  EXPECT_EQ(files, filesLeft) << "an output or temporary file was left behind";
}

// --- without a device (works everywhere) -------------------------------------------------

TEST_F(VulkanFaults, NoDriverExitsOneSuggestingTheCpuBackend) {
  // The loader finds no driver when pointed at a manifest that does not exist.
  const std::string none = (dir_ / "no_such_icd.json").string();
  const RunResult r = render("VK_ICD_FILENAMES=" + none + " VK_DRIVER_FILES=" + none);
  expectCleanFailure(r, "use --backend cpu", 0, fileCount());
  EXPECT_NE(r.output.find("Vulkan"), std::string::npos) << r.output;
  // bendray info still succeeds and says so.
  const RunResult info =
      runBendray("VK_ICD_FILENAMES=" + none + " VK_DRIVER_FILES=" + none, "info");
  EXPECT_EQ(info.status, 0) << info.output;
  EXPECT_NE(info.output.find("no device"), std::string::npos) << info.output;
}

TEST_F(VulkanFaults, MalformedHookValuesAreRefused) {
  RunResult r = render("BENDRAY_VK_FAULT=melt");
  expectCleanFailure(r, "BENDRAY_VK_FAULT='melt': unknown fault", 0, fileCount());
  r = render("BENDRAY_VK_FAULT=oom:0");
  expectCleanFailure(r, "integer >= 1", 0, fileCount());
  r = render("BENDRAY_VK_TIMEOUT=soon");
  expectCleanFailure(r, "BENDRAY_VK_TIMEOUT='soon'", 0, fileCount());
}

TEST(VulkanFaultPlan, Parses) {
  EXPECT_EQ(vk::parseFaultPlan(nullptr).kind, vk::FaultKind::None);
  EXPECT_EQ(vk::parseFaultPlan("").kind, vk::FaultKind::None);
  EXPECT_EQ(vk::parseFaultPlan("oom").kind, vk::FaultKind::OutOfDeviceMemory);
  EXPECT_EQ(vk::parseFaultPlan("oom").nth, 1);
  EXPECT_EQ(vk::parseFaultPlan("oom-host:3").kind, vk::FaultKind::OutOfHostMemory);
  EXPECT_EQ(vk::parseFaultPlan("oom-host:3").nth, 3);
  EXPECT_EQ(vk::parseFaultPlan("map").kind, vk::FaultKind::MapFailed);
  EXPECT_EQ(vk::parseFaultPlan("lost:2").kind, vk::FaultKind::LostAtSubmit);
  EXPECT_EQ(vk::parseFaultPlan("lost-wait").kind, vk::FaultKind::LostAtWait);
  EXPECT_EQ(vk::parseFaultPlan("hang").kind, vk::FaultKind::Hang);
  EXPECT_THROW(vk::parseFaultPlan("lost:"), RuntimeError);
  EXPECT_THROW(vk::parseFaultPlan("lost:x"), RuntimeError);
  EXPECT_THROW(vk::parseFaultPlan("lost:-1"), RuntimeError);
  EXPECT_THROW(vk::parseFaultPlan("LOST"), RuntimeError);
  EXPECT_DOUBLE_EQ(vk::parseTimeoutSeconds("2.5"), 2.5);
  EXPECT_THROW(vk::parseTimeoutSeconds("0"), RuntimeError);
  EXPECT_THROW(vk::parseTimeoutSeconds("inf"), RuntimeError);
  EXPECT_THROW(vk::parseTimeoutSeconds("10s"), RuntimeError);
}

// --- out of memory -------------------------------------------------------------------------

TEST_F(VulkanFaults, OutOfDeviceMemorySaysHowMuchAndForWhat) {
  REQUIRE_DEVICE();
  const RunResult r = render("BENDRAY_VK_FAULT=oom");
  expectCleanFailure(r, "out of device memory (VK_ERROR_OUT_OF_DEVICE_MEMORY) allocating", 0,
                     fileCount());
  EXPECT_NE(r.output.find(" bytes"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("for the scene parameters"), std::string::npos) << r.output;
  // The heap of the memory type the allocation failed in: the scene parameters go to
  // device-local memory (on lavapipe its one heap, 2 GiB, is device-local too).
  EXPECT_NE(r.output.find("in a device-local memory heap of"), std::string::npos) << r.output;
}

TEST_F(VulkanFaults, OutOfHostMemory) {
  REQUIRE_DEVICE();
  const RunResult r = render("BENDRAY_VK_FAULT=oom-host:2");
  expectCleanFailure(r, "out of host memory (VK_ERROR_OUT_OF_HOST_MEMORY) allocating", 0,
                     fileCount());
  EXPECT_NE(r.output.find("1 buffer of"), std::string::npos) << r.output;
}

TEST_F(VulkanFaults, OutOfMemoryForThePixelBufferNamesItsSize) {
  REQUIRE_DEVICE();
  // The allocation that fails moves along the renderer's buffers until it is the pixels'.
  const int w = 40, h = 30;
  const std::string bytes = std::to_string(w * h * sizeof(gpu::GpuPixel)) + " bytes";
  bool found = false;
  for (int n = 1; n <= 24 && !found; ++n) {
    const RunResult r = render("BENDRAY_VK_FAULT=oom:" + std::to_string(n),
                               "--width " + std::to_string(w) + " --height " + std::to_string(h));
    ASSERT_EQ(r.status, 1) << "allocation " << n << " was never made:\n" << r.output;
    ASSERT_EQ(fileCount(), 0);
    if (r.output.find("for the pixel buffer") != std::string::npos) {
      found = true;
      EXPECT_NE(r.output.find("allocating " + bytes), std::string::npos) << r.output;
    }
  }
  EXPECT_TRUE(found);
}

TEST_F(VulkanFaults, MapFailure) {
  REQUIRE_DEVICE();
  const RunResult r = render("BENDRAY_VK_FAULT=map");
  expectCleanFailure(r, "cannot map", 0, fileCount());
  EXPECT_NE(r.output.find("VK_ERROR_MEMORY_MAP_FAILED"), std::string::npos) << r.output;
}

TEST_F(VulkanFaults, DeviceLostAfterABufferPastTheDeviceRangeWarned) {
  REQUIRE_DEVICE();
  std::uint64_t range = 0;
  {
    vk::ContextOptions o;
    vk::Context context(o);
    range = context.maxStorageBufferRange();
  }
  // An image whose pixel records just exceed BR_CHUNKS buffers of maxStorageBufferRange
  // (the largest power of two of records that fits one): chunks past the range, a
  // warning, and the render goes on (until the first submission is lost, so that it
  // stays short).
  std::uint64_t fit = 1;
  while (2 * fit * sizeof(gpu::GpuPixel) <= range) fit *= 2;
  const std::uint64_t pixels = BR_CHUNKS * fit + 1;
  if (pixels > 64ull * 1024 * 1024)
    GTEST_SKIP() << "maxStorageBufferRange " << range << " needs a huge image";
  const std::uint64_t w = 4096, hgt = (pixels + w - 1) / w;
  const RunResult r =
      render("BENDRAY_VK_FAULT=lost", "--width " + std::to_string(w) + " --height " +
                                          std::to_string(hgt) + " --set spacetime.model=flat");
  expectCleanFailure(r, "device lost (VK_ERROR_DEVICE_LOST) in vkQueueSubmit", 0, fileCount());
  // The chunks hold twice `fit` records each: chunk 0 is past the range.
  EXPECT_NE(r.output.find("warning: Vulkan: the pixel buffer needs " +
                          std::to_string(2 * fit * sizeof(gpu::GpuPixel)) + " bytes"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("maxStorageBufferRange"), std::string::npos) << r.output;
}

// --- device lost, hangs --------------------------------------------------------------------

TEST_F(VulkanFaults, DeviceLostAtSubmit) {
  REQUIRE_DEVICE();
  const RunResult r = render("BENDRAY_VK_FAULT=lost");
  expectCleanFailure(r, "device lost (VK_ERROR_DEVICE_LOST) in vkQueueSubmit at submission 1", 0,
                     fileCount());
}

TEST_F(VulkanFaults, DeviceLostWhileWaiting) {
  REQUIRE_DEVICE();
  const RunResult r = render("BENDRAY_VK_FAULT=lost-wait");
  expectCleanFailure(r, "device lost (VK_ERROR_DEVICE_LOST) in vkWaitForFences at submission 1", 0,
                     fileCount());
}

TEST_F(VulkanFaults, DeviceLostOnTheSecondTileKeepsAnExistingOutput) {
  REQUIRE_DEVICE();
  // 300 x 240 pixels take two submissions (a first band of about 65536 pixels, 224 rows
  // in whole workgroups, and the rest; flat, so they are cheap); the second is lost. An
  // output that existed before stays exactly as it was.
  const std::string before = "not an image, and must stay so";
  std::ofstream(out()) << before;
  const RunResult r =
      render("BENDRAY_VK_FAULT=lost:2", "--width 300 --height 240 --set spacetime.model=flat");
  expectCleanFailure(r, "at submission 2", 1, fileCount());
  std::ifstream in(out());
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), before);
}

TEST_F(VulkanFaults, HungSubmissionIsReportedAsLostWithinTheTimeout) {
  REQUIRE_DEVICE();
  const RunResult r = render("BENDRAY_VK_FAULT=hang");
  expectCleanFailure(r, "did not finish within", 0, fileCount());
  EXPECT_NE(r.output.find("treated as hung (lost)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("BENDRAY_VK_TIMEOUT"), std::string::npos) << r.output;
}

TEST_F(VulkanFaults, RealTimeoutIsBounded) {
  REQUIRE_DEVICE();
  // A 1 ns limit: the first tile of a real render cannot finish in time, so the real fence
  // wait times out (if a device ever finishes first, there is nothing to check).
  const RunResult r = render("BENDRAY_VK_TIMEOUT=1e-9", "--width 128 --height 96");
  if (r.status == 0) GTEST_SKIP() << "the device finished a tile within 1 ns";
  expectCleanFailure(r, "did not finish within 1e-09 s", 0, fileCount());
}

// A device limit that cuts rays short is no fault: the image is written (exit 0), and the
// warning names the count even under --quiet (lavapipe's loop cap; docs/vulkan.md).
TEST_F(VulkanFaults, LoopCapIsAWarningEvenWhenQuiet) {
  REQUIRE_DEVICE();
  // As a megakernel (BENDRAY_VK_PASSES=0: every ray to its end in one invocation), which
  // a device with a loop cap (lavapipe) cuts short on these long uniform rays.
  const RunResult r = render(
      "BENDRAY_VK_PASSES=0",
      "--width 32 --height 24 --device 0 --set vulkan.mode=uniform --set vulkan.uniform_step=0.1");
  EXPECT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(fs::exists(out())) << r.output;
  // Whether this device cuts these rays short is what the renderer detected (the EXR's
  // count), not what its name suggests.
  const long long cut = std::stoll(readFilm(out()).metadata.at("bendray:loop_cap_pixels"));
  EXPECT_EQ(r.output.find("bendray: warning: ") != std::string::npos, cut > 0) << r.output;
  if (cut > 0) {
    EXPECT_NE(r.output.find(std::to_string(cut) + " of 768 pixels were cut short by"),
              std::string::npos)
        << r.output;
  }
  // --strict: the same image, and exit status 1 exactly when pixels were cut short.
  fs::remove(out());
  const RunResult strict = render(
      "BENDRAY_VK_PASSES=0",
      "--width 32 --height 24 --device 0 --set vulkan.mode=uniform --set vulkan.uniform_step=0.1 --strict");
  EXPECT_EQ(strict.status, cut > 0 ? 1 : 0) << strict.output;
  EXPECT_TRUE(fs::exists(out())) << strict.output;
  if (cut > 0) {
    EXPECT_NE(strict.output.find(std::to_string(cut) + " cut short by the device"),
              std::string::npos)
        << strict.output;
  }
}

}  // namespace
}  // namespace bendray
