// Sky images: the direction-to-texel mapping, rotation, filtering, cube maps, errors.
#include "image/environment_map.h"

#include "core/error.h"
#include "image/background.h"
#include "image_test_util.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <thread>

namespace bendray {
namespace {

using test::TempDir;

constexpr int kWidth = 64, kHeight = 32;

// The documented direction of texel (i, j) of a W x H equirectangular map.
dvec3 texelDirection(int i, int j, int width, int height) {
  const double longitude = 2 * kPi * (0.5 - (i + 0.5) / width);
  const double latitude = kPi * (0.5 - (j + 0.5) / height);
  return {std::sin(longitude) * std::cos(latitude), std::sin(latitude),
          std::cos(longitude) * std::cos(latitude)};
}

void writeRgb(const std::filesystem::path& file, int width, int height, OIIO::TypeDesc type,
              const std::function<dvec3(int, int)>& colour) {
  std::vector<float> pixels(static_cast<std::size_t>(width) * height * 3);
  for (int j = 0; j < height; ++j) {
    for (int i = 0; i < width; ++i) {
      const dvec3 c = colour(i, j);
      for (int k = 0; k < 3; ++k)
        pixels[(static_cast<std::size_t>(j) * width + i) * 3 + k] = static_cast<float>(c[k]);
    }
  }
  auto out = OIIO::ImageOutput::create(file.string());
  ASSERT_TRUE(out);
  const OIIO::ImageSpec spec(width, height, 3, type);
  ASSERT_TRUE(out->open(file.string(), spec) &&
              out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()) && out->close())
      << out->geterror();
}

// A latlong map whose texels hold their own directions.
std::filesystem::path directionMap(const TempDir& dir) {
  const auto file = dir / "directions.exr";
  writeRgb(file, kWidth, kHeight, OIIO::TypeDesc::FLOAT,
           [](int i, int j) { return texelDirection(i, j, kWidth, kHeight); });
  return file;
}

void expectNear(const dvec3& a, const dvec3& b, double tolerance, const std::string& what = "") {
  EXPECT_NEAR(a.x, b.x, tolerance) << what;
  EXPECT_NEAR(a.y, b.y, tolerance) << what;
  EXPECT_NEAR(a.z, b.z, tolerance) << what;
}

TEST(EnvironmentMap, AxesLandOnTheDocumentedTexels) {
  TempDir dir;
  const EnvironmentMap sky(directionMap(dir), 1.0, 0.0, "scene.toml");
  // Each axis sees the texels that encode it: +y is the top row, +z the horizontal
  // centre, +x the left quarter, -x the right quarter, -z the left/right seam.
  const dvec3 axes[] = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
  for (const dvec3& axis : axes) {
    const dvec3 seen = sky.radiance(axis, 0);
    EXPECT_GT(glm::dot(glm::normalize(seen), axis), 0.998)
        << axis.x << " " << axis.y << " " << axis.z;
  }
  // A lookup exactly at a texel centre returns that texel.
  for (const auto& [i, j] : {std::pair{16, 8}, {32, 16}, {47, 3}, {5, 30}, {63, 12}}) {
    const dvec3 d = texelDirection(i, j, kWidth, kHeight);
    expectNear(sky.radiance(d, 0), d, 1e-4, std::to_string(i) + "," + std::to_string(j));
  }
}

TEST(EnvironmentMap, RotationTurnsTheSkyAboutY) {
  TempDir dir;
  const EnvironmentMap sky(directionMap(dir), 1.0, 90.0, "scene.toml");
  // Turned by +90 degrees about +y (right-hand rule): what was at +z is at +x, what was
  // at +x is at -z, what was at -x is at +z; the poles stay.
  expectNear(sky.radiance({1, 0, 0}, 0), {0, 0, 1}, 0.01, "+x");
  expectNear(sky.radiance({0, 0, -1}, 0), {1, 0, 0}, 0.01, "-z");
  expectNear(sky.radiance({0, 0, 1}, 0), {-1, 0, 0}, 0.01, "+z");
  EXPECT_GT(sky.radiance({0, 1, 0}, 0).y, 0.99);
  const EnvironmentMap back(directionMap(dir), 1.0, -90.0, "scene.toml");
  expectNear(back.radiance({-1, 0, 0}, 0), {0, 0, 1}, 0.01, "-x");
}

TEST(EnvironmentMap, IntensityMultiplies) {
  TempDir dir;
  const EnvironmentMap one(directionMap(dir), 1.0, 0.0, "scene.toml");
  const EnvironmentMap three(directionMap(dir), 3.0, 0.0, "scene.toml");
  const dvec3 d = glm::normalize(dvec3(0.3, 0.4, 0.5));
  expectNear(three.radiance(d, 0.01), 3.0 * one.radiance(d, 0.01), 1e-6);
}

TEST(EnvironmentMap, FootprintFilters) {
  TempDir dir;
  const auto file = dir / "stripes.exr";
  // Alternating columns of 0 and 1.
  writeRgb(file, kWidth, kHeight, OIIO::TypeDesc::FLOAT, [](int i, int) { return dvec3(i % 2); });
  const EnvironmentMap sky(file, 1.0, 0.0, "scene.toml");
  const dvec3 onOne = texelDirection(33, 16, kWidth, kHeight);
  const dvec3 onZero = texelDirection(32, 16, kWidth, kHeight);
  EXPECT_NEAR(sky.radiance(onOne, 0).x, 1.0, 1e-4);
  EXPECT_NEAR(sky.radiance(onZero, 0).x, 0.0, 1e-4);
  // A footprint of several texels (a texel is 2π/64 ≈ 0.1 rad wide) averages the stripes.
  EXPECT_NEAR(sky.radiance(onOne, 0.3).x, 0.5, 0.05);
  EXPECT_NEAR(sky.radiance(onZero, 0.3).x, 0.5, 0.05);
}

TEST(EnvironmentMap, EightBitImagesAreDecodedFromSrgb) {
  TempDir dir;
  const auto file = dir / "grey.png";
  writeRgb(file, 16, 8, OIIO::TypeDesc::UINT8, [](int, int) { return dvec3(128.0 / 255.0); });
  const EnvironmentMap sky(file, 1.0, 0.0, "scene.toml");
  const double linear = std::pow((128.0 / 255.0 + 0.055) / 1.055, 2.4);  // IEC 61966-2-1
  expectNear(sky.radiance({0.2, 0.3, 0.9}, 0), dvec3(linear), 1e-5);
}

// The documented direction of a pixel of a vertical-strip cube map (OpenEXR layout).
dvec3 cubeTexelDirection(int i, int row, int faceSize) {
  const int face = row / faceSize, j = row % faceSize;
  const double a = 2.0 * i / (faceSize - 1) - 1, b = 2.0 * j / (faceSize - 1) - 1;
  switch (face) {
    case 0: return glm::normalize(dvec3(1, -b, a));
    case 1: return glm::normalize(dvec3(-1, -b, -a));
    case 2: return glm::normalize(dvec3(a, 1, -b));
    case 3: return glm::normalize(dvec3(a, -1, b));
    case 4: return glm::normalize(dvec3(-a, -b, 1));
    default: return glm::normalize(dvec3(a, -b, -1));
  }
}

TEST(EnvironmentMap, CubeMapFacesAndOrientation) {
  TempDir dir;
  constexpr int kFace = 16;
  const auto file = dir / "cube.exr";
  writeRgb(file, kFace, 6 * kFace, OIIO::TypeDesc::FLOAT,
           [](int i, int row) { return cubeTexelDirection(i, row, kFace); });
  const EnvironmentMap sky(file, 1.0, 0.0, "scene.toml");
  // Texels holding their own directions: every lookup sees (about) its own direction,
  // the same sky a latlong map of the same directions gives.
  const dvec3 probes[] = {{0, 0, 1},         {0, 0, -1}, {1, 0, 0},     {-1, 0, 0},
                          {0, 1, 0},         {0, -1, 0}, {0.5, 0.5, 1}, {-0.7, 0.2, 0.1},
                          {0.3, -0.9, -0.4}, {1, 1, 1}};
  for (const dvec3& p : probes) {
    const dvec3 d = glm::normalize(p);
    const dvec3 seen = sky.radiance(d, 0);
    EXPECT_GT(glm::dot(glm::normalize(seen), d), 0.995) << p.x << " " << p.y << " " << p.z;
  }
  // The top-left quarter of the +z face (the 5th) looks toward +x, +y.
  const auto marked = dir / "marked.exr";
  writeRgb(marked, kFace, 6 * kFace, OIIO::TypeDesc::FLOAT, [](int i, int row) {
    return dvec3(row / kFace == 4 && i < kFace / 2 && row % kFace < kFace / 2 ? 1.0 : 0.0);
  });
  const EnvironmentMap markedSky(marked, 1.0, 0.0, "scene.toml");
  EXPECT_NEAR(markedSky.radiance(glm::normalize(dvec3(0.5, 0.5, 1)), 0).x, 1.0, 1e-3);
  EXPECT_NEAR(markedSky.radiance(glm::normalize(dvec3(-0.5, 0.5, 1)), 0).x, 0.0, 1e-3);
  EXPECT_NEAR(markedSky.radiance(glm::normalize(dvec3(0.5, -0.5, 1)), 0).x, 0.0, 1e-3);
}

TEST(EnvironmentMap, UnreadableOrMisshapenImagesAreInputErrors) {
  TempDir dir;
  auto expectInputError = [&](const std::filesystem::path& image, const std::string& fragment) {
    BackgroundSettings s;
    s.type = BackgroundKind::Image;
    s.path = image;
    try {
      makeBackground(s, "scenes/sky.toml");
      FAIL() << "expected InputError for " << image;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "scenes/sky.toml");
      EXPECT_EQ(e.key(), "background.path");
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expectInputError(dir / "missing.exr", "missing.exr");
  std::ofstream(dir / "garbage.exr") << "not an image";
  expectInputError(dir / "garbage.exr", "garbage.exr");
  writeRgb(dir / "square.exr", 8, 8, OIIO::TypeDesc::FLOAT, [](int, int) { return dvec3(1); });
  expectInputError(dir / "square.exr", "8 x 8");
}

TEST(EnvironmentMap, ConcurrentLookupsAgreeWithSerialOnes) {
  TempDir dir;
  const EnvironmentMap sky(directionMap(dir), 1.0, 30.0, "scene.toml");
  constexpr int kLookups = 2000;
  auto direction = [](int k) {
    const double t = k * 0.618034, z = 2.0 * (k + 0.5) / kLookups - 1.0;
    const double r = std::sqrt(1 - z * z);
    return dvec3(r * std::cos(2 * kPi * t), z, r * std::sin(2 * kPi * t));
  };
  std::vector<dvec3> serial(kLookups);
  for (int k = 0; k < kLookups; ++k) serial[k] = sky.radiance(direction(k), 1e-3 * (k % 7));
  std::vector<dvec3> parallel(kLookups);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int k = t; k < kLookups; k += 4)
        parallel[k] = sky.radiance(direction(k), 1e-3 * (k % 7));
    });
  }
  for (auto& th : threads) th.join();
  for (int k = 0; k < kLookups; ++k) ASSERT_EQ(parallel[k], serial[k]) << k;
}

