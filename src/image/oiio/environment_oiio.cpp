// Equirectangular and cube-map skies through OpenImageIO's TextureSystem
// (image/environment_map.h); part of the image module (image/image_module.h).
#include "core/error.h"
#include "image/image_module.h"

#include <OpenImageIO/Imath.h>  // before texture.h: V3fParam needs the complete Imath::V3f
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagecache.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/texture.h>

#include <fmt/format.h>
#include <shared/sky.h>

#include <algorithm>
#include <cmath>

namespace bendray {
namespace {

// sRGB decoding (IEC 61966-2-1:1999): kernels/shared/sky.h.
using shared::srgbDecode;

// Direction of texture coordinates (s, t) of a latlong map (environment_map.h).
dvec3 latlongDirection(double s, double t) {
  const double longitude = 2.0 * kPi * (0.5 - s);
  const double latitude = kPi * (0.5 - t);
  return {std::sin(longitude) * std::cos(latitude), std::sin(latitude),
          std::cos(longitude) * std::cos(latitude)};
}

// RGB pixels of a vertical-strip cube map in OpenEXR's layout (ImfEnvmap.h, CubeMap):
// faces +x, -x, +y, -y, +z, -z from the top, each F × F; within a face, column
// coordinate a and row coordinate b (both in [-1, 1], left to right and top to bottom)
// look toward
//   +x: ( 1, -b,  a)   -x: (-1, -b, -a)   +y: ( a,  1, -b)
//   -y: ( a, -1,  b)   +z: (-a, -b,  1)   -z: ( a, -b, -1)
// and, as in OpenEXR, the edge texels' centres lie on the cube's edges.
class CubeMap {
 public:
  CubeMap(const std::vector<float>& rgb, int faceSize) : rgb_(rgb), faceSize_(faceSize) {}

  // Bilinear lookup of the face that `d` points into.
  dvec3 sample(const dvec3& d) const {
    const dvec3 m = glm::abs(d);
    int face;
    double a, b;
    if (m.x >= m.y && m.x >= m.z) {
      face = d.x >= 0 ? 0 : 1;
      a = (d.x >= 0 ? d.z : -d.z) / m.x;
      b = -d.y / m.x;
    } else if (m.y >= m.z) {
      face = d.y >= 0 ? 2 : 3;
      a = d.x / m.y;
      b = (d.y >= 0 ? -d.z : d.z) / m.y;
    } else {
      face = d.z >= 0 ? 4 : 5;
      a = (d.z >= 0 ? -d.x : d.x) / m.z;
      b = -d.y / m.z;
    }
    const double last = faceSize_ - 1;
    const double x = std::clamp((a + 1) / 2 * last, 0.0, last);
    const double y = std::clamp((b + 1) / 2 * last, 0.0, last);
    const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    const int x1 = std::min(x0 + 1, faceSize_ - 1), y1 = std::min(y0 + 1, faceSize_ - 1);
    const double fx = x - x0, fy = y - y0;
    const int row = face * faceSize_;
    return (texel(x0, row + y0) * (1 - fx) + texel(x1, row + y0) * fx) * (1 - fy) +
           (texel(x0, row + y1) * (1 - fx) + texel(x1, row + y1) * fx) * fy;
  }

 private:
  dvec3 texel(int x, int y) const {
    const float* p = &rgb_[(static_cast<std::size_t>(y) * faceSize_ + x) * 3];
    return {p[0], p[1], p[2]};
  }
  const std::vector<float>& rgb_;
  int faceSize_;
};

// Resamples a cube map into a 4F × 2F latlong map, 3 × 3 supersamples a texel.
std::vector<float> cubeToLatlong(const std::vector<float>& cubeRgb, int faceSize, int& width,
                                 int& height) {
  const CubeMap cube(cubeRgb, faceSize);
  width = 4 * faceSize;
  height = 2 * faceSize;
  constexpr int kSuper = 3;
  std::vector<float> out(static_cast<std::size_t>(width) * height * 3);
  for (int j = 0; j < height; ++j) {
    for (int i = 0; i < width; ++i) {
      dvec3 sum(0);
      for (int sj = 0; sj < kSuper; ++sj) {
        for (int si = 0; si < kSuper; ++si) {
          const double s = (i + (si + 0.5) / kSuper) / width,
                       t = (j + (sj + 0.5) / kSuper) / height;
          sum += cube.sample(latlongDirection(s, t));
        }
      }
      sum /= double(kSuper * kSuper);
      float* p = &out[(static_cast<std::size_t>(j) * width + i) * 3];
      for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(sum[c]);
    }
  }
  return out;
}

class OiioEnvironment final : public EnvironmentLookup {
 public:
  OiioEnvironment(const std::filesystem::path& image, const std::filesystem::path& sceneFile);
  ~OiioEnvironment() override;
  OiioEnvironment(const OiioEnvironment&) = delete;
  OiioEnvironment& operator=(const OiioEnvironment&) = delete;
  dvec3 radiance(const dvec3& d, double footprint) const override;

