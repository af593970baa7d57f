#include "analysis/profile.h"

#include "core/error.h"
#include "core/progress.h"
#include "cpu/embree_scene.h"
#include "render/influence.h"
#include "scene/mesh.h"
#include "spacetime/orbits.h"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

namespace bendray {

namespace {

using Clock = std::chrono::steady_clock;

// Photon-orbit radius of each mass: the retrograde (outermost) circular photon orbit of
// a Kerr hole (3M at spin 0; Bardeen, Press & Teukolsky 1972), 3|M| for other models.
std::vector<double> photonOrbitRadii(const CpuRenderer& renderer) {
  std::vector<double> radii;
  for (const MassTerm& m : renderer.spacetime().masses()) {
    const double mass = std::abs(m.mass);
    const double spin = renderer.model() == ModelKind::Kerr && mass > 0
                            ? std::clamp(m.a / mass, 0.0, 0.999999)
                            : 0.0;
    radii.push_back(photonOrbitRadius(mass, spin, false));
  }
  return radii;
}

// The pixel's AOVs from `film` (either backend), its geometry from a CPU re-trace.
SlowPixel diagnose(const CpuRenderer& renderer, const Film& film, const std::vector<double>& rph,
                   int i, int j) {
  SlowPixel s;
  s.i = i;
  s.j = j;
  s.steps = film.at(Aov::Steps, i, j);
  s.fate = static_cast<Fate>(
      std::clamp(static_cast<int>(std::lround(film.at(Aov::Fate, i, j))), 0, kFateCount - 1));
  s.id = static_cast<int>(std::lround(film.at(Aov::Id, i, j)));
  // The renderer's first sample is the pixel centre (samples = 1) or a jittered point;
  // the centre is re-traced either way.
  const TraceResult r = renderer.tracePixel(i + 0.5, j + 0.5, true);
  s.reason = r.reason;
  s.minRadiusOverPhotonOrbit = kInfinity;
  const Spacetime& st = renderer.spacetime();
  for (std::size_t k = 0; k < rph.size(); ++k) {
    if (!(rph[k] > 0)) continue;
    for (const GeodesicState& g : r.path) {
      const double ratio = st.massRadius(static_cast<int>(k), dvec3(g.x.y, g.x.z, g.x.w)) / rph[k];
      if (ratio < s.minRadiusOverPhotonOrbit) {
        s.minRadiusOverPhotonOrbit = ratio;
        s.nearestMass = static_cast<int>(k);
      }
    }
  }
  if (r.hasHit) s.hitCosine = std::abs(glm::dot(glm::normalize(r.direction), r.hit.normal));
  if (s.fate == Fate::BudgetExhausted) s.cause = "budget";
  else if (s.fate == Fate::NumericalFailure) s.cause = "numerical failure";
  else if (s.minRadiusOverPhotonOrbit <= kPhotonSphereFactor) s.cause = "photon sphere";
  else if (s.fate == Fate::Hit && r.hasHit && s.hitCosine < kGrazingCosine) s.cause = "grazing";
  else s.cause = "long path";
  return s;
}

// The cost of one steady_clock read: the fastest of a few batches.
double clockReadSeconds() {
  constexpr int kReads = 20000;
  double best = kInfinity;
  for (int batch = 0; batch < 5; ++batch) {
    const auto t0 = Clock::now();
    Clock::rep sink = 0;
    for (int k = 0; k < kReads; ++k) sink += Clock::now().time_since_epoch().count() & 1;
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    if (sink < 0) return 0;  // never: keeps the loop
    best = std::min(best, s / kReads);
  }
  return best;
}

// Every pixel's primary ray through its centre (the renderer's ray when samples = 1),
// with region counters and intersector timers on.
void primaryPass(const CpuRenderer& renderer, const RenderOptions& options, ProfileResult& p) {
  const int w = p.film.width(), h = p.film.height();
  std::vector<dvec4> regions;
  for (std::size_t k = 0; k < p.regions.radii.size(); ++k)
    regions.emplace_back(p.regions.centers[k], p.regions.radii[k]);
  TraceOptions opt = renderer.traceOptions();
  opt.regions = &regions;
  opt.timeQueries = true;
  struct Row {
    std::int64_t inside = 0, steps = 0, queries = 0, bounds = 0, timedBounds = 0, rays = 0;
    double tracer = 0, querySeconds = 0, boundsSeconds = 0;
    Row& operator+=(const Row& o) {
      inside += o.inside, steps += o.steps, queries += o.queries, bounds += o.bounds;
      timedBounds += o.timedBounds, rays += o.rays;
      tracer += o.tracer, querySeconds += o.querySeconds, boundsSeconds += o.boundsSeconds;
      return *this;
    }
  };
  std::vector<Row> rows(static_cast<std::size_t>(h));
  p.regions.outsidePerPixel.assign(static_cast<std::size_t>(w) * h, 0.0f);
  std::optional<tbb::global_control> limit;
  if (options.threads > 0)
    limit.emplace(tbb::global_control::max_allowed_parallelism,
                  static_cast<std::size_t>(options.threads));
  std::atomic<bool> interrupted{false};
  const auto start = Clock::now();
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 1), [&](const tbb::blocked_range<int>& range) {
    EmbreeScene::enableFlushToZero();
    for (int j = range.begin(); j < range.end(); ++j) {
      if (interruptFlag().load(std::memory_order_relaxed)) {
        interrupted = true;
        return;
      }
      Row& row = rows[static_cast<std::size_t>(j)];
      for (int i = 0; i < w; ++i) {
        const GeodesicState ray = renderer.camera().ray(i + 0.5, j + 0.5);
        const auto t0 = Clock::now();
        const TraceResult r = traceGeodesic(renderer.spacetime(), ray, opt);
        row += Row{r.stepsInRegions,
                   r.steps,
                   r.timedQueries,
                   r.boundsTests,
                   r.timedBoundsTests,
                   1,
                   std::chrono::duration<double>(Clock::now() - t0).count(),
                   r.querySeconds,
                   r.boundsSeconds};
        p.regions.outsidePerPixel[static_cast<std::size_t>(j) * w + i] =
            static_cast<float>(r.steps - r.stepsInRegions);
      }
    }
  });
  if (interrupted || interruptFlag()) throw RuntimeError("interrupted");
  CpuTimeSplit& t = p.cpuTime;
  t.passWallSeconds = std::chrono::duration<double>(Clock::now() - start).count();
  Row sum;
  for (const Row& r : rows) sum += r;
  p.regions.measured = true;
  p.regions.inside = sum.inside;
  p.regions.total = sum.steps;
  p.regions.outside = sum.steps - sum.inside;
  // Timer overhead, calibrated on an empty call: the part of a timed call inside its own
  // interval comes off the call's time, the whole of it off the ray's, and the ray's own
  // timer adds about one clock read. Sampled bounds tests are scaled up to all of them.
  const QueryTimerCost cost = calibrateQueryTimer();
  t.timerPerCallSeconds = cost.perCall;
  t.timerInsideSeconds = cost.insideInterval;
  t.clockReadSeconds = clockReadSeconds();
  t.timedQueries = sum.queries;
  t.boundsTests = sum.bounds;
  t.timedBoundsTests = sum.timedBounds;
  t.queryThreadSeconds =
      std::max(0.0, sum.querySeconds - static_cast<double>(sum.queries) * cost.insideInterval);
  t.boundsThreadSeconds =
      sum.timedBounds > 0
          ? std::max(0.0, sum.boundsSeconds -
                              static_cast<double>(sum.timedBounds) * cost.insideInterval) *
                static_cast<double>(sum.bounds) / static_cast<double>(sum.timedBounds)
          : 0.0;
  t.intersectionThreadSeconds = t.queryThreadSeconds + t.boundsThreadSeconds;
  const double tracerOverhead = static_cast<double>(sum.queries + sum.timedBounds) * cost.perCall +
                                static_cast<double>(sum.rays) * t.clockReadSeconds;
  t.overheadThreadSeconds = tracerOverhead;
  t.tracerThreadSeconds = std::max(t.intersectionThreadSeconds, sum.tracer - tracerOverhead);
  // The pass's wall time without the overhead, shared out as the thread time is.
  const double wall = sum.tracer > 0 ? t.passWallSeconds * t.tracerThreadSeconds / sum.tracer : 0.0;
  const double fraction =
      t.tracerThreadSeconds > 0 ? t.intersectionThreadSeconds / t.tracerThreadSeconds : 0.0;
  t.intersectionSeconds = wall * fraction;
  t.integrationSeconds = wall - t.intersectionSeconds;
  t.otherSeconds = p.stats.seconds - wall;
}