TEST(EnvironmentMap, BundledSkiesLoad) {
  const std::filesystem::path skies =
      std::filesystem::path(BENDRAY_SOURCE_DIR) / "assets" / "skies";
  if (!std::filesystem::is_directory(skies))
    GTEST_SKIP() << "no assets/skies (run tools/fetch_assets.sh)";
  int loaded = 0;
  for (const auto& entry : std::filesystem::directory_iterator(skies)) {
    if (entry.path().extension() != ".exr") continue;
    const EnvironmentMap sky(entry.path(), 1.0, 0.0, "scene.toml");
    const dvec3 up = sky.radiance({0, 1, 0}, 0.01), horizon = sky.radiance({0, 0, 1}, 0.001);
    EXPECT_TRUE(isFinite(up) && isFinite(horizon)) << entry.path();
    EXPECT_GT(up.x + up.y + up.z + horizon.x + horizon.y + horizon.z, 0) << entry.path();
    // The (DWAB-compressed) texels themselves, as OpenImageIO decodes them, are what a
    // lookup at their documented directions gives.
    auto in = OIIO::ImageInput::open(entry.path().string());
    ASSERT_TRUE(in);
    const int width = in->spec().width, height = in->spec().height, channels = in->spec().nchannels;
    std::vector<float> pixels(static_cast<std::size_t>(width) * height * channels);
    ASSERT_TRUE(in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, pixels.data()));
    for (const auto& [i, j] :
         {std::pair{width / 2, height / 2}, {width / 4, height / 3}, {7, 5}, {width - 3, 400}}) {
      const float* p = &pixels[(static_cast<std::size_t>(j) * width + i) * channels];
      const dvec3 texel(p[0], p[1], p[2]);
      const dvec3 seen = sky.radiance(texelDirection(i, j, width, height), 0);
      expectNear(seen, texel, 1e-3 * (1 + texel.x + texel.y + texel.z), entry.path().string());
    }
    ++loaded;
  }
  EXPECT_GT(loaded, 0);
}

}  // namespace
}  // namespace bendray
