// The CPU reference renderer: every camera ray a null geodesic, every step's chord an
// Embree query, shading by material, backgrounds by asymptotic escape direction.
// Deterministic: the same scene gives the same image bit for bit at any thread count.
#pragma once

#include "cpu/embree_scene.h"
#include "geodesic/camera.h"
#include "geodesic/tracer.h"
#include "image/background.h"
#include "image/film.h"
#include "render/disk_matter.h"
#include "render/render_setup.h"
#include "render/sky_light.h"
#include "scene/scene.h"

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

namespace bendray {

struct RenderOptions {
  int threads = 0;     // 0: all cores
  bool quiet = false;  // no progress bar
  // Rows [rowBegin, rowEnd) of the frame only (rowEnd 0: to the last row); the film is
  // that band, each pixel bit for bit the one a whole-frame render gives.
  int rowBegin = 0, rowEnd = 0;
  // Set by another thread to stop the render as SIGINT does (between tiles; render then
  // throws RuntimeError "interrupted"): the viewer's background reference.
  const std::atomic<bool>* cancel = nullptr;
};

struct RenderStats {
  double seconds = 0;
  std::int64_t primaryRays = 0;
  std::int64_t rays = 0;                         // primary, shadow and reflected geodesics
  std::int64_t steps = 0;                        // accepted integration steps, all rays
  std::int64_t segmentQueries = 0;               // Embree queries, all rays
  std::array<std::int64_t, kFateCount> fates{};  // of the pixels (first sample)
};

// Colours of the fates that have no radiance (failures are never black:
// docs/conventions.md "Ray fates").
inline const dvec3 kNumericalFailureColor{1.0, 0.0, 1.0};  // magenta
inline const dvec3 kBudgetExhaustedColor{0.0, 1.0, 1.0};   // cyan

class CpuRenderer {
 public:
  // Builds the spacetime, the Embree scene, the background and the camera.
  explicit CpuRenderer(const Scene& scene);

  Film render(const RenderOptions& options, RenderStats* stats = nullptr);

  // One primary ray, as the renderer traces it (for bendray trace).
  TraceResult tracePixel(double px, double py, bool recordPath) const;
  TraceResult traceFrom(const dvec3& position, const dvec3& direction, bool recordPath) const;

  const Scene& scene() const { return scene_; }
  const Spacetime& spacetime() const { return *spacetime_; }
  const Camera& camera() const { return *camera_; }
  ModelKind model() const { return model_; }
  const TraceOptions& traceOptions() const { return traceOptions_; }

 private:
  explicit CpuRenderer(RenderSetup setup);
  struct Counters {
    std::int64_t rays = 0, steps = 0, queries = 0;
  };
  // What a camera ray's first trace met, for the redshift and disk.r channels.
  struct Seen {
    double redshift = 0, diskRadius = 0;
  };
  // The radiance along a traced ray; `seen` (the camera ray's first trace only) gets the
  // redshift of what it met. observerRatio: (p.u_obs) / p_t of the ray's momentum where it
  // started, u_obs the 4-velocity of the observer it was launched for (the camera's, or
  // the static observer's at a mirror).
  dvec3 shade(const TraceResult& r, int depth, Counters& c, double observerRatio,
              Seen* seen = nullptr) const;
  // p.u_em of the ray's momentum at the hit with the emitter there: disk matter on its
  // circular orbit, anything else static. 0 where no static observer exists (g_tt >= 0).
  double emitterMomentumDot(const TraceResult& r, double* diskRadius) const;
  bool lightVisible(const dvec3& point, const dvec3& normal, const Light& light, Counters& c) const;
  // Where sample s of pixel (i, j) looks, in pixel coordinates: the centre, or jittered
  // deterministically with samples > 1.
  dvec2 samplePosition(int i, int j, int s) const;
  // A pixel from its samples' primary rays, traced (primary[s] for sample s): shading,
  // the mean colour, the AOVs of the first sample.
  PixelResult renderPixel(const GeodesicState* starts, const TraceResult* primary,
                          Counters& c) const;

  Scene scene_;
  ModelKind model_;
  std::unique_ptr<Spacetime> spacetime_;
  std::unique_ptr<EmbreeScene> geometry_;
  std::unique_ptr<Background> background_;
  SkyLight sky_;  // how the sky's light is shifted (background.doppler)
  std::unique_ptr<Camera> camera_;
  TraceOptions traceOptions_;
  std::vector<DiskMatter> disks_;  // per object (used for disks only)
};

}  // namespace bendray