bool hasSecondaryRays(const Scene& scene) {
  if (!scene.lights.empty()) return true;
  for (const Material& m : scene.materials)
    if (m.type == MaterialKind::Mirror) return true;
  return false;
}

void histogramAndSlowest(ProfileResult& p, const CpuRenderer& renderer) {
  const std::vector<float>& steps = p.film.plane(Aov::Steps);
  p.steps = distributionOf(std::vector<double>(steps.begin(), steps.end()));

  constexpr int kBins = 50;
  const double top = std::max(1.0, p.steps.max);
  p.histogram.edges.resize(kBins + 1);
  for (int b = 0; b <= kBins; ++b) p.histogram.edges[b] = top * b / kBins;
  for (auto& c : p.histogram.counts) c.assign(kBins, 0);
  const std::vector<float>& fates = p.film.plane(Aov::Fate);
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const int bin = std::min(kBins - 1, static_cast<int>(steps[k] / top * kBins));
    const int fate = std::clamp(static_cast<int>(std::lround(fates[k])), 0, kFateCount - 1);
    ++p.histogram.counts[fate][bin];
    ++p.fates[static_cast<std::size_t>(fate)];
  }

  // The slowest 1% by steps (ties broken by position, so the list is deterministic).
  std::vector<std::size_t> order(steps.size());
  std::iota(order.begin(), order.end(), 0);
  const std::size_t count = std::max<std::size_t>(1, (steps.size() + 99) / 100);
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(count), order.end(),
                    [&](std::size_t a, std::size_t b) {
                      return steps[a] > steps[b] || (steps[a] == steps[b] && a < b);
                    });
  const std::vector<double> rph = photonOrbitRadii(renderer);
  const int w = p.film.width();
  for (std::size_t n = 0; n < count; ++n) {
    const int i = static_cast<int>(order[n] % w), j = static_cast<int>(order[n] / w);
    p.slowest.push_back(diagnose(renderer, p.film, rph, i, j));
    const auto& names = causeNames();
    for (std::size_t c = 0; c < names.size(); ++c)
      if (p.slowest.back().cause == names[c]) ++p.causeCounts[c];
  }
}

