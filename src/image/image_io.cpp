// Film output and input through OpenImageIO, and the display transform (image_io.h).
#include "image/image_io.h"

#include "core/error.h"

#include <OpenImageIO/imageio.h>

#include <fmt/format.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string_view>
#include <system_error>
#include <unistd.h>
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
  throw InputError(file.string(), 0, "",
                   fmt::format("unsupported image extension '{}' (expected .exr, .png, .jpg or .jpeg)",
                               file.extension().string()));
}

// Attributes that OpenImageIO or OpenEXR put into every EXR header themselves; readFilm
// leaves them out of Film::metadata so that a round trip gives back what was written.
bool isFormatAttribute(std::string_view name) {
  return name.starts_with("oiio:") || name.starts_with("openexr:") || name == "compression" ||
         name == "DateTime";
}

// A temporary file beside `target`: ".NAME.tmp.XXXXXX.EXT", created empty and
// exclusively (mkstemps), so that no two writers share one. The real extension stays
// last because OpenImageIO picks the format from it.
std::filesystem::path createTemporaryBeside(const std::filesystem::path& target) {
  const std::filesystem::path dir = target.parent_path();
  const std::string ext = target.extension().string();
  const std::string name = "." + target.stem().string() + ".tmp.XXXXXX" + ext;
  std::string pattern = (dir.empty() ? std::filesystem::path(name) : dir / name).string();
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  const int fd = mkstemps(buffer.data(), static_cast<int>(ext.size()));
  if (fd < 0) {
    throw RuntimeError(fmt::format("cannot create a temporary file in '{}' to write '{}': {}",
                                   dir.empty() ? std::string(".") : dir.string(), target.string(),
                                   std::strerror(errno)));
  }
  close(fd);
  return std::filesystem::path(buffer.data());
}

// Removes `path` on destruction unless released (the temporary of a failed write).
class TemporaryFile {
 public:
  explicit TemporaryFile(std::filesystem::path path) : path_(std::move(path)) {}
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;
  ~TemporaryFile() {
    if (!path_.empty()) {
      std::error_code ignored;
      std::filesystem::remove(path_, ignored);
    }
  }
  const std::filesystem::path& path() const { return path_; }
  void release() { path_.clear(); }

 private:
  std::filesystem::path path_;
};

// Writes `pixels` (interleaved, spec.nchannels floats per pixel) to `file` with the format
// its extension names. Throws RuntimeError with OpenImageIO's message on failure.
void writeImage(const std::filesystem::path& file, const OIIO::ImageSpec& spec, OIIO::TypeDesc pixelType,
                const void* pixels) {
  auto out = OIIO::ImageOutput::create(file.string());
  if (!out) {
    throw RuntimeError(fmt::format("cannot write '{}': {}", file.string(), OIIO::geterror()));
  }
  const bool ok = out->open(file.string(), spec) && out->write_image(pixelType, pixels) && out->close();
  if (!ok) {
    const std::string message = out->geterror();
    throw RuntimeError(fmt::format("cannot write '{}': {}", file.string(), message));
  }
}

// sRGB transfer function (IEC 61966-2-1:1999, eq. for the encoding of linear values):
// linear light in [0, 1] to the non-linear sRGB value in [0, 1].
double srgbEncode(double linear) {
  if (linear <= 0.0031308) return 12.92 * linear;
  return 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
}

// Filmic curve: Narkowicz, "ACES Filmic Tone Mapping Curve" (blog post, January 2016),
// a rational fit to the ACES reference rendering and output transforms. Maps [0, inf)
// to [0, ~1); clamped to [0, 1].
double acesFilmic(double x) {
  constexpr double a = 2.51, b = 0.03, c = 2.43, d = 0.59, e = 0.14;
  if (x > 1e6) return 1.0;  // past saturation (the limit a/c > 1 is clamped); avoids inf/inf
  return std::clamp((x * (a * x + b)) / (x * (c * x + d) + e), 0.0, 1.0);
}

std::uint8_t quantize(double v) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
}

}  // namespace

dvec3 toneMap(const dvec3& linear, const ToneMapSettings& tone) {
  const double scale = std::exp2(tone.exposure);
  dvec3 out;
  for (int c = 0; c < 3; ++c) {
    double v = linear[c] * scale;
    // NaN and negative radiance (a failed ray, a ringing filter) display as black.
    if (!(v > 0)) v = 0;
    out[c] = std::clamp(srgbEncode(acesFilmic(v)), 0.0, 1.0);
  }
  return out;
}