 private:
  OIIO::TextureSystem* textures_ = nullptr;
  OIIO::TextureSystem::TextureHandle* handle_ = nullptr;
  // An in-memory EXR (a resampled cube map or a decoded 8-bit image) and its reader.
  std::vector<unsigned char> memoryImage_;
  std::unique_ptr<OIIO::Filesystem::IOMemReader> memoryReader_;
  void* memoryReaderPointer_ = nullptr;
};

OiioEnvironment::OiioEnvironment(const std::filesystem::path& image,
                                 const std::filesystem::path& sceneFile) {
  auto inputError = [&](const std::string& what) {
    return InputError(sceneFile.string(), 0, "background.path",
                      fmt::format("'{}': {}", image.string(), what));
  };
  auto in = OIIO::ImageInput::open(image.string());
  if (!in) throw inputError(fmt::format("cannot read the image ({})", OIIO::geterror()));
  const OIIO::ImageSpec spec = in->spec();
  const bool latlong = spec.width == 2 * spec.height;
  const bool cube = spec.height == 6 * spec.width;
  if (!latlong && !cube) {
    throw inputError(
        fmt::format("expected an equirectangular map (width = 2 x height) or a vertical-strip cube "
                    "map (height = 6 x width), found {} x {}",
                    spec.width, spec.height));
  }
  const bool srgbEncoded = !spec.format.is_floating_point();

  std::string textureName = image.string();
  if (cube || srgbEncoded) {
    // Prepare the pixels here and hand the TextureSystem an in-memory float EXR.
    const int nchannels = spec.nchannels;
    std::vector<float> pixels(static_cast<std::size_t>(spec.width) * spec.height * nchannels);
    if (!in->read_image(0, 0, 0, nchannels, OIIO::TypeDesc::FLOAT, pixels.data())) {
      throw inputError(fmt::format("cannot read the pixels ({})", in->geterror()));
    }
    std::vector<float> rgb(static_cast<std::size_t>(spec.width) * spec.height * 3);
    for (std::size_t k = 0; k < rgb.size() / 3; ++k) {
      for (int c = 0; c < 3; ++c) {
        // Grey (and grey + alpha) images give the same value to R, G and B.
        float v = pixels[k * nchannels + (nchannels >= 3 ? c : 0)];
        rgb[k * 3 + c] = srgbEncoded ? srgbDecode(v) : v;
      }
    }
    int width = spec.width, height = spec.height;
    if (cube) rgb = cubeToLatlong(rgb, spec.width, width, height);

    OIIO::Filesystem::IOVecOutput writer(memoryImage_);
    auto out = OIIO::ImageOutput::create("memory.exr");
    BENDRAY_CHECK(out != nullptr, "OpenImageIO has no EXR writer");
    out->set_ioproxy(&writer);
    const OIIO::ImageSpec memorySpec(width, height, 3, OIIO::TypeDesc::FLOAT);
    if (!(out->open("memory.exr", memorySpec) &&
          out->write_image(OIIO::TypeDesc::FLOAT, rgb.data()) && out->close())) {
      throw RuntimeError(
          fmt::format("cannot prepare the sky '{}': {}", image.string(), out->geterror()));
    }
    memoryReader_ =
        std::make_unique<OIIO::Filesystem::IOMemReader>(memoryImage_.data(), memoryImage_.size());
    memoryReaderPointer_ = memoryReader_.get();
    // A name no file has, unique to this map; .exr picks the reader.
    textureName = fmt::format("bendray-sky-{}.exr", static_cast<const void*>(this));
  }
  in->close();

  textures_ = OIIO::TextureSystem::create(/*shared=*/false);
  try {
    textures_->attribute("automip", 1);      // MIP levels for scanline images, made on demand
    textures_->attribute("gray_to_rgb", 1);  // one-channel skies give grey RGB
    textures_->attribute("max_memory_MB", 256.0f);
    textures_->attribute("latlong_up", "y");
    if (memoryReader_) {
      OIIO::ImageSpec config;
      config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &memoryReaderPointer_);
      if (!textures_->imagecache()->add_file(OIIO::ustring(textureName), nullptr, &config)) {
        throw RuntimeError(fmt::format("cannot prepare the sky '{}': {}", image.string(),
                                       textures_->imagecache()->geterror()));
      }
    }
    auto* handle = textures_->get_texture_handle(OIIO::ustring(textureName));
    OIIO::ImageSpec check;
    if (!handle || !textures_->good(handle) ||
        !textures_->get_imagespec(handle, nullptr, 0, check)) {
      throw inputError(
          fmt::format("cannot read the image as a texture ({})", textures_->geterror()));
    }
    handle_ = handle;
  } catch (...) {
    OIIO::TextureSystem::destroy(textures_);
    throw;
  }
}

OiioEnvironment::~OiioEnvironment() {
  if (textures_) OIIO::TextureSystem::destroy(textures_);
}

dvec3 OiioEnvironment::radiance(const dvec3& d, double footprint) const {
  // The filter: derivatives along two directions perpendicular to d, each the
  // footprint's diameter (OpenImageIO filters over the angle they subtend).
  const Frame frame = Frame::fromAxis(d);
  const double width = 2.0 * std::max(footprint, 0.0);
  const dvec3 dx = frame.e1 * width, dy = frame.e2 * width;
  auto v3 = [](const dvec3& v) {
    return Imath::V3f(static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z));
  };
  OIIO::TextureOpt options;
  // Bilinear within a MIP level: a texel centre gives that texel (bicubic B-splines
  // would blur even unfiltered lookups).
  options.interpmode = OIIO::TextureOpt::InterpBilinear;
  float result[3] = {0, 0, 0};
  const bool ok =
      textures_->environment(handle_, nullptr, options, v3(d), v3(dx), v3(dy), 3, result);
  if (!ok) throw RuntimeError(fmt::format("environment lookup failed: {}", textures_->geterror()));
  return dvec3(result[0], result[1], result[2]);
}

}  // namespace

std::unique_ptr<EnvironmentLookup> openOiioEnvironment(const std::filesystem::path& image,
                                                       const std::filesystem::path& sceneFile) {
  return std::make_unique<OiioEnvironment>(image, sceneFile);
}

}  // namespace bendray
