// `cmake --install` into a temporary prefix (cmake/install.cmake): the installed
// bendray, moved away from where it was installed and run with nothing pointing at the
// source or build tree, finds its chart scripts in PREFIX/share/bendray and writes a
// sweep's charts.
#include "common/process.h"

#include <gtest/gtest.h>

#include <unistd.h>

namespace fs = std::filesystem;
using bendray::testing::RunResult;
using bendray::testing::shell;

TEST(Install, TheInstalledBinaryRunsASweepWithChartsAwayFromTheBuildTree) {
  const fs::path dir =
      fs::temp_directory_path() / ("bendray_install_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  struct Cleanup {
    fs::path dir;
    ~Cleanup() { fs::remove_all(dir); }
  } cleanup{dir};
  const fs::path prefix = dir / "prefix";
  const RunResult install = shell(std::string(BENDRAY_CMAKE_COMMAND) + " --install " +
                                  BENDRAY_BUILD_DIR + " --prefix " + prefix.string());
  ASSERT_EQ(install.status, 0) << install.output;
  ASSERT_TRUE(fs::exists(prefix / "bin" / "bendray"));
  ASSERT_TRUE(fs::exists(prefix / "share" / "bendray" / "plot_sweep.py"));
  ASSERT_TRUE(fs::exists(prefix / "share" / "bendray" / "plot_profile.py"));
  // Moved: the binary finds its scripts from where it is, not from where it was built.
  const fs::path moved = dir / "elsewhere";
  fs::rename(prefix, moved);
  std::ofstream(dir / "sweep.toml")
      << "scene = \"" << BENDRAY_SOURCE_DIR << "/scenes/demo.toml\"\n"
      << "runs = 1\nset = [\"render.width=16\", \"render.height=10\"]\n"
         "[reference]\nintegrator.tolerance = 1e-10\n"
         "[[grid]]\nintegrator.method = \"rk4\"\nintegrator.step = [0.2, 0.1]\n";
  const fs::path out = dir / "out";
  // A clean environment, run from the temporary folder: no BENDRAY_TOOLS_DIR, no PATH
  // entry or working directory inside the source or build tree.
  const RunResult sweep =
      shell("cd " + dir.string() + " && env -i PATH=/usr/bin:/bin HOME=" + dir.string() + " " +
            (moved / "bin" / "bendray").string() + " sweep sweep.toml -o out --quiet");
  ASSERT_EQ(sweep.status, 0) << sweep.output;
  EXPECT_EQ(sweep.output.find("no sweep charts"), std::string::npos) << sweep.output;
  EXPECT_TRUE(fs::exists(out / "results.csv"));
  EXPECT_TRUE(fs::exists(out / "charts" / "error_vs_time.png")) << sweep.output;
  EXPECT_TRUE(fs::exists(out / "report.html"));
  // JPEG goes through the image module (src/image/image_module.h): found in lib/bendray.
  ASSERT_TRUE(fs::exists(moved / "lib" / "bendray" / "bendray_image_io.so"));
  const RunResult jpeg =
      shell("cd " + dir.string() + " && env -i PATH=/usr/bin:/bin HOME=" + dir.string() + " " +
            (moved / "bin" / "bendray").string() + " render " + BENDRAY_SOURCE_DIR +
            "/scenes/demo.toml --width 16 --height 10 -q -o demo.jpg");
  ASSERT_EQ(jpeg.status, 0) << jpeg.output;
  EXPECT_GT(fs::file_size(dir / "demo.jpg"), 100u);
  const RunResult version = shell((moved / "bin" / "bendray").string() + " --version");
  EXPECT_NE(version.output.find(BENDRAY_VERSION), std::string::npos) << version.output;
}
