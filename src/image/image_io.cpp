// Film output and input, and the display transform (image_io.h). EXR and PNG files are
// written and read here with OpenEXR and libpng, which load in a few milliseconds;
// JPEG goes through the image module (image_module.h, OpenImageIO), loaded only then.
#include "image/image_io.h"

#include "core/atomic_file.h"
#include "core/error.h"
#include "image/image_module.h"

#include <shared/display.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfThreading.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <png.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <exception>
#include <mutex>
#include <string_view>
#include <thread>
#include <vector>

namespace bendray {
namespace {

enum class FileKind { Exr, Png, Jpeg };

std::string lowercaseExtension(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// Throws InputError for anything but .exr, .png, .jpg and .jpeg (any case).
FileKind fileKindOf(const std::filesystem::path& file) {
  const std::string ext = lowercaseExtension(file);
  if (ext == ".exr") return FileKind::Exr;
  if (ext == ".png") return FileKind::Png;
  if (ext == ".jpg" || ext == ".jpeg") return FileKind::Jpeg;
  throw InputError(
      file.string(), 0, "",
      fmt::format("unsupported image extension '{}' (expected .exr, .png, .jpg or .jpeg)",
                  file.extension().string()));
}

std::uint8_t quantize(double v) { return static_cast<std::uint8_t>(shared::displayByte(v)); }

// Attributes that OpenEXR (or OpenImageIO, for files it wrote) puts into every EXR
// header; readFilm leaves them out of Film::metadata so that a round trip gives back what
// was written.
bool isFormatAttribute(std::string_view name) {
  return name.starts_with("oiio:") || name.starts_with("openexr:") || name == "compression" ||
         name == "DateTime";
}

// OpenEXR compresses blocks of scanlines on this many threads (its pool is made once).
void useExrThreads() {
  static std::once_flag once;
  std::call_once(once, [] {
    Imf::setGlobalThreadCount(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  });
}

// Every AOV as a FLOAT channel (half would round ids and step counts), ZIP-compressed,
// the metadata as string attributes. A film read without hit points is written without
// them.
void writeExr(const Film& film, const std::filesystem::path& file) {
  const int width = film.width(), height = film.height();
  if (width <= 0 || height <= 0)
    throw RuntimeError(
        fmt::format("cannot write '{}': the image is {} x {}", file.string(), width, height));
  AtomicFile temporary(file);
  try {
    useExrThreads();
    Imf::Header header(width, height);
    header.compression() = Imf::ZIP_COMPRESSION;
    for (const auto& [key, value] : film.metadata) header.insert(key, Imf::StringAttribute(value));
    Imf::FrameBuffer frame;
    for (int a = 0; a < kAovCount; ++a) {
      if (!film.hasHitPoints && isOptionalAov(static_cast<Aov>(a))) continue;
      header.channels().insert(kAovNames[a], Imf::Channel(Imf::FLOAT));
      // OpenEXR reads the planes only; its slices take a non-const base.
      char* base =
          reinterpret_cast<char*>(const_cast<float*>(film.plane(static_cast<Aov>(a)).data()));
      frame.insert(kAovNames[a],
                   Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * width));
    }
    Imf::OutputFile out(temporary.temporaryPath().c_str(), header);
    out.setFrameBuffer(frame);
    out.writePixels(height);
  } catch (const std::exception& e) {
    throw RuntimeError(fmt::format("cannot write '{}': {}", file.string(), e.what()));
  }
  temporary.commit();
}

// 8-bit sRGB RGB through libpng's simplified API (which marks the file sRGB).
void writePngFile(int width, int height, const std::vector<std::uint8_t>& rgb,
                  const std::filesystem::path& file) {
  if (width <= 0 || height <= 0)
    throw RuntimeError(
        fmt::format("cannot write '{}': the image is {} x {}", file.string(), width, height));
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(width);
  image.height = static_cast<png_uint_32>(height);
  image.format = PNG_FORMAT_RGB;
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&image, nullptr, &size, 0, rgb.data(), 0, nullptr))
    throw RuntimeError(fmt::format("cannot write '{}': {}", file.string(), image.message));
  std::string bytes(size, '\0');
  if (!png_image_write_to_memory(&image, bytes.data(), &size, 0, rgb.data(), 0, nullptr))
    throw RuntimeError(fmt::format("cannot write '{}': {}", file.string(), image.message));
  bytes.resize(size);
  AtomicFile out(file);
  out.write(bytes);
  out.commit();
}

}  // namespace

