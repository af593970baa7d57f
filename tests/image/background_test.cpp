// Colour and checker backgrounds, and the background factory.
#include "image/background.h"

#include "core/error.h"

#include <gtest/gtest.h>

#include <cmath>

namespace bendray {
namespace {

// Direction of longitude λ = atan2(x, z) and latitude β (degrees) on the checker sphere.
dvec3 lonLat(double lonDegrees, double latDegrees) {
  const double l = lonDegrees * kPi / 180, b = latDegrees * kPi / 180;
  return {std::sin(l) * std::cos(b), std::sin(b), std::cos(l) * std::cos(b)};
}

constexpr double kDegree = kPi / 180;

BackgroundSettings checkerSettings() {
  BackgroundSettings s;
  s.type = BackgroundKind::Checker;
  s.color = {1, 0, 0};
  s.color2 = {0, 0, 1};
  s.checkerSize = 10;
  return s;
}

void expectNear(const dvec3& a, const dvec3& b, double tolerance, const std::string& what = "") {
  EXPECT_NEAR(a.x, b.x, tolerance) << what;
  EXPECT_NEAR(a.y, b.y, tolerance) << what;
  EXPECT_NEAR(a.z, b.z, tolerance) << what;
}

TEST(ColorBackground, IsConstantTimesIntensity) {
  BackgroundSettings s;
  s.type = BackgroundKind::Color;
  s.color = {0.2, 0.4, 0.8};
  s.intensity = 2.5;
  const auto bg = makeBackground(s, "scene.toml");
  EXPECT_EQ(bg->radiance({0, 0, 1}, 0), dvec3(0.5, 1.0, 2.0));
  EXPECT_EQ(bg->radiance({-0.3, 0.9, 0.1}, 0.2), dvec3(0.5, 1.0, 2.0));
}

TEST(CheckerBackground, SquareCentresHaveExactColours) {
  const auto bg = makeBackground(checkerSettings(), "scene.toml");
  const dvec3 red(1, 0, 0), blue(0, 0, 1);
  const double footprint = 1e-4;
  EXPECT_EQ(bg->radiance(lonLat(5, 5), footprint), red);        // square (0, 0)
  EXPECT_EQ(bg->radiance(lonLat(15, 5), footprint), blue);      // (1, 0)
  EXPECT_EQ(bg->radiance(lonLat(-5, 5), footprint), blue);      // (-1, 0)
  EXPECT_EQ(bg->radiance(lonLat(5, -5), footprint), blue);      // (0, -1)
  EXPECT_EQ(bg->radiance(lonLat(-5, -5), footprint), red);      // (-1, -1)
  EXPECT_EQ(bg->radiance(lonLat(175, 85), footprint), blue);    // (17, 8)
  EXPECT_EQ(bg->radiance(lonLat(-175, -85), footprint), blue);  // (-18, -9)
  EXPECT_EQ(bg->radiance({0, 0, 1}, 0), red);                   // +z: the corner at (0, 0)
  // Squares are exact: 0.01 degrees on either side of an edge.
  EXPECT_EQ(bg->radiance(lonLat(9.99, 5), 1e-6), red);
  EXPECT_EQ(bg->radiance(lonLat(10.01, 5), 1e-6), blue);
  EXPECT_EQ(bg->radiance(lonLat(45, 19.99), 1e-6), blue);  // (4, 1)
  EXPECT_EQ(bg->radiance(lonLat(45, 20.01), 1e-6), red);   // (4, 2)
}

TEST(CheckerBackground, WideFootprintAtAnEdgeGivesTheMean) {
  const auto bg = makeBackground(checkerSettings(), "scene.toml");
  const dvec3 mean(0.5, 0, 0.5);
  // On a latitude edge, a box of ±5 degrees covers half of each square.
  expectNear(bg->radiance(lonLat(5, 0), 5 * kDegree), mean, 1e-12);
  // At a corner.
  expectNear(bg->radiance(lonLat(10, 10), 5 * kDegree), mean, 1e-12);
  // A box one period wide in latitude averages to the mean anywhere.
  expectNear(bg->radiance(lonLat(33, 12), 10 * kDegree), mean, 1e-12);
  // Half-way in: a box of ±2 degrees, 1 degree from an edge, is 3/4 one colour.
  expectNear(bg->radiance(lonLat(5, 1), 2 * kDegree), dvec3(0.75, 0, 0.25), 1e-12);
}

TEST(CheckerBackground, FilterMatchesASupersampledBox) {
  const auto bg = makeBackground(checkerSettings(), "scene.toml");
  const double lon = 8.7, lat = 41.3, half = 3.0;  // degrees; the box crosses a corner
  const double lonHalf = half / std::cos(lat * kDegree);
  constexpr int kSamples = 400;
  dvec3 sum(0);
  for (int a = 0; a < kSamples; ++a) {
    for (int b = 0; b < kSamples; ++b) {
      const double l = lon + lonHalf * (2.0 * (a + 0.5) / kSamples - 1.0);
      const double t = lat + half * (2.0 * (b + 0.5) / kSamples - 1.0);
      sum += bg->radiance(lonLat(l, t), 0);
    }
  }
  expectNear(bg->radiance(lonLat(lon, lat), half * kDegree), sum / double(kSamples * kSamples),
             2e-3);
}

TEST(CheckerBackground, IntensityMultiplies) {
  BackgroundSettings s = checkerSettings();
  s.intensity = 3;
  const auto bg = makeBackground(s, "scene.toml");
  EXPECT_EQ(bg->radiance(lonLat(5, 5), 0), dvec3(3, 0, 0));
}

TEST(MakeBackground, BadSettingsNameSceneFileAndKey) {
  BackgroundSettings s = checkerSettings();
  s.checkerSize = 0;
  try {
    makeBackground(s, "scenes/x.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "scenes/x.toml");
    EXPECT_EQ(e.key(), "background.size");
  }
  s.type = BackgroundKind::Image;
  s.path = "no/such/sky.exr";
  try {
    makeBackground(s, "scenes/x.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "scenes/x.toml");
    EXPECT_EQ(e.key(), "background.path");
    EXPECT_NE(std::string(e.what()).find("no/such/sky.exr"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace bendray
