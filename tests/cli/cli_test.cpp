// Command-line tests: exit statuses, messages naming file/line/key, outputs written
// completely or not at all, trace JSON, interrupts.
#include "common/process.h"
#include "common/temp_dir_test.h"
#include "image/image_io.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

namespace fs = std::filesystem;

namespace {

using bendray::testing::RunResult;

RunResult run(const std::string& args) { return bendray::testing::runBendray(args); }

class Cli : public bendray::testing::TempDirTest {
 protected:
  Cli() : TempDirTest("bendray_cli_") {}
  int fileCount() const {
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir_)) n += e.path().extension() != ".toml";
    return n;
  }
};

const char* kGood = R"([render]
width = 24
height = 16
[camera]
position = [0, 1, -20]
look_at = [0, 0, 0]
[spacetime]
model = "schwarzschild"
[[spacetime.masses]]
position = [0, 0, 0]
mass = 1
[background]
type = "checker"
[[objects]]
type = "sphere"
center = [5, 0, 0]
radius = 1
)";

}  // namespace

TEST_F(Cli, BadScenesExitWithStatusTwoNamingFileLineAndKey) {
  struct Case {
    const char* text;
    int line;
    const char* key;
    const char* fragment;
  };
  const Case cases[] = {
      {"[render]\nwidth = 10\nfoo = 1\n", 3, "render.foo", "unknown key"},
      {"[camera]\nfov = \"wide\"\n", 2, "camera.fov", "string"},
      {"[camera]\nfov = 180\n", 2, "camera.fov", "180"},
      {"[spacetime]\nmodel = \"kerr\"\n[[spacetime.masses]]\nmass = 1\nspin = 1.0\n", 5,
       "spacetime.masses.0.spin", "spin"},
      {"[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 5]\n", 3, "camera.look_at", "position"},
      {"[render]\nwidth = -4\n", 2, "render.width", "-4"},
      {"[[objects]]\ntype = \"mesh\"\npath = \"nowhere.obj\"\n", 3, "objects.0.path",
       "nowhere.obj"},
      {"[render\nwidth = 3\n", 1, "", "syntax"},
      {"[spacetime]\nmodel = \"schwarzschild\"\n[[spacetime.masses]]\nmass = 1\n[camera]\nposition = [0, 0, 1.5]\n",
       6, "camera.position", "horizon"},
      {"[render]\nwidth = 200000\nheight = 200000\n", 2, "render", "GiB"},
      {"", 1, "", "empty"},
      {"# a scene to come\n\n", 1, "", "empty"},
      {"[spacetime]\nmodel = \"kerr\"\n[[spacetime.masses]]\nmass = 1\nspin = 0.9\n[camera]\n"
       "position = [1.6, 0, 0]\nlook_at = [0, 0, 9]\n",
       7, "camera.position", "horizon"},
      {"[[objects]]\ntype = \"sphere\"\nradius = -1\n", 3, "objects.0.radius", "-1"},
      {"[background]\ntype = \"image\"\npath = \"missing.exr\"\n", 3, "background.path",
       "missing.exr"},
  };
  int k = 0;
  for (const Case& c : cases) {
    const fs::path scene = write("bad" + std::to_string(k++) + ".toml", c.text);
    const fs::path out = dir_ / "out.exr";
    const RunResult r = run("render " + scene.string() + " -o " + out.string() + " --quiet");
    EXPECT_EQ(r.status, 2) << c.text << "\n" << r.output;
    EXPECT_NE(r.output.find(scene.filename().string() + ":" + std::to_string(c.line)),
              std::string::npos)
        << "expected line " << c.line << " in: " << r.output;
    if (*c.key) {
      EXPECT_NE(r.output.find(c.key), std::string::npos)
          << "expected key " << c.key << " in: " << r.output;
    }
    EXPECT_NE(r.output.find(c.fragment), std::string::npos)
        << "expected '" << c.fragment << "' in: " << r.output;
    EXPECT_FALSE(fs::exists(out));
  }
  EXPECT_EQ(fileCount(), 0) << "no output or temporary file left behind";
}

