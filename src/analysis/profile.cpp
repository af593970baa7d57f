#include "analysis/profile.h"

#include "spacetime/orbits.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace bendray {

namespace {

// Photon-orbit radius of each mass: the retrograde (outermost) circular photon orbit of
// a Kerr hole (3M at spin 0; Bardeen, Press & Teukolsky 1972), 3|M| for other models.
std::vector<double> photonOrbitRadii(const CpuRenderer& renderer) {
  std::vector<double> radii;
  for (const MassTerm& m : renderer.spacetime().masses()) {
    const double mass = std::abs(m.mass);
    const double spin = renderer.model() == ModelKind::Kerr && mass > 0 ? std::clamp(m.a / mass, 0.0, 0.999999) : 0.0;
    radii.push_back(photonOrbitRadius(mass, spin, false));
  }
  return radii;
}

SlowPixel diagnose(const CpuRenderer& renderer, const Film& film, const std::vector<double>& rph, int i, int j) {
  SlowPixel s;
  s.i = i;
  s.j = j;
  s.steps = film.at(Aov::Steps, i, j);
  s.fate = static_cast<Fate>(std::clamp(static_cast<int>(std::lround(film.at(Aov::Fate, i, j))), 0, kFateCount - 1));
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

}  // namespace

const std::array<const char*, 5>& causeNames() {
  static const std::array<const char*, 5> names = {"budget", "numerical failure", "photon sphere", "grazing",
                                                   "long path"};
  return names;
}

ProfileResult profileScene(const Scene& scene, const RenderOptions& options) {
  ProfileResult p;
  p.scene = scene;
  CpuRenderer renderer(scene);
  p.film = renderer.render(options, &p.stats);

  // The same render without objects: the integration alone.
  Scene bare = scene;
  bare.objects.clear();
  for (MassSpec& m : bare.spacetime.masses) m.object = -1;
  {
    CpuRenderer bareRenderer(bare);
    bareRenderer.render(options, &p.statsWithoutGeometry);
  }
  p.intersectionSecondsRaw = p.stats.seconds - p.statsWithoutGeometry.seconds;
  if (p.statsWithoutGeometry.steps > 0) {
    const double perStep = p.statsWithoutGeometry.seconds / static_cast<double>(p.statsWithoutGeometry.steps);
    p.intersectionSecondsScaled = p.stats.seconds - perStep * static_cast<double>(p.stats.steps);
  }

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
  }

  // The slowest 1% by steps (ties broken by position, so the list is deterministic).
  std::vector<std::size_t> order(steps.size());
  std::iota(order.begin(), order.end(), 0);
  const std::size_t count = std::max<std::size_t>(1, (steps.size() + 99) / 100);
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(count), order.end(),
                    [&](std::size_t a, std::size_t b) { return steps[a] > steps[b] || (steps[a] == steps[b] && a < b); });
  const std::vector<double> rph = photonOrbitRadii(renderer);
  const int w = p.film.width();
  for (std::size_t n = 0; n < count; ++n) {
    const int i = static_cast<int>(order[n] % w), j = static_cast<int>(order[n] / w);
    p.slowest.push_back(diagnose(renderer, p.film, rph, i, j));
    const auto& names = causeNames();
    for (std::size_t c = 0; c < names.size(); ++c)
      if (p.slowest.back().cause == names[c]) ++p.causeCounts[c];
  }
  return p;
}

nlohmann::json toJson(const ProfileResult& p) {
  auto stats = [](const RenderStats& s) {
    return nlohmann::json{{"seconds", s.seconds}, {"rays", s.rays}, {"primary_rays", s.primaryRays},
                          {"steps", s.steps}, {"segment_queries", s.segmentQueries}};
  };
  nlohmann::json fates;
  for (int f = 0; f < kFateCount; ++f) fates[toString(static_cast<Fate>(f))] = p.stats.fates[f];
  nlohmann::json hist{{"edges", p.histogram.edges}};
  for (int f = 0; f < kFateCount; ++f) hist["counts"][toString(static_cast<Fate>(f))] = p.histogram.counts[f];
  nlohmann::json slow = nlohmann::json::array();
  for (const SlowPixel& s : p.slowest) {
    slow.push_back({{"pixel", {s.i, s.j}},
                    {"steps", s.steps},
                    {"fate", toString(s.fate)},
                    {"id", s.id},
                    {"cause", s.cause},
                    {"min_r_over_photon_orbit",
                     std::isfinite(s.minRadiusOverPhotonOrbit) ? nlohmann::json(s.minRadiusOverPhotonOrbit) : nullptr},
                    {"nearest_mass", s.nearestMass},
                    {"hit_cosine", s.hitCosine},
                    {"reason", s.reason}});
  }
  nlohmann::json causes;
  for (std::size_t c = 0; c < causeNames().size(); ++c) causes[causeNames()[c]] = p.causeCounts[c];
  const double integration = p.stats.seconds - p.intersectionSecondsScaled;
  return {
      {"scene", p.scene.file.string()},
      {"width", p.film.width()},
      {"height", p.film.height()},
      {"model", p.film.metadata.count("bendray:model") ? p.film.metadata.at("bendray:model") : ""},
      {"integrator", toString(p.scene.integrator.method)},
      {"render", stats(p.stats)},
      {"render_without_objects", stats(p.statsWithoutGeometry)},
      {"time_split",
       {{"method", "second render with every object removed; integration = its seconds per step times the "
                   "full render's steps; intersection = the rest (includes shading and shadow-ray queries)"},
        {"integration_seconds", integration},
        {"intersection_seconds", p.intersectionSecondsScaled},
        {"intersection_seconds_raw_difference", p.intersectionSecondsRaw}}},
      {"fates", fates},
      {"steps_per_pixel",
       {{"mean", p.steps.mean}, {"p50", p.steps.p50}, {"p95", p.steps.p95}, {"p99", p.steps.p99}, {"max", p.steps.max}}},
      {"steps_histogram", hist},
      {"slowest_percent", {{"photon_sphere_factor", kPhotonSphereFactor}, {"grazing_cosine", kGrazingCosine},
                           {"causes", causes}, {"pixels", slow}}},
  };
}

Rgb8Image stepsPanel(const Film& film, const std::string& title) {
  const std::vector<float>& plane = film.plane(Aov::Steps);
  std::vector<double> v(plane.begin(), plane.end());
  const double top = v.empty() ? 1.0 : *std::max_element(v.begin(), v.end());
  return scalarPanel(v, film.width(), film.height(), 0.0, std::max(top, 1.0), false, title, "STEPS PER PIXEL");
}

}  // namespace bendray
