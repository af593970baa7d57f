// The Vulkan backend's own limits, checked before any device work (vulkan/capabilities.h):
// no device is needed, so these run everywhere.
#include "vulkan/capabilities.h"

#include "../scene/scene_test_util.h"
#include "core/error.h"
#include "loader/scene_loader.h"
#include "vulkan_test_util.h"

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <string>
#include <vector>

namespace bendray {
namespace {

using test::expectInputError;
using test::TempDir;

// A Schwarzschild scene with `count` holes 40 units apart along x, none ignored by the auto
// choice (the model is explicit).
std::string holes(int count) {
  std::string text = "[spacetime]\nmodel = \"schwarzschild\"\n";
  for (int i = 0; i < count; ++i)
    text += fmt::format("[[spacetime.masses]]\nposition = [{}, 0, 0]\nmass = 1\n",
                        40 * (i - count / 2));
  return text + "[camera]\nposition = [0, 300, -300]\nlook_at = [0, 0, 0]\n";
}

void writeSky(const std::filesystem::path& file, int width, int height) {
  const std::vector<float> pixels(static_cast<std::size_t>(width) * height * 3, 0.5f);
  auto out = OIIO::ImageOutput::create(file.string());
  ASSERT_TRUE(out);
  const OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::FLOAT);
  ASSERT_TRUE(out->open(file.string(), spec) &&
              out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()) && out->close())
      << out->geterror();
}

TEST(VulkanCapabilities, MoreMassesThanTheKernelHoldsAreRefusedWithTheKey) {
  const Scene eight = parseScene(holes(8), "eight.toml");
  EXPECT_NO_THROW(checkVulkanCapabilities(eight));
  const Scene nine = parseScene(holes(9), "nine.toml");
  const InputError e = expectInputError([&] { checkVulkanCapabilities(nine); });
  EXPECT_EQ(e.file(), "nine.toml");
  EXPECT_EQ(e.key(), "spacetime.masses");
  EXPECT_NE(e.detail().find("at most 8 masses, the scene has 9"), std::string::npos) << e.what();
  // In flat space the masses are not drawn at all.
  const Scene flat = parseScene(holes(9), "flat.toml", {"spacetime.model=flat"});
  EXPECT_NO_THROW(checkVulkanCapabilities(flat));
}

TEST(VulkanCapabilities, CubeMapSkyIsRefusedAnEquirectangularOneIsNot) {
  TempDir dir;
  writeSky(dir.path() / "strip.exr", 8, 48);  // a vertical-strip cube map (faces of 8 x 8)
  writeSky(dir.path() / "latlong.exr", 16, 8);
  const std::string sky = "[background]\ntype = \"image\"\npath = \"{}\"\n";
  const Scene latlong =
      parseScene(fmt::format(fmt::runtime(sky), "latlong.exr"), dir.path() / "a.toml");
  EXPECT_NO_THROW(checkVulkanCapabilities(latlong));
  const Scene strip =
      parseScene(fmt::format(fmt::runtime(sky), "strip.exr"), dir.path() / "b.toml");
  const InputError e = expectInputError([&] { checkVulkanCapabilities(strip); });
  EXPECT_EQ(e.file(), (dir.path() / "b.toml").string());
  EXPECT_EQ(e.key(), "background.path");
  EXPECT_NE(e.detail().find("equirectangular skies only"), std::string::npos) << e.what();
  EXPECT_NE(e.detail().find("8 x 48"), std::string::npos) << e.what();
}

// The command line refuses such a scene with exit status 2 and writes nothing, whether or
// not a Vulkan device exists (the check comes before the device is opened).
TEST(VulkanCapabilities, RenderExitsWithStatusTwoAndWritesNothing) {
  TempDir dir;
  const auto scene = dir.write("nine.toml", holes(9));
  const auto image = dir.path() / "out.exr";
  const std::string cmd =
      fmt::format("{} render {} --backend vulkan -q --width 8 --height 8 -o {} 2>&1",
                  test::bendrayBinary(), scene.string(), image.string());
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_TRUE(p);
  std::string output;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) output += buf;
  const int status = pclose(p);
  ASSERT_TRUE(WIFEXITED(status)) << output;
  EXPECT_EQ(WEXITSTATUS(status), 2) << output;
  EXPECT_NE(output.find("spacetime.masses"), std::string::npos) << output;
  EXPECT_NE(output.find(scene.string()), std::string::npos) << output;
  EXPECT_FALSE(std::filesystem::exists(image));
}

}  // namespace
}  // namespace bendray
