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
  EXPECT_NEAR(r.escapeErrorPixels.max, 2 * std::asin(std::cos(0.025) * std::sin(alpha / 2)) / alpha,
              1e-4);
  EXPECT_LT(r.escapeErrorPixels.mean, 0.99);  // rows off the equator shrink it
  EXPECT_GT(r.escapeErrorPixels.mean, 0.98);
  // A pixel angle given on the command line wins over the metadata: twice the angle,
  // half the pixels.
  CompareOptions o;
  o.pixelAngle = 2 * alpha;
  EXPECT_NEAR(
      compareFilms(escapeField(w, h, alpha), escapeField(w, h, alpha, 1), o).escapeErrorPixels.max,
      max / 2, 1e-4);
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

// A film of hits on object `id`: pixel (i, j) sees the point at distance `depth` from the
// camera `cam`, at longitude (i + shift) * step and latitude (j - (h - 1) / 2) * 0.05 rad
// around +z (as escapeField's directions).
Film hitField(int w, int h, double step, const dvec3& cam, double depth, double shift = 0,
              int id = 2) {
  Film f(w, h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      PixelResult p;
      p.fate = Fate::Hit;
      p.id = id;
      const double lon = (i + shift) * step, lat = (j - 0.5 * (h - 1)) * 0.05;
      p.hit = cam + depth * dvec3(std::cos(lat) * std::sin(lon), std::sin(lat),
                                  std::cos(lat) * std::cos(lon));
      p.color = dvec3(0.02 * i + 0.01 * j);
      f.set(i, j, p);
    }
  f.metadata["bendray:pixel_angle"] = fmt::format("{:.17g}", step);
  f.metadata["bendray:camera_position"] =
      fmt::format("{:.17g},{:.17g},{:.17g}", cam.x, cam.y, cam.z);
  return f;
}

TEST(Compare, IdenticalHitPointsHaveNoError) {
  const Film f = hitField(16, 8, 0.01, dvec3(1, 2, -3), 25);
  const CompareResult r = compareFilms(f, f);
  EXPECT_TRUE(r.hitMeasured);
  EXPECT_EQ(r.hitErrorPixels.count, 16 * 8);
  EXPECT_EQ(r.hitErrorPixels.max, 0.0);
  EXPECT_EQ(r.hitErrorPixels.mean, 0.0);
  EXPECT_EQ(r.cameraFrom, "reference metadata bendray:camera_position");
  EXPECT_EQ(r.cameraPosition, dvec3(1, 2, -3));
  EXPECT_EQ(r.escapeErrorPixels.count, 0);
}

TEST(Compare, KnownShiftOfTheHitPoints) {
  // The test's hit points are the reference's turned by half a pixel in longitude about
  // the camera and moved 20% farther along the line of sight: the angle at the camera is
  // 2 asin(cos(lat) sin(alpha / 4)), 0.5 px on the equator, and depth does not count.
  const int w = 20, h = 10;
  const double alpha = 0.01;
  const dvec3 cam(1, 2, -3);
  Film ref = hitField(w, h, alpha, cam, 25), test = hitField(w, h, alpha, cam, 30, 0.5);
  double mean = 0, max = 0;
  for (int j = 0; j < h; ++j) {
    const double lat = (j - 0.5 * (h - 1)) * 0.05;
    const double pixels = 2 * std::asin(std::cos(lat) * std::sin(alpha / 4)) / alpha;
    mean += pixels / h;
    max = std::max(max, pixels);
  }
  CompareResult r = compareFilms(ref, test);
  ASSERT_TRUE(r.hitMeasured) << r.hitNote;
  EXPECT_EQ(r.hitErrorPixels.count, w * h);
  // Hit points are stored as float: ~1e-7 relative, 1e-5 pixels here.
  EXPECT_NEAR(r.hitErrorPixels.mean, mean, 1e-4);
  EXPECT_NEAR(r.hitErrorPixels.max, max, 1e-4);
  EXPECT_NEAR(r.hitErrorPixels.max, 2 * std::asin(std::cos(0.025) * std::sin(alpha / 4)) / alpha,
              1e-4);
  EXPECT_NEAR(r.hitErrorPixels.p50, 2 * std::asin(std::cos(0.125) * std::sin(alpha / 4)) / alpha,
              1e-4);
  EXPECT_NEAR(r.hitErrorMap[0], 2 * std::asin(std::cos(0.225) * std::sin(alpha / 4)) / alpha, 1e-4);

  // Only pixels that hit the same object count: another object, a miss and a capture
  // are left out (and show in the fate / id counts instead).
  test.at(Aov::Id, 0, 0) = 5;
  test.at(Aov::Fate, 1, 0) = 0;
  ref.at(Aov::Fate, 2, 0) = 1;
  r = compareFilms(ref, test);
  EXPECT_EQ(r.hitErrorPixels.count, w * h - 3);
  EXPECT_TRUE(std::isnan(r.hitErrorMap[0]) && std::isnan(r.hitErrorMap[1]) &&
              std::isnan(r.hitErrorMap[2]));
  EXPECT_EQ(r.fateMismatches, 2);
  EXPECT_EQ(r.idMismatches, 1);

  // --camera wins over the metadata: seen from 1000 units farther back, the same
  // turn at equal depth (points 25 * alpha / 2 apart) is about 0.0125 px.
  CompareOptions o;
  o.hasCamera = true;
  o.camera = cam - dvec3(0, 0, 1000);
  r = compareFilms(ref, hitField(w, h, alpha, cam, 25, 0.5), o);
  EXPECT_EQ(r.cameraFrom, "--camera");
  EXPECT_NEAR(r.hitErrorPixels.max, 25 * alpha / 2 / 1025 / alpha, 2e-3);
}