void writeFilm(const Film& film, const std::filesystem::path& file, const ToneMapSettings& tone) {
  const FileKind kind = fileKindOf(file);  // before anything touches the disk
  const int width = film.width(), height = film.height();
  const std::size_t pixelCount = film.pixelCount();

  TemporaryFile temporary(createTemporaryBeside(file));
  if (kind == FileKind::Exr) {
    // Every AOV as a FLOAT channel: half would round ids and step counts. A film read
    // without hit points is written without them.
    std::vector<int> aovs;
    for (int a = 0; a < kAovCount; ++a)
      if (film.hasHitPoints || !isOptionalAov(static_cast<Aov>(a))) aovs.push_back(a);
    const int nchannels = static_cast<int>(aovs.size());
    OIIO::ImageSpec spec(width, height, nchannels, OIIO::TypeDesc::FLOAT);
    spec.channelnames.clear();
    for (int a : aovs) spec.channelnames.emplace_back(kAovNames[a]);
    spec.alpha_channel = static_cast<int>(Aov::A);
    spec.attribute("compression", "zip");
    for (const auto& [key, value] : film.metadata) spec.attribute(key, value);
    std::vector<float> pixels(pixelCount * nchannels);
    for (int c = 0; c < nchannels; ++c) {
      const std::vector<float>& plane = film.plane(static_cast<Aov>(aovs[c]));
      for (std::size_t k = 0; k < pixelCount; ++k) pixels[k * nchannels + c] = plane[k];
    }
    writeImage(temporary.path(), spec, OIIO::TypeDesc::FLOAT, pixels.data());
  } else {
    OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:ColorSpace", "sRGB");
    if (kind == FileKind::Jpeg) spec.attribute("compression", "jpeg:95");
    const std::vector<float>& r = film.plane(Aov::R);
    const std::vector<float>& g = film.plane(Aov::G);
    const std::vector<float>& b = film.plane(Aov::B);
    std::vector<std::uint8_t> pixels(pixelCount * 3);
    for (std::size_t k = 0; k < pixelCount; ++k) {
      const dvec3 display = toneMap(dvec3(r[k], g[k], b[k]), tone);
      for (int c = 0; c < 3; ++c) pixels[k * 3 + c] = quantize(display[c]);
    }
    writeImage(temporary.path(), spec, OIIO::TypeDesc::UINT8, pixels.data());
  }

  // mkstemps creates the file readable by its owner only; give the output the ordinary
  // permissions a new file gets (0666 less the umask).
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::chmod(temporary.path().c_str(), 0666 & ~mask);

  std::error_code error;
  std::filesystem::rename(temporary.path(), file, error);
  if (error) {
    throw RuntimeError(fmt::format("cannot move '{}' to '{}': {}", temporary.path().string(), file.string(),
                                   error.message()));
  }
  temporary.release();
}

Film readFilm(const std::filesystem::path& file) {
  auto in = OIIO::ImageInput::open(file.string());
  if (!in) {
    throw InputError(file.string(), 0, "", fmt::format("cannot read image: {}", OIIO::geterror()));
  }
  const OIIO::ImageSpec& spec = in->spec();
  std::array<int, kAovCount> channelOf{};
  for (int a = 0; a < kAovCount; ++a) {
    channelOf[a] = spec.channelindex(kAovNames[a]);
    if (channelOf[a] < 0 && isOptionalAov(static_cast<Aov>(a))) continue;
    if (channelOf[a] < 0) {
      throw InputError(file.string(), 0, "",
                       fmt::format("image has no channel '{}' (a bendray .exr holds {})", kAovNames[a],
                                   fmt::join(kAovNames, " ")));
    }
  }
  const int nchannels = spec.nchannels;
  std::vector<float> pixels(static_cast<std::size_t>(spec.width) * spec.height * nchannels);
  if (!in->read_image(0, 0, 0, nchannels, OIIO::TypeDesc::FLOAT, pixels.data())) {
    throw InputError(file.string(), 0, "", fmt::format("cannot read pixels: {}", in->geterror()));
  }

  Film film(spec.width, spec.height);
  const std::size_t pixelCount = film.pixelCount();
  for (int a = 0; a < kAovCount; ++a) {
    if (channelOf[a] < 0) {  // an optional channel the file lacks: its plane stays 0
      film.hasHitPoints = false;
      continue;
    }
    std::vector<float>& plane = film.plane(static_cast<Aov>(a));
    for (std::size_t k = 0; k < pixelCount; ++k) plane[k] = pixels[k * nchannels + channelOf[a]];
  }
  for (const OIIO::ParamValue& p : spec.extra_attribs) {
    const std::string name = p.name().string();
    if (p.type() == OIIO::TypeDesc::STRING && !isFormatAttribute(name)) film.metadata[name] = p.get_string();
  }
  return film;
}

}  // namespace bendray
