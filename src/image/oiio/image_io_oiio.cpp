// The image module (image/image_module.h): skies and JPEG files through OpenImageIO.
// Built as bendray_image_io.so and loaded with dlopen.
#include "core/atomic_file.h"
#include "core/error.h"
#include "image/image_module.h"

#include <OpenImageIO/imageio.h>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <string_view>
#include <vector>

namespace bendray {

std::unique_ptr<EnvironmentLookup> openOiioEnvironment(const std::filesystem::path& image,
                                                       const std::filesystem::path& sceneFile);

namespace {

// Writes `pixels` (interleaved, spec.nchannels floats per pixel) to `file` with the format
// its extension names. Throws RuntimeError with OpenImageIO's message on failure.
void writeImage(const std::filesystem::path& file, const OIIO::ImageSpec& spec,
                OIIO::TypeDesc pixelType, const void* pixels) {
  auto out = OIIO::ImageOutput::create(file.string());
  if (!out) {
    throw RuntimeError(fmt::format("cannot write '{}': {}", file.string(), OIIO::geterror()));
  }
  const bool ok =
      out->open(file.string(), spec) && out->write_image(pixelType, pixels) && out->close();
  if (!ok) {
    const std::string message = out->geterror();
    throw RuntimeError(fmt::format("cannot write '{}': {}", file.string(), message));
  }
}

void writeRgb8(int width, int height, const std::uint8_t* rgb, const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  AtomicFile temporary(file);
  OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:ColorSpace", "sRGB");
  if (ext == ".jpg" || ext == ".jpeg") spec.attribute("compression", "jpeg:95");
  writeImage(temporary.temporaryPath(), spec, OIIO::TypeDesc::UINT8, rgb);
  temporary.commit();
}

std::string readSize(const std::filesystem::path& file, int& width, int& height) {
  auto in = OIIO::ImageInput::open(file.string());
  if (!in) return fmt::format("cannot read the image ({})", OIIO::geterror());
  width = in->spec().width;
  height = in->spec().height;
  return "";
}

std::string readPixels(const std::filesystem::path& file, ImagePixels& out) {
  auto in = OIIO::ImageInput::open(file.string());
  if (!in) return fmt::format("cannot read the image ({})", OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  out.width = spec.width;
  out.height = spec.height;
  out.channels = spec.nchannels;
  out.floatingPoint = spec.format.is_floating_point();
  out.pixels.assign(static_cast<std::size_t>(spec.width) * spec.height * spec.nchannels, 0.0f);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, out.pixels.data()))
    throw RuntimeError(
        fmt::format("cannot read the pixels of '{}': {}", file.string(), in->geterror()));
  return "";
}

const ImageModule kModule = [] {
  ImageModule m;
  m.abi = kImageModuleAbi;
  m.writeRgb8 = writeRgb8;
  m.readSize = readSize;
  m.readPixels = readPixels;
  m.openEnvironment = openOiioEnvironment;
  return m;
}();

}  // namespace
}  // namespace bendray

extern "C" __attribute__((visibility("default"))) const bendray::ImageModule*
bendray_image_module() {
  return &bendray::kModule;
}
