// compareFilms on films with known differences, and bendray compare on the command line.
#include "analysis/compare.h"
#include "analysis_test_util.h"
#include "core/error.h"
#include "image/image_io.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>

namespace bendray {
namespace {

using testing::TempDir;

// A film of escaped pixels whose escape direction at (i, j) has longitude i * step and
// latitude (j - (h - 1) / 2) * 0.05 rad; colour a grey ramp.
Film escapeField(int w, int h, double step, int shift = 0) {
  Film f(w, h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      PixelResult p;
      const double lon = (i + shift) * step, lat = (j - 0.5 * (h - 1)) * 0.05;
      p.escape = dvec3(std::cos(lat) * std::cos(lon), std::sin(lat), std::cos(lat) * std::sin(lon));
      p.color = dvec3(0.02 * i + 0.01 * j);
      p.steps = 10 + i;
      p.constraint = 1e-9;
      f.set(i, j, p);
    }
  f.metadata["bendray:pixel_angle"] = fmt::format("{:.17g}", step);
  return f;
}

TEST(Compare, IdenticalFilmsHaveNoError) {
  const Film f = escapeField(24, 16, 0.01);
  const CompareResult r = compareFilms(f, f);
  EXPECT_EQ(r.fateMismatches, 0);
  EXPECT_EQ(r.idMismatches, 0);
  EXPECT_EQ(r.fatePairs[0][0], 24 * 16);
  EXPECT_EQ(r.rmse, 0.0);
  EXPECT_TRUE(std::isinf(r.psnr));
  EXPECT_NEAR(r.ssim, 1.0, 1e-12);
  EXPECT_EQ(r.deltaE.max, 0.0);
  EXPECT_EQ(r.escapeErrorPixels.count, 24 * 16);
  EXPECT_EQ(r.escapeErrorPixels.max, 0.0);
  EXPECT_EQ(r.testConstraint.aboveThreshold, 0);
  EXPECT_EQ(r.pixelAngleFrom, "reference metadata bendray:pixel_angle");
}

TEST(Compare, OnePixelShiftOfTheEscapeField) {
  // The test field is the reference moved by one column (longitude step alpha = the
  // pixel angle). Two directions at latitude lat, alpha apart in longitude, are
  // 2 asin(cos(lat) sin(alpha / 2)) apart: one pixel on the equator, less away from it.
  const int w = 20, h = 10;
  const double alpha = 0.01;
  const CompareResult r = compareFilms(escapeField(w, h, alpha), escapeField(w, h, alpha, 1));
  double mean = 0, max = 0;
  for (int j = 0; j < h; ++j) {
    const double lat = (j - 0.5 * (h - 1)) * 0.05;
    const double pixels = 2 * std::asin(std::cos(lat) * std::sin(alpha / 2)) / alpha;
    mean += pixels / h;
    max = std::max(max, pixels);
  }
  EXPECT_EQ(r.escapeErrorPixels.count, w * h);
  // Escape vectors are stored as float: ~1e-7 rad of noise, 1e-5 pixels.
  EXPECT_NEAR(r.escapeErrorPixels.mean, mean, 1e-4);
  EXPECT_NEAR(r.escapeErrorPixels.max, max, 1e-4);
  EXPECT_NEAR(r.escapeErrorPixels.max, 2 * std::asin(std::cos(0.025) * std::sin(alpha / 2)) / alpha, 1e-4);
  EXPECT_LT(r.escapeErrorPixels.mean, 0.99);  // rows off the equator shrink it
  EXPECT_GT(r.escapeErrorPixels.mean, 0.98);
  // A pixel angle given on the command line wins over the metadata: twice the angle,
  // half the pixels.
  CompareOptions o;
  o.pixelAngle = 2 * alpha;
  EXPECT_NEAR(compareFilms(escapeField(w, h, alpha), escapeField(w, h, alpha, 1), o).escapeErrorPixels.max, max / 2,
              1e-4);
}

TEST(Compare, PixelAngleFromTheFieldOfView) {
  Film a = escapeField(8, 6, 0.01), b = escapeField(8, 6, 0.01, 1);
  a.metadata.clear();
  b.metadata.clear();
  EXPECT_THROW(compareFilms(a, b), InputError);  // escape errors but no pixel angle
  CompareOptions o;
  o.fovDegrees = 40;
  const CompareResult r = compareFilms(a, b, o);
  EXPECT_NEAR(r.pixelAngle, 2 * std::atan(std::tan(20.0 * M_PI / 180) / 6), 1e-15);
  EXPECT_EQ(r.pixelAngleFrom, "--fov");
}

TEST(Compare, KnownRecolouringGivesKnownRmseAndPsnr) {
  // Black against black with a quarter of the pixels' red channel saturated: the
  // display values differ by exactly 1 in one channel of a quarter of the pixels, so
  // MSE = (1/4)(1/3), RMSE = sqrt(1/12), PSNR = 10 log10(12) dB.
  const int w = 16, h = 8;
  Film ref(w, h), test(w, h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      PixelResult p;
      p.fate = Fate::Captured;
      ref.set(i, j, p);
      if (i < w / 4) p.color = dvec3(1e7, 0, 0);
      test.set(i, j, p);
    }
  const CompareResult r = compareFilms(ref, test);
  EXPECT_NEAR(r.rmse, std::sqrt(1.0 / 12.0), 1e-9);
  EXPECT_NEAR(r.psnr, 10.0 * std::log10(12.0), 1e-7);
  EXPECT_EQ(r.fateMismatches, 0);
  EXPECT_EQ(r.escapeErrorPixels.count, 0);
  // CIEDE2000 of black against sRGB red (L* 53.24, a* 80.09, b* 67.20) on a quarter.
  EXPECT_NEAR(r.deltaE.p50, 0.0, 1e-12);
  EXPECT_GT(r.deltaE.max, 50.0);
  EXPECT_NEAR(r.deltaE.mean, r.deltaE.max / 4, 1e-9);
}

TEST(Compare, FateAndIdDisagreementTable) {
  Film ref = escapeField(10, 10, 0.01), test = ref;
  for (int i = 0; i < 3; ++i) {  // three escaped pixels hit object 1 in the test
    test.at(Aov::Fate, i, 0) = 2;
    test.at(Aov::Id, i, 0) = 1;
  }
  ref.at(Aov::Fate, 5, 5) = test.at(Aov::Fate, 5, 5) = 2;  // both hit, different objects
  ref.at(Aov::Id, 5, 5) = 0;
  test.at(Aov::Id, 5, 5) = 3;
  test.at(Aov::Fate, 9, 9) = 4;  // a failure
  test.at(Aov::Constraint, 9, 9) = 0.5f;
  const CompareResult r = compareFilms(ref, test);
  EXPECT_EQ(r.fatePairs[0][2], 3);
  EXPECT_EQ(r.fatePairs[0][4], 1);
  EXPECT_EQ(r.fatePairs[2][2], 1);
  EXPECT_EQ(r.fatePairs[0][0], 100 - 5);
  EXPECT_EQ(r.fateMismatches, 4);
  EXPECT_DOUBLE_EQ(r.fateDisagreement, 0.04);
  EXPECT_EQ(r.idMismatches, 4);  // the three new hits and the pixel on another object
  EXPECT_EQ(r.disagreement[55], 2);
  EXPECT_EQ(r.disagreement[0], 1);
  EXPECT_EQ(r.escapeErrorPixels.count, 100 - 5);
  EXPECT_FLOAT_EQ(static_cast<float>(r.testConstraint.max), 0.5f);
  EXPECT_EQ(r.testConstraint.aboveThreshold, 1);
  EXPECT_EQ(r.referenceConstraint.aboveThreshold, 0);
}

TEST(Compare, NearestRankPercentiles) {
  std::vector<double> v;
  for (int k = 1; k <= 200; ++k) v.push_back(k);
  const Distribution d = distributionOf(v);
  EXPECT_EQ(d.p50, 100);
  EXPECT_EQ(d.p99, 198);
  EXPECT_EQ(d.max, 200);
  EXPECT_DOUBLE_EQ(d.mean, 100.5);
}

TEST(Compare, MismatchedSizesAreAnInputError) {
  EXPECT_THROW(compareFilms(Film(4, 4), Film(4, 5)), InputError);
}

class CompareCli : public ::testing::Test {
 protected:
  TempDir dir{"compare-cli"};
};

TEST_F(CompareCli, ShiftedFieldThroughTheCommandLine) {
  writeFilm(escapeField(20, 10, 0.01), dir / "ref.exr");
  writeFilm(escapeField(20, 10, 0.01, 1), dir / "test.exr");
  const auto log = dir / "out.json";
  ASSERT_EQ(testing::runBendray(fmt::format("compare {} {} --json --heatmap {}", (dir / "ref.exr").string(),
                                            (dir / "test.exr").string(), (dir / "heat.png").string()),
                                log),
            0)
      << testing::readText(log);
  const nlohmann::json j = nlohmann::json::parse(testing::readText(log));
  EXPECT_NEAR(j["escape_error_pixels"]["max"].get<double>(), 2 * std::asin(std::cos(0.025) * std::sin(0.005)) / 0.01,
              1e-4);
  EXPECT_EQ(j["fates"]["mismatches"].get<int>(), 0);
  // The colours are the same: RMSE 0 and an infinite PSNR, which JSON writes as null.
  EXPECT_EQ(j["color"]["rmse"].get<double>(), 0.0);
  EXPECT_TRUE(j["color"]["psnr_db"].is_null());
  auto heat = OIIO::ImageInput::open((dir / "heat.png").string());
  ASSERT_TRUE(heat);
  EXPECT_GE(heat->spec().width, 3 * 360);  // three panels, each at least 360 wide
}

TEST_F(CompareCli, MismatchedSizesExitTwo) {
  writeFilm(escapeField(20, 10, 0.01), dir / "a.exr");
  writeFilm(escapeField(10, 10, 0.01), dir / "b.exr");
  const auto log = dir / "log.txt";
  EXPECT_EQ(testing::runBendray(fmt::format("compare {} {}", (dir / "a.exr").string(), (dir / "b.exr").string()), log),
            2);
  EXPECT_NE(testing::readText(log).find("10x10"), std::string::npos) << testing::readText(log);
}

TEST_F(CompareCli, MissingChannelExitsTwo) {
  writeFilm(escapeField(4, 4, 0.01), dir / "a.exr");
  // An EXR with colour only: no fate, id, steps, escape or constraint channels.
  OIIO::ImageSpec spec(4, 4, 4, OIIO::TypeDesc::FLOAT);
  std::vector<float> pixels(4 * 4 * 4, 0.5f);
  auto out = OIIO::ImageOutput::create((dir / "rgba.exr").string());
  ASSERT_TRUE(out && out->open((dir / "rgba.exr").string(), spec) &&
              out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()) && out->close());
  const auto log = dir / "log.txt";
  EXPECT_EQ(
      testing::runBendray(fmt::format("compare {} {}", (dir / "a.exr").string(), (dir / "rgba.exr").string()), log), 2);
  EXPECT_NE(testing::readText(log).find("'fate'"), std::string::npos) << testing::readText(log);
}

}  // namespace
}  // namespace bendray