void profileVulkan(ProfileResult& p, const ProfileOptions& options) {
  VulkanRenderer renderer(p.scene, options.vulkan);
  p.film = renderer.render(&p.vulkanStats);
  p.vulkanMode = p.scene.vulkan.mode == VulkanMode::Uniform ? "uniform" : "adaptive";
  p.vulkanPrecision = p.scene.vulkan.precision == VulkanPrecision::Fp64 ? "fp64" : "fp32";
  p.gpuTime.gpuMs = p.vulkanStats.gpuMs;

  RegionSteps& r = p.regions;
  r.radii = renderer.influenceRadii();
  for (const MassTerm& m : renderer.spacetime().masses()) r.centers.push_back(m.center);
  r.total = p.vulkanStats.steps;
  // Primary-ray queries: a render without lights and with mirrors made diffuse traces
  // the same primary rays and nothing else.
  std::int64_t primaryQueries = p.vulkanStats.queries;
  p.gpuTime.primaryGpuMs = p.vulkanStats.gpuMs;
  if (hasSecondaryRays(p.scene)) {
    Scene bare = p.scene;
    bare.lights.clear();
    for (Material& m : bare.materials)
      if (m.type == MaterialKind::Mirror) m.type = MaterialKind::Diffuse;
    VulkanRenderer primaryOnly(bare, options.vulkan);
    VulkanStats s;
    primaryOnly.render(&s);
    primaryQueries = s.queries;
    p.gpuTime.primaryGpuMs = s.gpuMs;
    p.gpuTime.primaryRendered = true;
  }
  // The timed kernel, in a renderer of its own so the frame above is timed untimed.
  VulkanOptions timed = options.vulkan;
  timed.clock = true;
  VulkanRenderer clocked(p.scene, timed);
  VulkanStats c;
  clocked.render(&c);
  GpuTimeSplit& g = p.gpuTime;
  g.clocked = c.clocked;
  if (c.clocked) {
    g.clockedGpuMs = c.gpuMs;
    g.cyclesTotal = c.cyclesTotal;
    g.cyclesQueries = c.cyclesQueries;
    g.cyclesSteps = c.cyclesSteps;
    g.pixelCycles = std::move(c.pixelCycles);
  } else {
    g.clockNote = "the device " + c.device + " has no VK_KHR_shader_clock subgroup clock";
  }
  r.primaryQueries = primaryQueries;
  r.secondaryQueries = p.vulkanStats.queries - primaryQueries;
  // The kernel queries each march step's chord once (render.comp traceRay) and each
  // straight stretch once: the rest of the primary queries are straight.
  r.straightQueries = primaryQueries - p.vulkanStats.steps;
  // The kernel counts, per pixel, the primary steps that start inside a region.
  r.measured = true;
  r.inside = p.vulkanStats.stepsInside;
  r.outside = r.total - r.inside;
  r.outsidePerPixel = p.vulkanStats.pixelStepsOutside;
  if (p.vulkanMode == "adaptive")
    r.note =
        "adaptive mode marches only inside the regions (a march ends once a step lands outside every "
        "region): all steps are inside by construction, and the kernel's count says so";
  else
    r.note =
        "uniform mode marches everywhere inside the bounding sphere of the regions and the finite geometry; "
        "the kernel counts the steps that start inside a region";
}

}  // namespace