TEST_F(Cli, BadCommandLinesExitWithStatusTwo) {
  const fs::path scene = write("good.toml", kGood);
  EXPECT_EQ(run("render " + scene.string() + " -o " + (dir_ / "x.bmp").string()).status, 2);
  EXPECT_EQ(run("render " + (dir_ / "absent.toml").string()).status, 2);
  EXPECT_EQ(
      run("render " + scene.string() + " --set camera.fov=500 -o " + (dir_ / "x.exr").string())
          .status,
      2);
  EXPECT_EQ(run("render " + scene.string() + " --set nosuch.key=1").status, 2);
  EXPECT_EQ(run("trace " + scene.string() + " --pixel 1").status, 2);
  EXPECT_EQ(run("trace " + scene.string() + " --pixel 99,1").status, 2);
  EXPECT_EQ(run("trace " + scene.string()).status, 2);
  EXPECT_EQ(run("frobnicate").status, 2);
  const RunResult frames =
      run("render " + scene.string() + " --frames 3 -o " + (dir_ / "x.exr").string());
  EXPECT_EQ(frames.status, 2);
  EXPECT_NE(frames.output.find("--frames"), std::string::npos) << frames.output;
  EXPECT_EQ(run("render " + scene.string() + " --backend vulkan --frames 0").status, 2);
  EXPECT_EQ(fileCount(), 0);
}

TEST_F(Cli, RenderWritesEveryAovAndOverridesApply) {
  const fs::path scene = write("good.toml", kGood);
  const fs::path out = dir_ / "frame.exr";
  const RunResult r =
      run("render " + scene.string() + " -o " + out.string() + " --width 20 --height 10 --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  const bendray::Film film = bendray::readFilm(out);
  EXPECT_EQ(film.width(), 20);
  EXPECT_EQ(film.height(), 10);
  int captured = 0;
  for (int j = 0; j < film.height(); ++j)
    for (int i = 0; i < film.width(); ++i) {
      const int fate = static_cast<int>(film.at(bendray::Aov::Fate, i, j));
      captured += fate == 1;
      EXPECT_EQ(fate == 2, film.at(bendray::Aov::Id, i, j) >= 0);
    }
  EXPECT_GT(captured, 0);
  EXPECT_EQ(film.metadata.at("bendray:backend"), "cpu");
  EXPECT_GT(std::stod(film.metadata.at("bendray:pixel_angle")), 0.0);
  const fs::path png = dir_ / "frame.png";
  ASSERT_EQ(run("render " + scene.string() + " -o " + png.string() + " --quiet").status, 0);
  EXPECT_TRUE(fs::exists(png));
}

// --strict: the image is written either way; pixels whose rays did not finish (here out
// of a 3-step budget) turn the exit status to 1 and are counted on stderr.
TEST_F(Cli, StrictExitsWithOneOnPixelsThatDidNotFinish) {
  const fs::path scene = write("good.toml", kGood);
  const fs::path out = dir_ / "frame.exr";
  const std::string small = " --width 12 --height 8 --quiet -o " + out.string();
  const RunResult clean = run("render " + scene.string() + small + " --strict");
  EXPECT_EQ(clean.status, 0) << clean.output;
  EXPECT_EQ(clean.output.find("--strict"), std::string::npos) << clean.output;
  const RunResult loose = run("render " + scene.string() + small + " --set integrator.max_steps=3");
  EXPECT_EQ(loose.status, 0) << loose.output;
  fs::remove(out);
  const RunResult strict =
      run("render " + scene.string() + small + " --set integrator.max_steps=3 --strict");
  EXPECT_EQ(strict.status, 1) << strict.output;
  EXPECT_TRUE(fs::exists(out)) << "the image is written either way";
  const bendray::Film film = bendray::readFilm(out);
  int budget = 0;
  for (int j = 0; j < film.height(); ++j)
    for (int i = 0; i < film.width(); ++i)
      budget += static_cast<int>(film.at(bendray::Aov::Fate, i, j)) ==
                static_cast<int>(bendray::Fate::BudgetExhausted);
  ASSERT_GT(budget, 0);
  EXPECT_NE(
      strict.output.find("has " + std::to_string(budget) + " pixels out of step budget, 0 failed"),
      std::string::npos)
      << strict.output;
  const RunResult help = run("render --help");
  EXPECT_NE(help.output.find("--strict"), std::string::npos) << help.output;
  EXPECT_NE(help.output.find("Exit status"), std::string::npos) << help.output;
}

// The image module (src/image/image_module.h): a command that reads no sky image and
// writes no JPEG never loads OpenImageIO (the dynamic loader lists every library it
// opens under LD_DEBUG=libs); one that writes a JPEG does.
TEST_F(Cli, OnlyCommandsWithImagesLoadOpenImageIo) {
  const fs::path scene = write("good.toml", kGood);
  // LD_DEBUG's list goes to stderr, read here with stdout.
  const std::string debug = "env LD_DEBUG=libs " + std::string(BENDRAY_BINARY);
  const auto viaDebug = [&](const std::string& args) {
    FILE* p = popen((debug + " " + args + " 2>&1").c_str(), "r");
    std::string out;
    char buf[4096];
    while (p && std::fgets(buf, sizeof buf, p)) out += buf;
    const int st = p ? pclose(p) : -1;
    EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0)
        << args << "\n"
        << out.substr(out.size() > 3000 ? out.size() - 3000 : 0);
    return out.find("libOpenImageIO") != std::string::npos;
  };
  EXPECT_FALSE(viaDebug("--help"));
  EXPECT_FALSE(viaDebug("render --help"));
  EXPECT_FALSE(viaDebug("trace " + scene.string() + " --ray 0,0,-20,0,0,1 --json"));
  // Films (EXR, PNG) are written with OpenEXR and libpng; JPEG goes through the module.
  EXPECT_FALSE(viaDebug("render " + scene.string() + " --width 8 --height 6 --quiet -o " +
                        (dir_ / "f.exr").string()));
  EXPECT_FALSE(viaDebug("render " + scene.string() + " --width 8 --height 6 --quiet -o " +
                        (dir_ / "f.png").string()));
  EXPECT_TRUE(viaDebug("render " + scene.string() + " --width 8 --height 6 --quiet -o " +
                       (dir_ / "f.jpg").string()));
  EXPECT_TRUE(fs::exists(dir_ / "f.exr"));
  EXPECT_TRUE(fs::exists(dir_ / "f.png"));
  EXPECT_TRUE(fs::exists(dir_ / "f.jpg"));
}

