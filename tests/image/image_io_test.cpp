// Film output: EXR round trip, PNG tone mapping, atomic writes, the display transform.
#include "image/image_io.h"

#include "core/error.h"
#include "image_test_util.h"
#include "unprivileged.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>

namespace bendray {
namespace {

using test::TempDir;

// A 5 x 3 film with a distinct value in every channel of every pixel.
Film makeFilm() {
  Film film(5, 3);
  for (int j = 0; j < film.height(); ++j) {
    for (int i = 0; i < film.width(); ++i) {
      PixelResult p;
      p.color = {0.1 * i, 0.25 * j, 1.5 + i - j};
      p.alpha = (i + j) % 2;
      p.fate = static_cast<Fate>((i + 2 * j) % kFateCount);
      p.id = i - 1;
      p.steps = 17 + 1000 * i + j;
      p.escape = {std::sin(i + 0.3 * j), std::cos(i), -0.5 * j};
      p.constraint = 1e-12 * (1 + i + 7 * j);
      film.set(i, j, p);
    }
  }
  film.at(Aov::Fate, 0, 0) = 4;
  film.at(Aov::Id, 0, 0) = -1;
  film.at(Aov::Steps, 0, 0) = 17;
  film.metadata["bendray:backend"] = "cpu";
  film.metadata["bendray:render_seconds"] = "12.5";
  film.metadata["note"] = "hello, world";
  return film;
}

std::string fileBytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(ImageIo, ExrRoundTripKeepsEveryChannelExactly) {
  TempDir dir;
  const Film film = makeFilm();
  writeFilm(film, dir / "film.exr");
  const Film back = readFilm(dir / "film.exr");
  ASSERT_EQ(back.width(), film.width());
  ASSERT_EQ(back.height(), film.height());
  for (int a = 0; a < kAovCount; ++a) {
    for (int j = 0; j < film.height(); ++j) {
      for (int i = 0; i < film.width(); ++i) {
        EXPECT_EQ(back.at(static_cast<Aov>(a), i, j), film.at(static_cast<Aov>(a), i, j))
            << kAovNames[a] << " at " << i << "," << j;
      }
    }
  }
  EXPECT_EQ(back.at(Aov::Fate, 0, 0), 4.0f);
  EXPECT_EQ(back.at(Aov::Id, 0, 0), -1.0f);
  EXPECT_EQ(back.at(Aov::Steps, 0, 0), 17.0f);
  EXPECT_EQ(back.metadata, film.metadata);
}

TEST(ImageIo, ExrHoldsNamedFloatChannels) {
  TempDir dir;
  writeFilm(makeFilm(), dir / "film.exr");
  auto in = OIIO::ImageInput::open((dir / "film.exr").string());
  ASSERT_TRUE(in);
  const OIIO::ImageSpec& spec = in->spec();
  EXPECT_EQ(spec.nchannels, kAovCount);
  for (const char* name : kAovNames) {
    const int c = spec.channelindex(name);
    ASSERT_GE(c, 0) << name;
    EXPECT_EQ(spec.channelformat(c), OIIO::TypeDesc::FLOAT) << name;
  }
  EXPECT_EQ(spec.get_string_attribute("bendray:backend"), "cpu");
}

TEST(ImageIo, ReadingAnExrWithoutAChannelNamesFileAndChannel) {
  TempDir dir;
  const auto file = dir / "partial.exr";
  OIIO::ImageSpec spec(2, 2, 4, OIIO::TypeDesc::FLOAT);
  spec.channelnames = {"R", "G", "B", "A"};
  const float pixels[16] = {};
  auto out = OIIO::ImageOutput::create(file.string());
  ASSERT_TRUE(out->open(file.string(), spec) && out->write_image(OIIO::TypeDesc::FLOAT, pixels) &&
              out->close());
  try {
    readFilm(file);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file.string());
    EXPECT_NE(std::string(e.what()).find("fate"), std::string::npos) << e.what();
  }
}

TEST(ImageIo, PngHoldsToneMappedColour) {
  TempDir dir;
  Film film(4, 2);
  const dvec3 values[4] = {{0, 0, 0}, {0.18, 0.5, 1.0}, {4.0, 0.01, 0.0}, {100, 2, 0.3}};
  for (int i = 0; i < 4; ++i) {
    PixelResult p;
    p.color = values[i];
    p.alpha = 0.5;
    film.set(i, 0, p);
    p.color = values[i] * 0.5;
    film.set(i, 1, p);
  }
  const ToneMapSettings tone{.exposure = 1.0};
  writeFilm(film, dir / "film.png", tone);
  auto in = OIIO::ImageInput::open((dir / "film.png").string());
  ASSERT_TRUE(in);
  const OIIO::ImageSpec spec = in->spec();
  ASSERT_EQ(spec.width, 4);
  ASSERT_EQ(spec.height, 2);
  ASSERT_EQ(spec.nchannels, 3);  // colour only
  EXPECT_EQ(spec.format, OIIO::TypeDesc::UINT8);
  std::vector<float> pixels(4 * 2 * 3);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, pixels.data()));
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 4; ++i) {
      const dvec3 expected = toneMap(film.get(i, j).color, tone);
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(pixels[(j * 4 + i) * 3 + c], expected[c], 0.5 / 255 + 1e-6)
            << i << "," << j << " c" << c;
      }
    }
  }
  EXPECT_EQ(pixels[0], 0.0f);
}