const std::array<const char*, 5>& causeNames() {
  static const std::array<const char*, 5> names = {"budget", "numerical failure", "photon sphere",
                                                   "grazing", "long path"};
  return names;
}

ProfileResult profileScene(const Scene& scene, const ProfileOptions& options) {
  ProfileResult p;
  p.backend = options.backend;
  p.scene = scene;
  if (options.backend == "vulkan") {
    profileVulkan(p, options);
    // The causes of the slowest pixels from the GPU's AOVs and a CPU re-trace.
    const CpuRenderer cpu(scene);
    histogramAndSlowest(p, cpu);
    return p;
  }
  if (options.backend != "cpu")
    throw RuntimeError("profile: unknown backend '" + options.backend + "'");
  CpuRenderer renderer(scene);
  p.film = renderer.render(options.render, &p.stats);
  p.regions.radii =
      sceneInfluenceRadii(renderer.scene(), renderer.spacetime(), renderer.camera().pixelAngle());
  for (const MassTerm& m : renderer.spacetime().masses()) p.regions.centers.push_back(m.center);
  primaryPass(renderer, options.render, p);
  p.regions.note =
      "the CPU integrates everywhere until a ray escapes (tracer.cpp hasEscaped); counted on a second "
      "pass over the primary rays through the pixel centres";
  histogramAndSlowest(p, renderer);
  return p;
}

