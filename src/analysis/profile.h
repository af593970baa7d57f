// bendray profile: where a render spends its integration steps (docs/analysis.md).
// Per-pixel steps, fates, the slowest 1% of pixels with a cause for each, steps inside
// and outside the influence regions, and the time split between integration and
// intersection; for the CPU reference or the Vulkan backend.
#pragma once

#include "analysis/compare.h"
#include "analysis/raster.h"
#include "cpu/cpu_renderer.h"
#include "image/film.h"
#include "scene/scene.h"
#include "vulkan/vulkan_renderer.h"

#include <nlohmann/json.hpp>

#include <array>
#include <optional>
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
  std::string reason;  // the tracer's reason (budget, failure)
};

struct StepHistogram {
  std::vector<double> edges;                                 // bins+1 edges, steps
  std::array<std::vector<std::int64_t>, kFateCount> counts;  // per fate, per bin
};

// Steps of the primary rays inside and outside the influence regions: the balls of
// radius radii[i] around each mass, as the Vulkan backend computes them for the scene
// (src/render/influence.h). A step counts as inside when it starts inside a region.
struct RegionSteps {
  std::vector<double> radii;
  std::vector<dvec3> centers;
  bool measured = false;  // false: the split is not known
  std::int64_t inside = 0, outside = 0, total = 0;
  std::vector<float> outsidePerPixel;  // steps outside the regions, per pixel
  // Vulkan: scene queries of the primary rays (one per march step's chord, one per
  // straight stretch), of which straight; and those of shadow and mirror rays.
  std::int64_t primaryQueries = 0, straightQueries = 0, secondaryQueries = 0;
  std::string note;
};

// CPU: the primary rays traced a second time with the tracer's intersector timers on.
struct CpuTimeSplit {
  double passWallSeconds = 0;
  double tracerThreadSeconds = 0;        // traceGeodesic, summed over rays, timer overhead removed
  double intersectionThreadSeconds = 0;  // queries + bounds tests
  double queryThreadSeconds = 0;         // every query timed, overhead removed
  double boundsThreadSeconds = 0;        // the sampled bounds tests, overhead removed, scaled up
  std::int64_t timedQueries = 0, boundsTests = 0, timedBoundsTests = 0;
  double timerPerCallSeconds = 0, timerInsideSeconds = 0;  // calibrateQueryTimer
  double clockReadSeconds = 0;                             // one steady_clock read, calibrated
  double overheadThreadSeconds = 0;                        // removed from the ray times
  // In the render's wall time: primary-ray integration and intersection, and the rest
  // (shading, shadow and mirror rays) = render seconds - the two.
  double integrationSeconds = 0, intersectionSeconds = 0, otherSeconds = 0;
};

// Vulkan: GPU time from timestamps, the full render and one without lights and mirrors
// (primary rays only; its film is the same, shading aside).
struct GpuTimeSplit {
  double gpuMs = 0, primaryGpuMs = 0;
  bool primaryRendered = false;  // false: the scene has no lights or mirrors (primary = full)
  // A third render with the timed kernel (VK_KHR_shader_clock; docs/vulkan.md, "Where the
  // time goes"): each invocation's subgroup clock cycles, those inside scene queries and
  // those inside integration steps, summed over pixels (all rays of a pixel: primary,
  // shadow, mirror). The fractions apportion gpuMs; the rest is shading, background, loop
  // control and lanes waiting for the others of their subgroup. clockedGpuMs is the timed render's
  // own GPU time (the clock's overhead).
  bool clocked = false;
  std::string clockNote;  // why not, when not clocked
  double clockedGpuMs = 0;
  double cyclesTotal = 0, cyclesQueries = 0, cyclesSteps = 0;
  std::vector<float> pixelCycles;
  // Shares of the invocations' cycles (0 without cycles).
  double integrationFraction() const { return cyclesTotal > 0 ? cyclesSteps / cyclesTotal : 0.0; }
  double intersectionFraction() const {
    return cyclesTotal > 0 ? cyclesQueries / cyclesTotal : 0.0;
  }
  double otherFraction() const {
    return cyclesTotal > 0 ? 1.0 - integrationFraction() - intersectionFraction() : 0.0;
  }
};

struct ProfileOptions {
  std::string backend = "cpu";  // cpu | vulkan
  RenderOptions render;         // cpu: threads, quiet
  VulkanOptions vulkan;
};

struct ProfileResult {
  std::string backend;
  Scene scene;
  Film film;
  RenderStats stats;        // cpu
  VulkanStats vulkanStats;  // vulkan
  std::string vulkanMode, vulkanPrecision;
  Distribution steps;  // per pixel
  StepHistogram histogram;
  std::array<std::int64_t, kFateCount> fates{};  // counted on the film
  RegionSteps regions;
  CpuTimeSplit cpuTime;
  GpuTimeSplit gpuTime;
  std::vector<SlowPixel> slowest;             // the slowest 1% (at least one pixel), slowest first
  std::array<std::int64_t, 5> causeCounts{};  // in the order of causeNames()
};

const std::array<const char*, 5>& causeNames();

ProfileResult profileScene(const Scene& scene, const ProfileOptions& options);

nlohmann::json toJson(const ProfileResult& p);

// The steps AOV as a false-colour panel with its colour bar.
Rgb8Image stepsPanel(const Film& film, const std::string& title);
Rgb8Image stepsPanel(const std::vector<float>& steps, int width, int height,
                     const std::string& title, const std::string& unit = "STEPS PER PIXEL");

}  // namespace bendray
