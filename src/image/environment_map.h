// An image of the sky: an equirectangular (latitude-longitude) map or a cube map, looked
// up with filtering through OpenImageIO's TextureSystem (docs/backgrounds.md has the
// exact direction-to-pixel mapping).
//
// * Equirectangular: width = 2 × height. Row 0 (the top) looks toward +y; the
//   horizontal centre of the image looks toward +z, column W/4 toward +x and column
//   3W/4 toward -x (the sky seen from inside, as a camera at the origin looking along
//   +z with up +y sees it). Pixel (i, j) of W × H has longitude
//   λ = 2π (0.5 - (i + 0.5)/W), latitude β = π (0.5 - (j + 0.5)/H) and direction
//   (sin λ cos β, sin β, cos λ cos β). This is OpenImageIO's "y up" latlong convention
//   and OpenEXR's latitude-longitude map.
// * Cube map: a vertical strip of six square faces, height = 6 × width, in OpenEXR's
//   cube-map layout and orientation (faces +x, -x, +y, -y, +z, -z from the top; what
//   `exrenvmap -c` writes). OpenImageIO 2.4's environment() only reads latlong maps, so
//   a cube map is resampled once, at load, into an equirectangular map of 4F × 2F
//   texels (F = face size) held in memory.
// * 8- and 16-bit images (PNG, JPEG, ...) are taken to be sRGB-encoded and are decoded
//   to linear radiance at load; float and half images (EXR, HDR) are used as they are.
//
// `rotationDegrees` turns the sky about +y by the right-hand rule: at 90 the image's
// centre, which looked toward +z, looks toward +x.
#pragma once

#include "image/background.h"
#include "image/image_module.h"

#include <filesystem>
#include <memory>

namespace bendray {

class EnvironmentMap : public Background {
 public:
  // Throws InputError naming `sceneFile` and the key background.path when the image
  // cannot be read or has neither layout.
  EnvironmentMap(const std::filesystem::path& image, double intensity, double rotationDegrees,
                 const std::filesystem::path& sceneFile);
  ~EnvironmentMap() override;
  EnvironmentMap(const EnvironmentMap&) = delete;
  EnvironmentMap& operator=(const EnvironmentMap&) = delete;

  // Filtered over a cone of angular radius `footprint` (OpenImageIO's filter widths
  // are set to the footprint's diameter).
  dvec3 radiance(const dvec3& direction, double footprint) const override;

 private:
  std::unique_ptr<EnvironmentLookup> lookup_;  // the image module's (image_module.h)
  double intensity_;
  dmat3 worldToMap_;
};

}  // namespace bendray
