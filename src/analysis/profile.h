// bendray profile: where a render spends its integration steps (docs/analysis.md).
// Per-pixel steps, fates, the slowest 1% of pixels with a cause for each, and the time
// split between integration and intersection.
#pragma once

#include "analysis/compare.h"
#include "analysis/raster.h"
#include "cpu/cpu_renderer.h"
#include "image/film.h"
#include "scene/scene.h"

#include <nlohmann/json.hpp>

#include <array>
#include <string>
#include <vector>

namespace bendray {

// Why a pixel was slow, from its fate and a re-trace of its primary ray with the path
// recorded. Causes, first match wins: "budget" (fate 3), "numerical failure" (fate 4),
// "photon sphere" (the path came within kPhotonSphereFactor times a mass's photon-orbit
// radius), "grazing" (a hit whose last direction makes |cos| < kGrazingCosine with the
// surface normal), otherwise "long path".
inline constexpr double kPhotonSphereFactor = 1.5;
inline constexpr double kGrazingCosine = 0.15;  // about 8.6 degrees from the tangent plane

struct SlowPixel {
  int i = 0, j = 0;
  double steps = 0;
  Fate fate = Fate::Escaped;
  int id = -1;
  double minRadiusOverPhotonOrbit = 0;  // min over the path and masses of r / r_ph
  int nearestMass = -1;                 // the mass reaching that minimum
  double hitCosine = 0;                 // |cos| of the last direction and the normal (hits)
  std::string cause;
  std::string reason;                   // the tracer's reason (budget, failure)
};

struct StepHistogram {
  std::vector<double> edges;  // bins+1 edges, steps
  std::array<std::vector<std::int64_t>, kFateCount> counts;  // per fate, per bin
};

struct ProfileResult {
  Scene scene;
  Film film;
  RenderStats stats, statsWithoutGeometry;
  Distribution steps;  // per pixel
  StepHistogram histogram;
  std::vector<SlowPixel> slowest;  // the slowest 1% (at least one pixel), slowest first
  std::array<std::int64_t, 5> causeCounts{};  // in the order of causeNames()
  // Intersection time. raw: full render minus the render without objects. scaled: the
  // render without objects gives the seconds per integration step; the full render's
  // steps at that rate are its integration time, and the rest is intersection (and
  // shading) time. The scaled figure corrects for rays that run longer without the
  // objects that stopped them.
  double intersectionSecondsRaw = 0, intersectionSecondsScaled = 0;
};

const std::array<const char*, 5>& causeNames();

ProfileResult profileScene(const Scene& scene, const RenderOptions& options);

nlohmann::json toJson(const ProfileResult& p);

// The steps AOV as a false-colour panel with its colour bar.
Rgb8Image stepsPanel(const Film& film, const std::string& title);

}  // namespace bendray
