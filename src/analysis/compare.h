// bendray compare: how far a test film is from a reference film (docs/analysis.md).
// Fates and object ids pixel by pixel, colour error on the tone-mapped image (RMSE,
// PSNR, SSIM, CIEDE2000), escape-direction and hit-point error in pixels, and constraint
// health.
#pragma once

#include "analysis/raster.h"
#include "image/film.h"

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace bendray {

struct CompareOptions {
  double pixelAngle = 0;   // radians; > 0 overrides the metadata (--pixel-angle)
  double fovDegrees = 0;   // > 0: pixel angle from the vertical field of view (--fov)
  bool hasCamera = false;  // camera position given (--camera): overrides the metadata
  dvec3 camera{0.0};
  std::string referenceName = "reference", testName = "test";  // file names in messages
};

// Nearest-rank percentiles of a sample (p-th: the ceil(p/100 n)-th smallest value).
struct Distribution {
  std::int64_t count = 0;
  double mean = 0, p50 = 0, p95 = 0, p99 = 0, max = 0;
};
Distribution distributionOf(std::vector<double> values);
// The nearest-rank percentile p in (0, 100] of `sorted` (ascending, not empty): the
// smallest value that at least p % of the values do not exceed.
double nearestRank(const std::vector<double>& sorted, double p);

// Constraint |H|/p_t^2 over all pixels of one film.
inline constexpr double kConstraintThreshold = 1e-6;
struct ConstraintStats {
  double max = 0, p99 = 0;
  std::int64_t aboveThreshold = 0;  // pixels above kConstraintThreshold
};

struct CompareResult {
  int width = 0, height = 0;
  std::int64_t pixels = 0;

  // fatePairs[r][t]: pixels of reference fate r and test fate t (Fate values).
  std::array<std::array<std::int64_t, kFateCount>, kFateCount> fatePairs{};
  std::int64_t fateMismatches = 0;
  double fateDisagreement = 0;    // fraction of pixels
  std::int64_t idMismatches = 0;  // pixels whose object id differs (any fate)
  double idDisagreement = 0;

  // Colour on display sRGB in [0, 1] (the film's tone-mapped colour, exposure 0).
  double rmse = 0;
  double psnr = 0;      // dB, peak 1; +infinity for identical images
  double ssim = 1;      // mean SSIM of the luma Y' = 0.2126 R' + 0.7152 G' + 0.0722 B'
  Distribution deltaE;  // CIEDE2000 per pixel

  // Escape direction: angle between the two escape vectors over pixels escaped in
  // both, in pixels (angle / pixel angle).
  double pixelAngle = 0;       // radians (0 when no pixel needed it and none was known)
  std::string pixelAngleFrom;  // "metadata", "--pixel-angle", "--fov", ...
  Distribution escapeErrorPixels;

  // Hit points: over pixels that hit the same object in both, the angle the two hit
  // points subtend at the camera position, in pixels. Measured when both films carry the
  // hit.* channels and a camera position is known (--camera, else the metadata
  // bendray:camera_position of the reference, then of the test).
  bool hitMeasured = false;
  std::string hitNote;  // why not, when not measured
  dvec3 cameraPosition{0.0};
  std::string cameraFrom;  // "--camera", "reference metadata ...", ...
  Distribution hitErrorPixels;

  ConstraintStats referenceConstraint, testConstraint;
  double referenceStepsMean = 0, testStepsMean = 0;  // steps AOV, per pixel

  // Maps for the heatmap (row-major, width x height).
  std::vector<int> disagreement;  // 0 agree, 1 fate differs, 2 same fate, id differs
  std::vector<double> deltaEMap;
  std::vector<double> escapeErrorMap;  // NaN where not escaped in both
  std::vector<double> hitErrorMap;     // NaN where not the same object hit in both
};

// Throws InputError (naming the test file) when the sizes differ, or when escape or hit
// errors need a pixel angle that neither the metadata nor the options give.
CompareResult compareFilms(const Film& reference, const Film& test,
                           const CompareOptions& options = {});

nlohmann::json toJson(const CompareResult& r);
std::string summaryText(const CompareResult& r, const CompareOptions& options);

// The maps side by side with their legends: fate/id disagreement, CIEDE2000, escape
// error in pixels and, when measured, hit-point error in pixels.
Rgb8Image compareHeatmap(const CompareResult& r);

// Display sRGB of a film's colour (3 values a pixel) and its luma plane.
std::vector<double> displayColors(const Film& film);

}  // namespace bendray