// Installed as PREFIX/bin/bendray with the module in PREFIX/lib/bendray/ (or beside the
// binary), the program finds it; without it, a command that needs it not (an EXR render,
// --help) still runs, and one that does (a JPEG) fails with status 1 naming where it
// looked, writing nothing.
TEST_F(Cli, TheImageModuleIsFoundBesideTheBinaryOrInLib) {
  const fs::path scene = write("good.toml", kGood);
  const fs::path build = fs::path(BENDRAY_BINARY).parent_path();
  const fs::path prefix = dir_ / "prefix";
  fs::create_directories(prefix / "bin");
  fs::create_directories(prefix / "lib" / "bendray");
  fs::copy_file(BENDRAY_BINARY, prefix / "bin" / "bendray");
  auto renderWith = [&](const fs::path& binary, const fs::path& out) {
    RunResult r;
    const std::string cmd = "env -u BENDRAY_IMAGE_MODULE " + binary.string() + " render " +
                            scene.string() + " --width 8 --height 6 --quiet -o " + out.string() +
                            " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    char buf[4096];
    while (p && std::fgets(buf, sizeof buf, p)) r.output += buf;
    const int st = p ? pclose(p) : -1;
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return r;
  };
  // Without the module: an EXR needs none, a JPEG does.
  const RunResult exr = renderWith(prefix / "bin" / "bendray", dir_ / "a.exr");
  EXPECT_EQ(exr.status, 0) << exr.output;
  EXPECT_TRUE(fs::exists(dir_ / "a.exr"));
  const RunResult missing = renderWith(prefix / "bin" / "bendray", dir_ / "a.jpg");
  EXPECT_EQ(missing.status, 1) << missing.output;
  EXPECT_NE(missing.output.find("cannot load the image module bendray_image_io.so"),
            std::string::npos)
      << missing.output;
  EXPECT_NE(missing.output.find((prefix / "lib" / "bendray" / "bendray_image_io.so").string()),
            std::string::npos)
      << missing.output;
  EXPECT_FALSE(fs::exists(dir_ / "a.jpg"));
  FILE* help =
      popen(((prefix / "bin" / "bendray").string() + " --help >/dev/null 2>&1").c_str(), "r");
  ASSERT_NE(help, nullptr);
  const int helpStatus = pclose(help);
  EXPECT_TRUE(WIFEXITED(helpStatus) && WEXITSTATUS(helpStatus) == 0);

  fs::copy_file(build / "bendray_image_io.so", prefix / "lib" / "bendray" / "bendray_image_io.so");
  const RunResult inLib = renderWith(prefix / "bin" / "bendray", dir_ / "b.jpg");
  EXPECT_EQ(inLib.status, 0) << inLib.output;
  EXPECT_TRUE(fs::exists(dir_ / "b.jpg"));
  fs::remove(prefix / "lib" / "bendray" / "bendray_image_io.so");
  fs::copy_file(build / "bendray_image_io.so", prefix / "bin" / "bendray_image_io.so");
  const RunResult beside = renderWith(prefix / "bin" / "bendray", dir_ / "c.jpg");
  EXPECT_EQ(beside.status, 0) << beside.output;
  EXPECT_TRUE(fs::exists(dir_ / "c.jpg"));
}

