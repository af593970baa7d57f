// A procedural star field: deterministic, the same sky at every resolution.
//
// Stars are placed cell by cell on a cube-map grid over the sphere (6 faces of
// kCellsPerFaceEdge² gnomonic cells): each cell hashes its index to a random stream that
// draws a Poisson number of stars (mean = density × kStarsPerSteradian × the cell's solid
// angle) at positions uniform in solid angle inside the cell, so the sky is the same
// whatever order or resolution it is looked at in. Each star is a spot of fixed angular
// size, a von Mises-Fisher kernel (the spherical Gaussian) of width kStarAngularSigma,
// normalized to unit integral over the sphere, times the star's flux. A lookup with
// footprint f convolves that spot with a footprint kernel of width f; the result is
// again (to first order in the widths) a normalized kernel of width
// sqrt(kStarAngularSigma² + f²), so each star's total flux on the image does not depend
// on the resolution.
#pragma once

#include "image/background.h"

#include <shared/sky.h>

#include <cstdint>
#include <vector>

namespace bendray {

struct Star {
  dvec3 direction{0, 0, 1};  // unit
  double flux = 0;           // radiance integrated over solid angle, per colour, before tint
  dvec3 tint{1, 1, 1};       // blackbody colour, Rec. 709 luminance 1
  double magnitude = 0;      // apparent magnitude the flux was drawn from
};

class StarField : public Background {
 public:
  static constexpr int kCellsPerFaceEdge = 64;
  static constexpr int kCellCount = 6 * kCellsPerFaceEdge * kCellsPerFaceEdge;
  // Roughly the naked-eye sky: ~9,000 stars brighter than magnitude 6.5.
  static constexpr double kStarsPerSteradian = 9000.0 / (4.0 * kPi);
  static constexpr double kBrightestMagnitude = -1.5;
  static constexpr double kFaintestMagnitude = 6.5;
  // Flux of a magnitude-0 star (radiance × steradian, scene units).
  static constexpr double kFluxMagnitudeZero = 1e-4;
  // Angular width of every star spot (radians): 0.02 degrees (kernels/shared/sky.h).
  static constexpr double kStarAngularSigma = shared::kStarAngularSigma;

  // density: multiplies the mean number of stars; intensity multiplies the radiance.
  explicit StarField(double density, double intensity = 1, std::uint64_t seed = 0x5eedb1ac401eULL);

  dvec3 radiance(const dvec3& direction, double footprint) const override;

  // Every star of the sky (for tests and tools).
  const std::vector<Star>& stars() const { return stars_; }
  // Stars of cell c are stars()[cellStart()[c] .. cellStart()[c + 1]) (kCellCount + 1
  // entries); the Vulkan backend uploads both.
  const std::vector<int>& cellStart() const { return cellStart_; }
  // Radiance of one star seen in `direction` with footprint `footprint`, without the
  // intensity factor; zero beyond the kernel's cut-off.
  static dvec3 starRadiance(const Star& star, const dvec3& direction, double footprint);

  // The cube-map grid.
  static int cellOf(const dvec3& direction);
  static dvec3 cellCenter(int cell);
  static double cellSolidAngle(int cell);

 private:
  std::vector<Star> stars_;
  std::vector<int> cellStart_;  // stars of cell c: stars_[cellStart_[c] .. cellStart_[c+1])
  double intensity_;
};

}  // namespace bendray
