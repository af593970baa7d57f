#include "cpu/cpu_renderer.h"

#include "core/error.h"
#include "core/progress.h"

#include <fmt/format.h>
#include <shared/cie.h>
#include <shared/emission.h>
#include <shared/hash.h>
#include <tbb/blocked_range2d.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <optional>
#include <utility>
#include <vector>

namespace bendray {

namespace {

// splitmix64 (Steele, Lea & Flood 2014), a stateless hash for deterministic jitter, and
// its top bits in [0, 1): kernels/shared/hash.h (the GPU's too).
using shared::splitmix64;
double toUnit(std::uint64_t x) { return shared::unitFromBits53(x); }

}  // namespace

CpuRenderer::CpuRenderer(const Scene& scene) : CpuRenderer(makeRenderSetup(scene)) {}

CpuRenderer::CpuRenderer(RenderSetup setup)
    : scene_(std::move(setup.scene)), model_(setup.model), spacetime_(std::move(setup.spacetime)),
      camera_(std::move(setup.camera)) {
  if (!scene_.objects.empty()) geometry_ = std::make_unique<EmbreeScene>(scene_);
  background_ = makeBackground(scene_.background, scene_.file);
  sky_ = skyLight(scene_.background);

  traceOptions_.integrator = scene_.integrator;
  traceOptions_.intersector = geometry_.get();
  // Segment tolerance: the scene's, or derived from the pixel footprint.
  const double tol = scene_.integrator.segmentTolerance;
  traceOptions_.segmentTolerance =
      tol > 0 ? tol : footprintSegmentTolerance(scene_, *spacetime_, *camera_);

  // Disk matter: on circular orbits of the Kerr-Schild mass it surrounds; its inner edge
  // (the ISCO by default) is where the Page-Thorne torque vanishes.
  disks_.resize(scene_.objects.size());
  for (std::size_t k = 0; k < scene_.objects.size(); ++k)
    if (scene_.objects[k].type == ObjectKind::Disk) disks_[k] = diskMatter(scene_, *spacetime_, k);
}

double CpuRenderer::emitterMomentumDot(const TraceResult& r, double* diskRadius) const {
  const dvec4& p = r.state.p;
  const auto object = static_cast<std::size_t>(r.hit.object);
  if (scene_.objects.at(object).type == ObjectKind::Disk) {
    const DiskMatter& d = disks_[object];
    // The curve's point at the hit, where p was taken (the chord's, r.hit.point, lies
    // within the segment tolerance of it: a p_phi of that offset times |p|).
    const dvec3 x = d.frame.toLocal(dvec3(r.state.x[1], r.state.x[2], r.state.x[3]) - d.center);
    *diskRadius = shared::kerrSchildRadius(x, d.a);
    if (d.massIndex >= 0)
      return shared::diskMatterMomentumDot(x, p[0], d.frame.toLocal(dvec3(p[1], p[2], p[3])),
                                           d.mass, d.a, d.orbit);
  }
  if (!spacetime_->hasMetric()) return 1.0;  // newtonian: no 4-momentum; shade takes g = 1
  const double gtt = spacetime_->metric(dvec4(r.state.x[0], r.hit.point))[0][0];
  return gtt < 0 ? shared::staticMomentumDot(p[0], gtt) : 0.0;
}

TraceResult CpuRenderer::tracePixel(double px, double py, bool recordPath) const {
  TraceOptions opt = traceOptions_;
  opt.recordPath = recordPath;
  return traceGeodesic(*spacetime_, camera_->ray(px, py), opt);
}

TraceResult CpuRenderer::traceFrom(const dvec3& position, const dvec3& direction,
                                   bool recordPath) const {
  TraceOptions opt = traceOptions_;
  opt.recordPath = recordPath;
  return traceGeodesic(*spacetime_, rayFromPoint(*spacetime_, position, direction), opt);
}

bool CpuRenderer::lightVisible(const dvec3& point, const dvec3& normal, const Light& light,
                               Counters& c) const {
  // Shadow rays are geodesics too. Approximation: the ray leaves the surface toward the
  // light's straight-line direction and the light counts as visible when the geodesic
  // covers the light's distance unobstructed (not captured, no hit). Exact where the
  // bending between surface and light is small; near a hole the true connecting
  // geodesic leaves at a slightly different angle, which shifts shadow edges by about
  // that bending times the distance (docs/rendering.md).
  const dvec3 toLight = light.position - point;
  const double dist = glm::length(toLight);
  if (dist <= 0) return true;
  const dvec3 dir = toLight / dist;
  const double eps = 1e-6 * std::max(1.0, glm::length(point)) + 1e-9;
  const dvec3 origin = point + normal * (glm::dot(normal, dir) >= 0 ? eps : -eps);
  ++c.rays;
  if (spacetime_->masses().empty() || remainingBending(*spacetime_, origin, dir) < 1e-9) {
    if (!geometry_) return true;
    SegmentHit hit;
    ++c.queries;
    return !geometry_->intersectRay(origin, dir, dist * (1.0 - 1e-9), hit);
  }
  TraceOptions opt = traceOptions_;
  opt.maxPathLength = dist;
  TraceResult r;
  try {
    r = traceGeodesic(*spacetime_, rayFromPoint(*spacetime_, origin, dir), opt);
  } catch (const RuntimeError&) {
    return false;  // inside a horizon: no light arrives
  }
  c.steps += r.steps;
  c.queries += r.segmentQueries;
  return r.fate == Fate::Escaped;
}

dvec3 CpuRenderer::shade(const TraceResult& r, int depth, Counters& c, double observerRatio,
                         Seen* seen) const {
  const double pt = r.state.p[0];
  switch (r.fate) {
    case Fate::Escaped: {
      // The sky's light is emitted by static observers at infinity: p.u_em = p_t.
      const double g =
          spacetime_->hasMetric() ? shared::redshiftFactor(observerRatio, 1.0, pt, pt) : 1.0;
      if (seen) seen->redshift = g;
      return shared::skyDopplerShift(
          background_->radiance(r.escapeDirection, 0.5 * camera_->pixelAngle()), g, sky_.mode,
          sky_.kelvin, sky_.rest);
    }
    case Fate::Captured: return dvec3(0.0);
    case Fate::BudgetExhausted: return kBudgetExhaustedColor;
    case Fate::NumericalFailure: return kNumericalFailureColor;
    case Fate::Hit: break;
  }
  const ObjectSpec& obj = scene_.objects.at(static_cast<std::size_t>(r.hit.object));
  const Material& mat = scene_.materials.at(static_cast<std::size_t>(obj.material));
  dvec3 n = r.hit.normal;
  if (glm::dot(n, r.direction) > 0) n = -n;  // face the incoming ray
  const dvec3 p = r.hit.point;
  // The redshift of what the ray met, once per hit: g = (p.u_obs) / (p.u_em).
  double g = 0, diskRadius = 0;
  const bool emitter = mat.type == MaterialKind::PageThorne || mat.type == MaterialKind::Blackbody;
  if (seen || emitter) {
    const double emitterDot = emitterMomentumDot(r, &diskRadius);
    g = !spacetime_->hasMetric() ? 1.0
        : emitterDot != 0        ? shared::redshiftFactor(observerRatio, 1.0, emitterDot, pt)
                                 : 0.0;
    if (seen) *seen = Seen{g, obj.type == ObjectKind::Disk ? diskRadius : 0.0};
  }
  switch (mat.type) {
    case MaterialKind::Emissive: return mat.color * mat.emission;
    case MaterialKind::PageThorne: {
      // Bolometric: I = F / pi in the matter's frame, I / nu^4 invariant, so g^4 F / pi.
      const DiskMatter& d = disks_[static_cast<std::size_t>(r.hit.object)];
      const double flux = shared::pageThorneFlux(diskRadius, d.innerRadius, d.mass, d.fluxSpin());
      const double g2 = g * g;
      return mat.color * (mat.emission * g2 * g2 * flux / kPi);
    }
    case MaterialKind::Blackbody: {
      // A Planck spectrum at T seen through g is a Planck spectrum at g T (I_nu / nu^3
      // invariant); on a disk T = T_peak (F / F_max)^(1/4).
      double kelvin = mat.temperature, reference = mat.temperature;
      if (obj.type == ObjectKind::Disk) {
        const DiskMatter& d = disks_[static_cast<std::size_t>(r.hit.object)];
        const double flux = shared::pageThorneFlux(diskRadius, d.innerRadius, d.mass, d.fluxSpin());
        reference = mat.peakTemperature;
        kelvin = d.fluxPeak > 0 ? reference * std::sqrt(std::sqrt(flux / d.fluxPeak)) : 0.0;
      }
      if (!(g * kelvin > 0)) return dvec3(0.0);
      return mat.color * mat.emission * shared::blackbodyColor(g * kelvin, reference);
    }
    case MaterialKind::Diffuse: {
      dvec3 sum(0.0);
      for (const Light& light : scene_.lights) {
        const dvec3 toLight = light.position - p;
        const double d2 = glm::dot(toLight, toLight);
        const double cosTheta = glm::dot(n, toLight) / std::sqrt(d2);
        if (cosTheta <= 0) continue;
        if (!lightVisible(p, n, light, c)) continue;
        // Lambertian: (albedo / pi) * I cos(theta) / d^2.
        sum += mat.color / kPi * light.intensity * cosTheta / d2;
      }
      return sum;
    }
    case MaterialKind::Mirror: {
      if (depth >= scene_.render.maxBounces) return dvec3(0.0);
      const dvec3 d = r.direction;
      const dvec3 refl = d - 2.0 * glm::dot(d, n) * n;
      const double eps = 1e-6 * std::max(1.0, glm::length(p)) + 1e-9;
      TraceResult next;
      GeodesicState reflected;
      try {
        reflected = rayFromPoint(*spacetime_, p + n * eps, refl);
        next = traceGeodesic(*spacetime_, reflected, traceOptions_);
      } catch (const RuntimeError&) {
        return dvec3(0.0);
      }
      ++c.rays;
      c.steps += next.steps;
      c.queries += next.segmentQueries;
      // The reflected ray starts at unit energy for the static observer at the mirror.
      return mat.color * shade(next, depth + 1, c, 1.0 / reflected.p[0]);
    }
  }
  return dvec3(0.0);
}

dvec2 CpuRenderer::samplePosition(int i, int j, int s) const {
  double jx = 0.5, jy = 0.5;
  if (scene_.render.samples > 1) {
    const std::uint64_t key =
        splitmix64(scene_.render.seed ^ splitmix64(static_cast<std::uint64_t>(j) * 65536u + i) ^
                   (static_cast<std::uint64_t>(s) << 40));
    jx = toUnit(splitmix64(key));
    jy = toUnit(splitmix64(key + 1));
  }
  return {i + jx, j + jy};
}

PixelResult CpuRenderer::renderPixel(const GeodesicState* starts, const TraceResult* primary,
                                     Counters& c) const {
  const int samples = scene_.render.samples;
  PixelResult out;
  dvec3 color(0.0);
  for (int s = 0; s < samples; ++s) {
    const TraceResult& r = primary[s];
    ++c.rays;
    c.steps += r.steps;
    c.queries += r.segmentQueries;
    // p.u_obs / p_t at the camera, u_obs the camera's 4-velocity (its tetrad's timelike
    // leg; p.u_obs = 1 by backwardRayState's normalisation, computed for any observer).
    const double observerRatio = glm::dot(starts[s].p, camera_->tetrad().u) / starts[s].p[0];
    Seen seen;
    color += shade(r, 0, c, observerRatio, s == 0 ? &seen : nullptr);
    out.steps += r.steps;
    if (s == 0) {
      out.redshift = seen.redshift;
      out.diskRadius = seen.diskRadius;
      out.fate = r.fate;
      out.id = r.fate == Fate::Hit ? r.hit.object : -1;
      out.escape = r.fate == Fate::Escaped ? r.escapeDirection : dvec3(0.0);
      out.hit = r.fate == Fate::Hit ? r.hit.point : dvec3(0.0);
      out.constraint = r.constraintMax;
    }
  }
  out.color = color / static_cast<double>(samples);
  out.alpha = 1.0;
  return out;
}

Film CpuRenderer::render(const RenderOptions& options, RenderStats* stats) {
  const int w = scene_.render.width, samples = scene_.render.samples;
  const int y0Frame = std::clamp(options.rowBegin, 0, scene_.render.height);
  const int y1Frame = options.rowEnd > 0 ? std::clamp(options.rowEnd, y0Frame, scene_.render.height)
                                         : scene_.render.height;
  const int h = y1Frame - y0Frame;  // the band's rows; film row j is frame row y0Frame + j
  Film film(w, h);
  std::optional<tbb::global_control> limit;
  if (options.threads > 0)
    limit.emplace(tbb::global_control::max_allowed_parallelism,
                  static_cast<std::size_t>(options.threads));
  constexpr int kTile = 16;
  const int tilesX = (w + kTile - 1) / kTile, tilesY = (h + kTile - 1) / kTile;
  Progress progress("rendering", static_cast<std::int64_t>(w) * h, options.quiet);
  std::atomic<std::int64_t> rays{0}, steps{0}, queries{0};
  std::atomic<bool> interrupted{false};
  const auto start = std::chrono::steady_clock::now();
  tbb::parallel_for(
      tbb::blocked_range2d<int>(0, tilesY, 1, 0, tilesX, 1),
      [&](const tbb::blocked_range2d<int>& range) {
        EmbreeScene::enableFlushToZero();
        Counters c;
        std::vector<GeodesicState> starts;
        std::vector<TraceResult> primary;
        for (int ty = range.rows().begin(); ty < range.rows().end(); ++ty)
          for (int tx = range.cols().begin(); tx < range.cols().end(); ++tx) {
            if (interruptFlag().load(std::memory_order_relaxed) ||
                (options.cancel && options.cancel->load(std::memory_order_relaxed))) {
              interrupted = true;
              return;
            }
            const int x0 = tx * kTile, y0 = ty * kTile;
            const int x1 = std::min(w, x0 + kTile), y1 = std::min(h, y0 + kTile);
            // The tile's primary rays traced together (lockstep lanes where the
            // spacetime allows: traceGeodesics), then shaded pixel by pixel.
            starts.clear();
            for (int j = y0; j < y1; ++j)
              for (int i = x0; i < x1; ++i)
                for (int s = 0; s < samples; ++s) {
                  const dvec2 at = samplePosition(i, y0Frame + j, s);
                  starts.push_back(camera_->ray(at.x, at.y));
                }
            primary.resize(starts.size());
            traceGeodesics(*spacetime_, starts.data(), static_cast<int>(starts.size()),
                           traceOptions_, primary.data());
            std::size_t k = 0;
            for (int j = y0; j < y1; ++j)
              for (int i = x0; i < x1; ++i, k += static_cast<std::size_t>(samples))
                film.set(i, j, renderPixel(&starts[k], &primary[k], c));
            progress.advance(static_cast<std::int64_t>(x1 - x0) * (y1 - y0));
          }
        rays += c.rays;
        steps += c.steps;
        queries += c.queries;
      },
      tbb::simple_partitioner());
  progress.finish();
  if (interrupted || interruptFlag()) throw RuntimeError("interrupted");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  RenderStats st;
  st.seconds = seconds;
  st.primaryRays = static_cast<std::int64_t>(w) * h * scene_.render.samples;
  st.rays = rays;
  st.steps = steps;
  st.segmentQueries = queries;
  const auto& fates = film.plane(Aov::Fate);
  for (float f : fates)
    ++st.fates[static_cast<std::size_t>(std::clamp(static_cast<int>(f), 0, kFateCount - 1))];
  film.metadata["bendray:backend"] = "cpu";
  film.metadata["bendray:model"] = toString(model_);
  film.metadata["bendray:integrator"] = toString(scene_.integrator.method);
  film.metadata["bendray:seconds"] = fmt::format("{:.6f}", seconds);
  film.metadata["bendray:steps"] = std::to_string(st.steps);
  film.metadata["bendray:segment_queries"] = std::to_string(st.segmentQueries);
  film.metadata["bendray:version"] = BENDRAY_VERSION;
  film.metadata["bendray:pixel_angle"] = fmt::format("{:.17g}", camera_->pixelAngle());
  film.metadata["bendray:fov"] = fmt::format("{:.17g}", scene_.camera.fov);
  const dvec3& cam = scene_.camera.position;
  film.metadata["bendray:camera_position"] =
      fmt::format("{:.17g},{:.17g},{:.17g}", cam.x, cam.y, cam.z);
  film.metadata["bendray:samples"] = std::to_string(scene_.render.samples);
  if (!scene_.file.empty()) film.metadata["bendray:scene"] = scene_.file.filename().string();
  if (stats) *stats = st;
  return film;
}

}  // namespace bendray