TEST_F(Cli, TraceJsonReportsFateInvariantsAndPoints) {
  const fs::path scene = write("good.toml", kGood);
  // Straight at the hole: captured. Well off it: escaped, and the hit sphere.
  const RunResult a = run("trace " + scene.string() + " --ray 0,0,-20,0,0,1 --json");
  ASSERT_EQ(a.status, 0) << a.output;
  const auto ja = nlohmann::json::parse(a.output);
  EXPECT_EQ(ja["fate"], "captured");
  EXPECT_GT(ja["steps"].get<int>(), 5);
  EXPECT_LT(ja["constraint_max"].get<double>(), 1e-6);
  // Static observer at r = 20: E = sqrt(1 - 2M/r) for unit local energy.
  EXPECT_NEAR(ja["E"].get<double>(), std::sqrt(1 - 2.0 / 20.0), 1e-12);

  const RunResult b = run("trace " + scene.string() + " --ray 0,30,-20,0,0,1 --json --points");
  ASSERT_EQ(b.status, 0) << b.output;
  const auto jb = nlohmann::json::parse(b.output);
  EXPECT_EQ(jb["fate"], "escaped");
  const auto esc = jb["escape_direction"];
  EXPECT_NEAR(esc[0].get<double>() * esc[0].get<double>() +
                  esc[1].get<double>() * esc[1].get<double>() +
                  esc[2].get<double>() * esc[2].get<double>(),
              1.0, 1e-12);
  EXPECT_LT(esc[1].get<double>(), 0.0) << "bent toward the hole below";
  EXPECT_EQ(jb["points"].size(), static_cast<std::size_t>(jb["steps"].get<int>() + 1));

  const RunResult c = run("trace " + scene.string() + " --ray 5,0,-5,0,0,1 --json");
  ASSERT_EQ(c.status, 0) << c.output;
  const auto jc = nlohmann::json::parse(c.output);
  EXPECT_EQ(jc["fate"], "hit");
  EXPECT_EQ(jc["hit"]["object"], 0);
  // A start inside the horizon is the user's input to fix.
  EXPECT_EQ(run("trace " + scene.string() + " --ray 0,0,0.3,1,0,0").status, 2);
}

TEST_F(Cli, InterruptStopsARenderAndLeavesTheOldOutputUntouched) {
  const fs::path scene = write("good.toml", kGood);
  const fs::path out = dir_ / "frame.exr";
  { std::ofstream(out) << "previous"; }
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string outArg = out.string(), sceneArg = scene.string();
    execl(BENDRAY_BINARY, BENDRAY_BINARY, "render", sceneArg.c_str(), "-o", outArg.c_str(),
          "--width", "4000", "--height", "3000", "--quiet", static_cast<char*>(nullptr));
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(3000));
  const auto t0 = std::chrono::steady_clock::now();
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
#if defined(__SANITIZE_ADDRESS__)
  // Under ASan the stop takes about 1.5 s on an idle machine and went past 5 s on busy
  // shared cores (docs/stability.md).
  EXPECT_LT(seconds, 15.0);
#else
  EXPECT_LT(seconds, 5.0);
#endif
  // Normally the handler turns SIGTERM into exit status 1; on a loaded machine the signal
  // may even arrive before the handler is installed, which ends the process by the signal.
  EXPECT_TRUE(WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) != 0));
  std::ifstream in(out);
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(content, "previous");
  EXPECT_EQ(fileCount(), 1) << "no temporary file left";
}