ToneMapSettings toneMapSettings(const DisplaySettings& display) {
  ToneMapSettings t;
  t.exposure = display.exposure;
  t.autoExposure = display.autoExposure;
  t.key = display.key;
  t.curve = display.tonemap;
  return t;
}

void recordToneMap(const ToneMapSettings& tone, std::map<std::string, std::string>& metadata) {
  metadata["bendray:display_exposure"] =
      tone.autoExposure
          ? (tone.exposure == 0 ? std::string("auto") : fmt::format("auto{:+.17g}", tone.exposure))
          : fmt::format("{:.17g}", tone.exposure);
  metadata["bendray:display_key"] = fmt::format("{:.17g}", tone.key);
  metadata["bendray:display_tonemap"] = tone.curve == ToneCurve::Reinhard ? "reinhard"
                                        : tone.curve == ToneCurve::Clamp  ? "clamp"
                                                                          : "aces";
}

ToneMapSettings recordedToneMap(const std::map<std::string, std::string>& metadata) {
  ToneMapSettings t = toneMapSettings(DisplaySettings{});
  auto number = [](const std::string& text, double& out) {
    try {
      std::size_t used = 0;
      const double v = std::stod(text, &used);
      if (used == text.size() && std::isfinite(v)) out = v;
    } catch (const std::exception&) {
    }
  };
  if (const auto it = metadata.find("bendray:display_exposure"); it != metadata.end()) {
    const std::string& e = it->second;
    t.autoExposure = e.starts_with("auto");
    t.exposure = 0;
    number(t.autoExposure ? e.substr(4) : e, t.exposure);
  }
  if (const auto it = metadata.find("bendray:display_key"); it != metadata.end()) {
    number(it->second, t.key);
    if (!(t.key > 0)) t.key = DisplaySettings{}.key;
  }
  if (const auto it = metadata.find("bendray:display_tonemap"); it != metadata.end())
    t.curve = it->second == "reinhard" ? ToneCurve::Reinhard
              : it->second == "clamp"  ? ToneCurve::Clamp
                                       : ToneCurve::Aces;
  return t;
}

double luminance(const dvec3& c) { return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z; }

double logAverageLuminance(const Film& film) {
  const std::vector<float>& r = film.plane(Aov::R);
  const std::vector<float>& g = film.plane(Aov::G);
  const std::vector<float>& b = film.plane(Aov::B);
  double sum = 0;
  std::size_t count = 0;
  for (std::size_t k = 0; k < film.pixelCount(); ++k) {
    const double y = luminance(dvec3(r[k], g[k], b[k]));
    if (!(y > 0) || !std::isfinite(y)) continue;
    sum += std::log(y);
    ++count;
  }
  return count == 0 ? 0.0 : std::exp(sum / static_cast<double>(count));
}

double autoExposureStops(const Film& film, double key) {
  const double average = logAverageLuminance(film);
  return average > 0 ? std::log2(key / average) : 0.0;
}

// The tone transform is kernels/shared/display.h's, which the viewer's display pass
// evaluates on the device (ToneCurve numbers its curves as BR_TONE_* does).
static_assert(static_cast<int>(ToneCurve::Aces) == BR_TONE_ACES &&
              static_cast<int>(ToneCurve::Reinhard) == BR_TONE_REINHARD &&
              static_cast<int>(ToneCurve::Clamp) == BR_TONE_CLAMP);

double toneCurve(double x, ToneCurve curve) {
  return shared::toneCurveValue(x, static_cast<int>(curve));
}

