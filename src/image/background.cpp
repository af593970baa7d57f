// Backgrounds (background.h): a constant colour, the lensing checkerboard, the
// procedural star field (star_field.h) and sky images (environment_map.h).
#include "image/background.h"

#include "core/error.h"
#include "image/environment_map.h"
#include "image/star_field.h"

#include <shared/sky.h>

#include <algorithm>
#include <cmath>

namespace bendray {
namespace {

constexpr double kDegrees = 180.0 / kPi;

class ColorBackground : public Background {
 public:
  explicit ColorBackground(const dvec3& radiance) : radiance_(radiance) {}
  dvec3 radiance(const dvec3&, double) const override { return radiance_; }

 private:
  dvec3 radiance_;
};

// The celestial sphere in squares of `size` degrees of latitude and longitude about +y:
// latitude β = asin(y) from the x-z plane, longitude λ = atan2(x, z) in (-180, 180]
// degrees. The square with indices (floor(λ/size), floor(β/size)) has `color` when the
// sum of its indices is even and `color2` when odd. (Where 360 is not a multiple of
// `size`, the squares meet unevenly at λ = ±180.)
//
// Antialiasing: the pattern is box-filtered over the footprint, a box of half-width
// `footprint` in latitude and `footprint / cos β` in longitude. The checker is the XOR
// of two square waves, q(λ) ⊕ q(β) = q(λ) + q(β) - 2 q(λ) q(β) with q ∈ {0, 1}, and the
// box is separable, so its mean is exactly q̄λ + q̄β - 2 q̄λ q̄β with q̄ the 1-D means,
// which come in closed form from the square wave's antiderivative.
class CheckerBackground : public Background {
 public:
  CheckerBackground(const dvec3& color, const dvec3& color2, double sizeDegrees, double intensity)
      : color_(color * intensity), color2_(color2 * intensity), size_(sizeDegrees) {}

  dvec3 radiance(const dvec3& direction, double footprint) const override {
    const dvec3 d = glm::normalize(direction);
    const double latitude = std::atan2(d.y, std::hypot(d.x, d.z)) * kDegrees;
    const double longitude = std::atan2(d.x, d.z) * kDegrees;
    const double halfWidth = std::max(footprint, 0.0) * kDegrees;
    const double cosLatitude = std::cos(latitude / kDegrees);
    const double lonHalfWidth = cosLatitude * 180.0 > halfWidth ? halfWidth / cosLatitude : 180.0;
    const double odd =
        mix(meanSquareWave(longitude, lonHalfWidth), meanSquareWave(latitude, halfWidth));
    return color_ * (1.0 - odd) + color2_ * odd;
  }

 private:
  static double mix(double a, double b) { return a + b - 2.0 * a * b; }

  // The mean of the square wave q(x) = floor(x / size) mod 2 over [x - h, x + h], from
  // its antiderivative: kernels/shared/sky.h (the GPU's too).
  double meanSquareWave(double x, double h) const { return shared::meanSquareWave(x, h, size_); }

  dvec3 color_, color2_;
  double size_;
};

}  // namespace

std::unique_ptr<Background> makeBackground(const BackgroundSettings& settings,
                                           const std::filesystem::path& sceneFile) {
  switch (settings.type) {
    case BackgroundKind::Color:
      return std::make_unique<ColorBackground>(settings.color * settings.intensity);
    case BackgroundKind::Checker:
      if (!(settings.checkerSize > 0)) {
        throw InputError(sceneFile.string(), 0, "background.size", "must be > 0 (degrees)");
      }
      return std::make_unique<CheckerBackground>(settings.color, settings.color2,
                                                 settings.checkerSize, settings.intensity);
    case BackgroundKind::Stars:
      if (!(settings.starDensity >= 0) || !std::isfinite(settings.starDensity)) {
        throw InputError(sceneFile.string(), 0, "background.density", "must be finite and >= 0");
      }
      return std::make_unique<StarField>(settings.starDensity, settings.intensity);
    case BackgroundKind::Image:
      return std::make_unique<EnvironmentMap>(settings.path, settings.intensity, settings.rotation,
                                              sceneFile);
  }
  BENDRAY_CHECK(false, "unknown background kind");
  return nullptr;
}

}  // namespace bendray