TEST(ImageIo, JpegHoldsRgbOnly) {
  TempDir dir;
  Film film(8, 8);
  for (float& v : film.plane(Aov::G)) v = 0.5f;
  writeFilm(film, dir / "film.jpeg");
  auto in = OIIO::ImageInput::open((dir / "film.jpeg").string());
  ASSERT_TRUE(in);
  EXPECT_EQ(in->spec().nchannels, 3);
  std::vector<float> pixels(8 * 8 * 3);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, pixels.data()));
  EXPECT_NEAR(pixels[1], toneMap({0, 0.5, 0}).y, 3.0 / 255);  // lossy, but close
}

TEST(ImageIo, UnknownExtensionIsInputErrorAndWritesNothing) {
  TempDir dir;
  EXPECT_THROW(writeFilm(makeFilm(), dir / "film.tiff"), InputError);
  EXPECT_THROW(writeFilm(makeFilm(), dir / "film"), InputError);
  EXPECT_TRUE(dir.entries().empty());
}

TEST(ImageIo, WritingIntoAMissingDirectoryThrowsAndLeavesNothing) {
  TempDir dir;
  EXPECT_THROW(writeFilm(makeFilm(), dir / "missing" / "film.exr"), RuntimeError);
  // A regular file where a directory should be: unwritable even for root.
  std::ofstream(dir / "plain").put('x');
  EXPECT_THROW(writeFilm(makeFilm(), dir / "plain" / "film.png"), RuntimeError);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"plain"});
}