dvec3 toneMap(const dvec3& linear, const ToneMapSettings& tone) {
  const double scale = std::exp2(tone.exposure);
  const int curve = static_cast<int>(tone.curve);
  return {shared::displayChannel(linear.x, scale, curve),
          shared::displayChannel(linear.y, scale, curve),
          shared::displayChannel(linear.z, scale, curve)};
}

void writeFilm(const Film& film, const std::filesystem::path& file, const ToneMapSettings& tone) {
  const FileKind kind = fileKindOf(file);  // before anything touches the disk
  const int width = film.width(), height = film.height();
  const std::size_t pixelCount = film.pixelCount();

  if (kind == FileKind::Exr) {
    writeExr(film, file);
    return;
  }
  const std::vector<float>& r = film.plane(Aov::R);
  const std::vector<float>& g = film.plane(Aov::G);
  const std::vector<float>& b = film.plane(Aov::B);
  ToneMapSettings fixed = tone;
  if (tone.autoExposure) fixed.exposure += autoExposureStops(film, tone.key);
  std::vector<std::uint8_t> pixels(pixelCount * 3);
  for (std::size_t k = 0; k < pixelCount; ++k) {
    const dvec3 display = toneMap(dvec3(r[k], g[k], b[k]), fixed);
    for (int c = 0; c < 3; ++c) pixels[k * 3 + c] = quantize(display[c]);
  }
  writeRgb8(width, height, pixels, file);
}

void writeRgb8(int width, int height, const std::vector<std::uint8_t>& rgb,
               const std::filesystem::path& file) {
  const FileKind kind = fileKindOf(file);
  if (kind == FileKind::Exr)
    throw InputError(file.string(), 0, "",
                     "an .exr holds a film's AOVs: expected .png or .jpg for an 8-bit image");
  BENDRAY_CHECK(rgb.size() == static_cast<std::size_t>(width) *
                                  static_cast<std::size_t>(std::max(height, 0)) * 3,
                "writeRgb8: pixel count");
  if (kind == FileKind::Png) writePngFile(width, height, rgb, file);
  else imageModule().writeRgb8(width, height, rgb.data(), file);
}

Film readFilm(const std::filesystem::path& file) {
  try {
    Imf::InputFile in(file.c_str());
    const Imf::Header& header = in.header();
    const Imath::Box2i window = header.dataWindow();
    const int width = window.max.x - window.min.x + 1, height = window.max.y - window.min.y + 1;
    Film film(width, height);
    Imf::FrameBuffer frame;
    for (int a = 0; a < kAovCount; ++a) {
      if (!header.channels().findChannel(kAovNames[a])) {
        if (isOptionalAov(static_cast<Aov>(a))) {  // its plane stays 0
          film.hasHitPoints = false;
          continue;
        }
        if (isLaterAov(static_cast<Aov>(a))) continue;  // its plane stays 0
        throw InputError(file.string(), 0, "",
                         fmt::format("image has no channel '{}' (a bendray .exr holds {})",
                                     kAovNames[a], fmt::join(kAovNames, " ")));
      }
      // The slice's base is where pixel (0, 0) would be; the data window may start elsewhere.
      char* origin = reinterpret_cast<char*>(film.plane(static_cast<Aov>(a)).data()) -
                     (static_cast<std::ptrdiff_t>(window.min.y) * width + window.min.x) *
                         static_cast<std::ptrdiff_t>(sizeof(float));
      frame.insert(kAovNames[a],
                   Imf::Slice(Imf::FLOAT, origin, sizeof(float), sizeof(float) * width));
    }
    in.setFrameBuffer(frame);
    in.readPixels(window.min.y, window.max.y);
    for (auto it = header.begin(); it != header.end(); ++it) {
      const auto* text = dynamic_cast<const Imf::StringAttribute*>(&it.attribute());
      if (text && !isFormatAttribute(it.name())) film.metadata[it.name()] = text->value();
    }
    return film;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(file.string(), 0, "", fmt::format("cannot read image: {}", e.what()));
  }
}

}  // namespace bendray
