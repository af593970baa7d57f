// The display transform of PNG/JPG output: the tone curves' values and the automatic
// exposure from the film's log-average luminance (Reinhard et al. 2002).
#include "image/image_io.h"
#include "image_test_util.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <string>

namespace bendray {
namespace {

using test::TempDir;

double srgb(double v) { return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055; }

Film filmOf(const std::vector<dvec3>& colors) {
  Film film(static_cast<int>(colors.size()), 1);
  for (int i = 0; i < film.width(); ++i) {
    PixelResult p;
    p.color = colors[i];
    film.set(i, 0, p);
  }
  return film;
}

std::vector<float> readPng(const std::filesystem::path& file, int count) {
  auto in = OIIO::ImageInput::open(file.string());
  EXPECT_TRUE(in);
  std::vector<float> pixels(count * 3);
  if (in) {
    EXPECT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, pixels.data()));
  }
  return pixels;
}

}  // namespace

TEST(Display, ToneCurvesHaveTheirClosedFormValues) {
  // Reinhard's simple operator x / (1 + x).
  EXPECT_DOUBLE_EQ(toneCurve(1.0, ToneCurve::Reinhard), 0.5);
  EXPECT_DOUBLE_EQ(toneCurve(3.0, ToneCurve::Reinhard), 0.75);
  EXPECT_DOUBLE_EQ(toneCurve(std::numeric_limits<double>::infinity(), ToneCurve::Reinhard), 1.0);
  // Narkowicz's ACES fit at 1: (2.51 + 0.03) / (2.43 + 0.59 + 0.14).
  EXPECT_NEAR(toneCurve(1.0, ToneCurve::Aces), 2.54 / 3.16, 1e-15);
  EXPECT_DOUBLE_EQ(toneCurve(0.4, ToneCurve::Clamp), 0.4);
  EXPECT_DOUBLE_EQ(toneCurve(7.0, ToneCurve::Clamp), 1.0);
  // Through toneMap: exposure, then the curve, then sRGB.
  ToneMapSettings t;
  t.curve = ToneCurve::Reinhard;
  t.exposure = 1;
  EXPECT_NEAR(toneMap({0.5, 1.5, 0.0}, t).x, srgb(0.5), 1e-12);
  EXPECT_NEAR(toneMap({0.5, 1.5, 0.0}, t).y, srgb(0.75), 1e-12);
  t.curve = ToneCurve::Clamp;
  t.exposure = -2;
  EXPECT_NEAR(toneMap({0.5, 8.0, 0.0}, t).x, srgb(0.125), 1e-12);
  EXPECT_NEAR(toneMap({0.5, 8.0, 0.0}, t).y, 1.0, 1e-12);
}

TEST(Display, LogAverageLuminanceLeavesOutBlackPixels) {
  // Luminances 0.5, 2 and 0.2126 * 4 (pure red); black and NaN pixels left out.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Film film = filmOf({{0.5, 0.5, 0.5}, {2, 2, 2}, {4, 0, 0}, {0, 0, 0}, {nan, 0, 0}});
  EXPECT_NEAR(logAverageLuminance(film), std::cbrt(0.5 * 2 * 0.2126 * 4), 1e-6);
  EXPECT_NEAR(autoExposureStops(film, 0.18), std::log2(0.18 / std::cbrt(0.8504)), 1e-6);
  EXPECT_EQ(logAverageLuminance(filmOf({{0, 0, 0}})), 0.0);
  EXPECT_EQ(autoExposureStops(filmOf({{0, 0, 0}}), 0.18), 0.0);
}

// With the automatic exposure a film is written as the same film scaled by any factor
// would be: its log-average luminance lands on the key, so a grey at the average shows
// as the key's display value.
TEST(Display, AutoExposureMapsTheLogAverageToTheKey) {
  TempDir dir;
  for (double scale : {1e-3, 1.0, 250.0}) {
    const Film film = filmOf({{scale, scale, scale},
                              {4 * scale, 4 * scale, 4 * scale},
                              {0.25 * scale, 0.25 * scale, 0.25 * scale},
                              {0, 0, 0}});
    ToneMapSettings t;
    t.autoExposure = true;
    t.key = 0.18;
    t.curve = ToneCurve::Reinhard;
    writeFilm(film, dir / "auto.png", t);
    const std::vector<float> px = readPng(dir / "auto.png", 4);
    EXPECT_NEAR(px[0], srgb(0.18 / 1.18), 0.5 / 255 + 1e-6) << scale;
    EXPECT_NEAR(px[3], srgb(0.72 / 1.72), 0.5 / 255 + 1e-6) << scale;
    EXPECT_NEAR(px[6], srgb(0.045 / 1.045), 0.5 / 255 + 1e-6) << scale;
    EXPECT_EQ(px[9], 0.0f);
  }
  // A fixed exposure adds to the automatic one: +1 stop doubles the grey's input.
  const Film film = filmOf({{3, 3, 3}});
  ToneMapSettings t;
  t.autoExposure = true;
  t.exposure = 1;
  t.curve = ToneCurve::Clamp;
  writeFilm(film, dir / "plus.png", t);
  EXPECT_NEAR(readPng(dir / "plus.png", 1)[0], srgb(0.36), 0.5 / 255 + 1e-6);
}

}  // namespace bendray

namespace bendray {

// What a render records in its EXR is what a later PNG of that EXR uses (bendray merge).
TEST(Display, RecordedToneMapRoundTrips) {
  std::map<std::string, std::string> m;
  EXPECT_TRUE(recordedToneMap(m).autoExposure);  // nothing recorded: the defaults
  EXPECT_EQ(recordedToneMap(m).curve, ToneCurve::Aces);
  ToneMapSettings t;
  t.autoExposure = false;
  t.exposure = -1.25;
  t.curve = ToneCurve::Reinhard;
  recordToneMap(t, m);
  EXPECT_EQ(m.at("bendray:display_exposure"), "-1.25");
  ToneMapSettings back = recordedToneMap(m);
  EXPECT_FALSE(back.autoExposure);
  EXPECT_EQ(back.exposure, -1.25);
  EXPECT_EQ(back.curve, ToneCurve::Reinhard);
  t.autoExposure = true;
  t.exposure = 0.5;
  t.key = 0.3;
  t.curve = ToneCurve::Clamp;
  recordToneMap(t, m);
  back = recordedToneMap(m);
  EXPECT_TRUE(back.autoExposure);
  EXPECT_EQ(back.exposure, 0.5);
  EXPECT_EQ(back.key, 0.3);
  EXPECT_EQ(back.curve, ToneCurve::Clamp);
}

}  // namespace bendray