// Run as an unprivileged user (root, as in CI, writes into read-only directories): the
// write is refused, no temporary is left and the old file keeps its bytes. Everything
// that touches OpenImageIO runs in the child, which owns the directory.
TEST(ImageIo, WritingIntoAReadOnlyDirectoryThrowsAndLeavesNoTemporary) {
  TempDir dir;
  const int status = test::runUnprivileged(dir.path(), [&] {
    for (const std::string name : {"film.exr", "film.png"}) {
      try {
        writeFilm(makeFilm(), dir / name);
      } catch (...) {
        return 10;  // a writable directory must take the file
      }
    }
    const std::string exr = fileBytes(dir / "film.exr"), png = fileBytes(dir / "film.png");
    std::filesystem::permissions(
        dir.path(), std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
    for (const std::string name : {"film.exr", "film.png", "new.exr"}) {
      try {
        writeFilm(makeFilm(), dir / name);
        return 11;  // the write was not refused
      } catch (const RuntimeError&) {
      }
    }
    if (dir.entries() != std::vector<std::string>{"film.exr", "film.png"}) return 12;
    if (fileBytes(dir / "film.exr") != exr || fileBytes(dir / "film.png") != png) return 13;
    return 0;
  });
  std::filesystem::permissions(dir.path(), std::filesystem::perms::owner_all);
  EXPECT_NE(status, test::kCannotDropPrivileges)
      << "could not run the test as an unprivileged user";
  EXPECT_NE(status, 10) << "writing into a writable directory failed";
  EXPECT_NE(status, 11) << "writing into a read-only directory did not throw";
  EXPECT_NE(status, 12) << "a temporary or a new file was left in the read-only directory";
  EXPECT_NE(status, 13) << "a refused write changed the existing file";
  EXPECT_EQ(status, 0);
}

TEST(ImageIo, FailedWriteLeavesExistingFileUntouched) {
  TempDir dir;
  for (const std::string name : {"film.exr", "film.png"}) {
    writeFilm(makeFilm(), dir / name);
    const std::string before = fileBytes(dir / name);
    ASSERT_FALSE(before.empty());
    // OpenImageIO refuses a 0 x 0 image after the temporary file exists.
    EXPECT_THROW(writeFilm(Film(), dir / name), RuntimeError);
    EXPECT_EQ(fileBytes(dir / name), before) << name;
  }
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"film.exr", "film.png"}));
}

TEST(ImageIo, SuccessfulWriteReplacesExistingFile) {
  TempDir dir;
  Film film = makeFilm();
  writeFilm(film, dir / "film.exr");
  film.at(Aov::Steps, 2, 1) = 123456;
  writeFilm(film, dir / "film.exr");
  EXPECT_EQ(readFilm(dir / "film.exr").at(Aov::Steps, 2, 1), 123456.0f);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"film.exr"});
}

TEST(ToneMap, ZeroIsBlackAndBadValuesClampToBlack) {
  EXPECT_EQ(toneMap({0, 0, 0}), dvec3(0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(toneMap({nan, -1, -std::numeric_limits<double>::infinity()}), dvec3(0));
  EXPECT_NEAR(toneMap({std::numeric_limits<double>::infinity(), 0, 0}).x, 1.0, 1e-12);
}

TEST(ToneMap, MonotonicAndBounded) {
  double previous = -1;
  for (double x = 0; x < 50; x += 0.01) {
    const double y = toneMap({x, x, x}).x;
    EXPECT_GE(y, previous) << x;
    EXPECT_LE(y, 1.0);
    previous = y;
  }
  EXPECT_GT(toneMap({1e4, 0, 0}).x, 0.999);
}

TEST(ToneMap, KnownValues) {
  // Narkowicz's curve at 0.18: 0.18 (2.51·0.18 + 0.03) / (0.18 (2.43·0.18 + 0.59) + 0.14).
  const double x = 0.18;
  const double filmic = x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14);
  EXPECT_NEAR(filmic, 0.266899, 1e-6);
  // sRGB encoding of that value: 1.055 v^(1/2.4) - 0.055.
  EXPECT_NEAR(toneMap({x, x, x}).x, 1.055 * std::pow(filmic, 1 / 2.4) - 0.055, 1e-12);
  EXPECT_NEAR(toneMap({x, x, x}).x, 0.55346, 1e-5);
  // The linear segment of the sRGB curve below 0.0031308: slope 12.92 (the filmic curve's
  // slope at 0 is 0.03 / 0.14).
  const double tiny = 1e-6;
  EXPECT_NEAR(toneMap({tiny, 0, 0}).x, 12.92 * tiny * 0.03 / 0.14, 1e-9);
  // Exposure in stops: +1 stop doubles the input.
  EXPECT_DOUBLE_EQ(toneMap({0.09, 0, 0}, {.exposure = 1}).x, toneMap({0.18, 0, 0}).x);
}

}  // namespace
}  // namespace bendray