nlohmann::json toJson(const ProfileResult& p) {
  nlohmann::json fates;
  for (int f = 0; f < kFateCount; ++f)
    fates[toString(static_cast<Fate>(f))] = p.fates[static_cast<std::size_t>(f)];
  nlohmann::json hist{{"edges", p.histogram.edges}};
  for (int f = 0; f < kFateCount; ++f)
    hist["counts"][toString(static_cast<Fate>(f))] = p.histogram.counts[f];
  nlohmann::json slow = nlohmann::json::array();
  for (const SlowPixel& s : p.slowest) {
    slow.push_back({{"pixel", {s.i, s.j}},
                    {"steps", s.steps},
                    {"fate", toString(s.fate)},
                    {"id", s.id},
                    {"cause", s.cause},
                    {"min_r_over_photon_orbit", std::isfinite(s.minRadiusOverPhotonOrbit)
                                                    ? nlohmann::json(s.minRadiusOverPhotonOrbit)
                                                    : nullptr},
                    {"nearest_mass", s.nearestMass},
                    {"hit_cosine", s.hitCosine},
                    {"reason", s.reason}});
  }
  nlohmann::json causes;
  for (std::size_t c = 0; c < causeNames().size(); ++c) causes[causeNames()[c]] = p.causeCounts[c];

  const RegionSteps& r = p.regions;
  nlohmann::json centers = nlohmann::json::array();
  for (const dvec3& c : r.centers) centers.push_back({c.x, c.y, c.z});
  nlohmann::json regions = {{"radii", r.radii},
                            {"centers", centers},
                            {"measured", r.measured},
                            {"steps_total", r.total},
                            {"steps_inside", r.measured ? nlohmann::json(r.inside) : nullptr},
                            {"steps_outside", r.measured ? nlohmann::json(r.outside) : nullptr},
                            {"note", r.note}};
  const bool vulkan = p.backend == "vulkan";
  nlohmann::json render, split;
  if (vulkan) {
    const VulkanStats& s = p.vulkanStats;
    render = {{"seconds", s.seconds},
              {"gpu_ms", s.gpuMs},
              {"dispatches", s.tiles},
              {"device", s.device},
              {"steps", s.steps},
              {"scene_queries", s.queries},
              {"mode", p.vulkanMode},
              {"precision", p.vulkanPrecision},
              {"dopri5_tolerance", s.tolerance},
              {"loop_cap_pixels", s.loopCapPixels},
              {"invalid_fate_pixels", s.invalidFatePixels}};
    regions["primary_queries"] = r.primaryQueries;
    regions["straight_queries"] = r.straightQueries;
    regions["march_queries"] = r.primaryQueries - r.straightQueries;
    regions["secondary_queries"] = r.secondaryQueries;
    const GpuTimeSplit& g = p.gpuTime;
    const auto ifClocked = [&](double v) {
      return g.clocked ? nlohmann::json(v) : nlohmann::json(nullptr);
    };
    split = {
        {"method",
         "GPU timestamps (the sum over dispatches); primary rays alone: a second render without "
         "lights and with mirrors made diffuse (when the scene has either). Integration against "
         "intersection: a third render with the timed kernel (VK_KHR_shader_clock), each "
         "invocation's subgroup clock cycles inside integration steps and inside scene queries, "
         "summed over pixels; the fractions apportion gpu_ms (all rays: primary, shadow, mirror)"},
        {"gpu_ms", g.gpuMs},
        {"primary_gpu_ms", g.primaryGpuMs},
        {"shading_and_secondary_gpu_ms", g.gpuMs - g.primaryGpuMs},
        {"primary_rendered_separately", g.primaryRendered},
        {"clocked", g.clocked},
        {"clock_note", g.clockNote},
        {"clocked_gpu_ms", ifClocked(g.clockedGpuMs)},
        {"integration_fraction", ifClocked(g.integrationFraction())},
        {"intersection_fraction", ifClocked(g.intersectionFraction())},
        {"other_fraction", ifClocked(g.otherFraction())},
        {"integration_ms", ifClocked(g.gpuMs * g.integrationFraction())},
        {"intersection_ms", ifClocked(g.gpuMs * g.intersectionFraction())},
        {"step_lane_occupancy", p.vulkanStats.laneOccupancy},
        {"subgroup_size", p.vulkanStats.subgroupSize},
        {"cycles",
         {{"total", ifClocked(g.cyclesTotal)},
          {"queries", ifClocked(g.cyclesQueries)},
          {"steps", ifClocked(g.cyclesSteps)}}},
        {"integration_seconds", ifClocked(g.gpuMs * 1e-3 * g.integrationFraction())},
        {"intersection_seconds", ifClocked(g.gpuMs * 1e-3 * g.intersectionFraction())}};
  } else {
    const RenderStats& s = p.stats;
    render = {{"seconds", s.seconds},
              {"rays", s.rays},
              {"primary_rays", s.primaryRays},
              {"steps", s.steps},
              {"segment_queries", s.segmentQueries}};
    const CpuTimeSplit& t = p.cpuTime;
    split = {
        {"method",
         "measured: a second pass traces every pixel's primary ray with the tracer's intersector "
         "timers on (TraceOptions::timeQueries: every query, one bounds test in 8, scaled), timer "
         "overhead (calibrated) removed; integration = the rest of the tracer's time; other = the "
         "render's seconds minus both (shading, shadow and mirror rays)"},
        {"integration_seconds", t.integrationSeconds},
        {"intersection_seconds", t.intersectionSeconds},
        {"other_seconds", t.otherSeconds},
        {"intersection_fraction",
         t.tracerThreadSeconds > 0 ? t.intersectionThreadSeconds / t.tracerThreadSeconds : 0.0},
        {"primary_pass",
         {{"wall_seconds", t.passWallSeconds},
          {"tracer_thread_seconds", t.tracerThreadSeconds},
          {"intersection_thread_seconds", t.intersectionThreadSeconds},
          {"query_thread_seconds", t.queryThreadSeconds},
          {"bounds_test_thread_seconds", t.boundsThreadSeconds},
          {"integration_thread_seconds", t.tracerThreadSeconds - t.intersectionThreadSeconds},
          {"timed_queries", t.timedQueries},
          {"bounds_tests", t.boundsTests},
          {"timed_bounds_tests", t.timedBoundsTests},
          {"timer_seconds_per_call", t.timerPerCallSeconds},
          {"timer_seconds_inside_interval", t.timerInsideSeconds},
          {"clock_read_seconds", t.clockReadSeconds},
          {"timer_overhead_removed_thread_seconds", t.overheadThreadSeconds}}}};
  }
  return {
      {"backend", p.backend},
      {"scene", p.scene.file.string()},
      {"width", p.film.width()},
      {"height", p.film.height()},
      {"model", p.film.metadata.count("bendray:model") ? p.film.metadata.at("bendray:model") : ""},
      {"integrator", toString(p.scene.integrator.method)},
      {"render", render},
      {"time_split", split},
      {"fates", fates},
      {"steps_per_pixel",
       {{"mean", p.steps.mean},
        {"p50", p.steps.p50},
        {"p95", p.steps.p95},
        {"p99", p.steps.p99},
        {"max", p.steps.max}}},
      {"influence_regions", regions},
      {"steps_histogram", hist},
      {"slowest_percent",
       {{"photon_sphere_factor", kPhotonSphereFactor},
        {"grazing_cosine", kGrazingCosine},
        {"causes", causes},
        {"pixels", slow}}},
  };
}

Rgb8Image stepsPanel(const std::vector<float>& plane, int width, int height,
                     const std::string& title, const std::string& unit) {
  std::vector<double> v(plane.begin(), plane.end());
  const double top = v.empty() ? 1.0 : *std::max_element(v.begin(), v.end());
  return scalarPanel(v, width, height, 0.0, std::max(top, 1.0), false, title, unit);
}

Rgb8Image stepsPanel(const Film& film, const std::string& title) {
  return stepsPanel(film.plane(Aov::Steps), film.width(), film.height(), title);
}

}  // namespace bendray