TEST(Compare, HitErrorsNeedHitChannelsAndACamera) {
  Film ref = hitField(6, 4, 0.01, dvec3(0), 10), test = hitField(6, 4, 0.01, dvec3(0), 10, 1);
  ref.metadata.erase("bendray:camera_position");
  test.metadata.erase("bendray:camera_position");
  CompareResult r = compareFilms(ref, test);
  EXPECT_FALSE(r.hitMeasured);
  EXPECT_NE(r.hitNote.find("--camera"), std::string::npos) << r.hitNote;
  EXPECT_EQ(r.hitErrorPixels.count, 0);
  test.metadata["bendray:camera_position"] =
      "0,0,0";  // the test's metadata, when the reference has none
  r = compareFilms(ref, test);
  EXPECT_TRUE(r.hitMeasured);
  EXPECT_EQ(r.cameraFrom, "test metadata bendray:camera_position");
  EXPECT_NEAR(r.hitErrorPixels.max, 2 * std::asin(std::cos(0.025) * std::sin(0.005)) / 0.01, 1e-4);
  test.hasHitPoints = false;  // a film read from an EXR written before the hit.* channels
  r = compareFilms(ref, test);
  EXPECT_FALSE(r.hitMeasured);
  EXPECT_NE(r.hitNote.find("hit.x"), std::string::npos) << r.hitNote;
  // Hit errors need a pixel angle as escape errors do.
  ref = hitField(6, 4, 0.01, dvec3(0), 10);
  test = hitField(6, 4, 0.01, dvec3(0), 10, 1);
  ref.metadata.erase("bendray:pixel_angle");
  test.metadata.erase("bendray:pixel_angle");
  EXPECT_THROW(compareFilms(ref, test), InputError);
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
  ASSERT_EQ(testing::runBendray(
                fmt::format("compare {} {} --json --heatmap {}", (dir / "ref.exr").string(),
                            (dir / "test.exr").string(), (dir / "heat.png").string()),
                log),
            0)
      << testing::readText(log);
  const nlohmann::json j = nlohmann::json::parse(testing::readText(log));
  EXPECT_NEAR(j["escape_error_pixels"]["max"].get<double>(),
              2 * std::asin(std::cos(0.025) * std::sin(0.005)) / 0.01, 1e-4);
  EXPECT_EQ(j["fates"]["mismatches"].get<int>(), 0);
  // The colours are the same: RMSE 0 and an infinite PSNR, which JSON writes as null.
  EXPECT_EQ(j["color"]["rmse"].get<double>(), 0.0);
  EXPECT_TRUE(j["color"]["psnr_db"].is_null());
  auto heat = OIIO::ImageInput::open((dir / "heat.png").string());
  ASSERT_TRUE(heat);
  EXPECT_GE(heat->spec().width, 3 * 360);                   // three panels, each at least 360 wide
  EXPECT_EQ(j["hit_error_pixels"]["count"].get<int>(), 0);  // nothing hit, and no camera position
  EXPECT_FALSE(j["hit_points"]["measured"].get<bool>());
}

