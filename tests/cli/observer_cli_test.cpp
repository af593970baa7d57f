// bendray render with moving observers and the display flags: an impossible observer and
// a bad --exposure are bad input (status 2, nothing written), a camera path keeps the
// scene's observer, the EXR names its radiance unit.
#include "common/process.h"
#include "common/temp_dir_test.h"
#include "image/image_io.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;

namespace {

using bendray::testing::RunResult;

RunResult run(const std::string& args) { return bendray::testing::runBendray(args); }

class ObserverCli : public bendray::testing::TempDirTest {
 protected:
  ObserverCli() : TempDirTest("bendray_observer_cli_") {}
};

// A Schwarzschild hole seen from r = 20 M by a camera of `observer`; line 7 is `observer`.
std::string scene(const std::string& observer) {
  return "[render]\nwidth = 16\nheight = 12\n[camera]\nposition = [0, 0, -20]\nfov = 60\n" +
         observer +
         "\n[spacetime]\nmodel = \"schwarzschild\"\n[[spacetime.masses]]\nmass = 1\n"
         "[background]\ntype = \"checker\"\n";
}

}  // namespace

TEST_F(ObserverCli, ImpossibleObserverIsBadInputAndWritesNothing) {
  // r = 2.5 M is inside the photon orbit (3 M): no circular orbit.
  std::string text = scene("observer = \"circular\"");
  text.replace(text.find("-20"), 3, "-2.5");
  const fs::path file = write("orbit.toml", text);
  const RunResult r = run("render " + file.string() + " -o " + (dir_ / "o.exr").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("orbit.toml:7"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("camera.observer"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("photon orbit"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "o.exr"));
}

TEST_F(ObserverCli, BadExposureIsBadInputAndWritesNothing) {
  const fs::path file = write("s.toml", scene(""));
  const RunResult r =
      run("render " + file.string() + " -o " + (dir_ / "o.png").string() + " --exposure bright");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--exposure"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "o.png"));
  const RunResult t =
      run("render " + file.string() + " -o " + (dir_ / "o.png").string() + " --tonemap hable");
  EXPECT_NE(t.status, 0) << t.output;
  EXPECT_FALSE(fs::exists(dir_ / "o.png"));
  const RunResult ok = run("render " + file.string() + " -o " + (dir_ / "o.png").string() +
                           " --exposure -1.5 --tonemap reinhard --quiet");
  EXPECT_EQ(ok.status, 0) << ok.output;
  EXPECT_TRUE(fs::exists(dir_ / "o.png"));
}

// Frame 0 of a path that starts at the scene's camera is the scene's own image: the path
// keeps observer = "infall"; a static camera there sees another sky.
TEST_F(ObserverCli, CameraPathKeepsTheScenesObserver) {
  const fs::path file = write("fall.toml", scene("observer = \"infall\""));
  const fs::path still = write("still.toml", scene(""));
  const fs::path path = write("fall.path",
                              "fps = 1\ninterpolation = \"linear\"\n[[keyframes]]\ntime = 0\n"
                              "position = [0, 0, -20]\nlook_at = [0, 0, 0]\n[[keyframes]]\n"
                              "time = 1\nposition = [0, 0, -10]\nlook_at = [0, 0, 0]\n");
  ASSERT_EQ(
      run("render " + file.string() + " -o " + (dir_ / "one.exr").string() + " --quiet").status, 0);
  ASSERT_EQ(
      run("render " + still.string() + " -o " + (dir_ / "still.exr").string() + " --quiet").status,
      0);
  const RunResult r = run("render " + file.string() + " --path " + path.string() + " -o " +
                          (dir_ / "f%04d.exr").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  const bendray::Film one = bendray::readFilm(dir_ / "one.exr");
  const bendray::Film frame = bendray::readFilm(dir_ / "f0000.exr");
  const bendray::Film fixed = bendray::readFilm(dir_ / "still.exr");
  EXPECT_EQ(one.plane(bendray::Aov::EscapeX), frame.plane(bendray::Aov::EscapeX));
  EXPECT_EQ(one.plane(bendray::Aov::Fate), frame.plane(bendray::Aov::Fate));
  EXPECT_NE(one.plane(bendray::Aov::EscapeX), fixed.plane(bendray::Aov::EscapeX));
  EXPECT_EQ(one.metadata.count("bendray:radiance_unit"), 1u);
}