TEST_F(CompareCli, HitPointErrorThroughTheCommandLine) {
  const dvec3 cam(0, 2, -30);
  writeFilm(hitField(20, 10, 0.01, cam, 30), dir / "ref.exr");
  Film test = hitField(20, 10, 0.01, cam, 30, 0.5);
  test.metadata.erase("bendray:camera_position");
  writeFilm(test, dir / "test.exr");
  const std::string files =
      fmt::format("{} {}", (dir / "ref.exr").string(), (dir / "test.exr").string());
  const auto log = dir / "out.json";
  ASSERT_EQ(
      testing::runBendray(
          fmt::format("compare {} --json --heatmap {}", files, (dir / "heat.png").string()), log),
      0)
      << testing::readText(log);
  const nlohmann::json j = nlohmann::json::parse(testing::readText(log));
  const double expected = 2 * std::asin(std::cos(0.025) * std::sin(0.0025)) / 0.01;
  EXPECT_NEAR(j["hit_error_pixels"]["max"].get<double>(), expected, 1e-4);
  EXPECT_EQ(j["hit_error_pixels"]["count"].get<int>(), 200);
  EXPECT_EQ(j["hit_points"]["camera_from"].get<std::string>(),
            "reference metadata bendray:camera_position");
  auto heat = OIIO::ImageInput::open((dir / "heat.png").string());
  ASSERT_TRUE(heat);
  EXPECT_GE(heat->spec().width, 4 * 360);  // a fourth panel: the hit-point error
  // The human summary, and --camera from the command line.
  ASSERT_EQ(testing::runBendray(fmt::format("compare {} --camera 0,2,-1030", files), log), 0)
      << testing::readText(log);
  const std::string text = testing::readText(log);
  EXPECT_NE(text.find("hit point error over 200 pixels"), std::string::npos) << text;
  EXPECT_NE(text.find("from --camera"), std::string::npos) << text;
}

TEST_F(CompareCli, FilesWithoutHitChannelsStillCompare) {
  // An EXR written before the hit.* channels existed: compare reports everything else.
  Film old = escapeField(8, 4, 0.01);
  old.hasHitPoints = false;
  writeFilm(old, dir / "old.exr");
  const Film back = readFilm(dir / "old.exr");
  EXPECT_FALSE(back.hasHitPoints);
  auto in = OIIO::ImageInput::open((dir / "old.exr").string());
  ASSERT_TRUE(in);
  EXPECT_EQ(in->spec().nchannels, kAovCount - 3);
  EXPECT_LT(in->spec().channelindex("hit.x"), 0);
  writeFilm(escapeField(8, 4, 0.01, 1), dir / "new.exr");
  const auto log = dir / "log.txt";
  ASSERT_EQ(testing::runBendray(fmt::format("compare {} {}", (dir / "old.exr").string(),
                                            (dir / "new.exr").string()),
                                log),
            0)
      << testing::readText(log);
  EXPECT_NE(
      testing::readText(log).find("hit point error: not measured (the reference has no hit.x"),
      std::string::npos)
      << testing::readText(log);
}

TEST_F(CompareCli, MismatchedSizesExitTwo) {
  writeFilm(escapeField(20, 10, 0.01), dir / "a.exr");
  writeFilm(escapeField(10, 10, 0.01), dir / "b.exr");
  const auto log = dir / "log.txt";
  EXPECT_EQ(
      testing::runBendray(
          fmt::format("compare {} {}", (dir / "a.exr").string(), (dir / "b.exr").string()), log),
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
      testing::runBendray(
          fmt::format("compare {} {}", (dir / "a.exr").string(), (dir / "rgba.exr").string()), log),
      2);
  EXPECT_NE(testing::readText(log).find("'fate'"), std::string::npos) << testing::readText(log);
}

}  // namespace
}  // namespace bendray
