#include "analysis/sweep.h"

#include "analysis/pieces.h"
#include "analysis/profile.h"
#include "analysis/python_tools.h"
#include "analysis/report.h"
#include "analysis/text_files.h"
#include "core/atomic_file.h"
#include "core/build_id.h"
#include "core/error.h"
#include "core/progress.h"
#include "cpu/cpu_renderer.h"
#include "image/image_io.h"
#include "loader/scene_loader.h"
#include "vulkan/context.h"
#include "vulkan/vulkan_renderer.h"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <set>

namespace bendray {

namespace {

namespace fs = std::filesystem;

int lineOf(const toml::node& node) { return static_cast<int>(node.source().begin.line); }

struct Leaf {
  std::string key;
  const toml::node* node = nullptr;
};

// Nested tables flattened to dotted keys: `integrator.method = [...]` in TOML is the
// table integrator with the key method.
void flatten(const toml::table& table, const std::string& prefix, std::vector<Leaf>& out) {
  for (const auto& [k, v] : table) {
    const std::string name =
        prefix.empty() ? std::string(k.str()) : fmt::format("{}.{}", prefix, k.str());
    if (const toml::table* sub = v.as_table()) flatten(*sub, name, out);
    else out.push_back({name, &v});
  }
}

// A scalar TOML node as a --set literal and as a display string.
SweepSetting settingOf(const fs::path& file, const std::string& key, const toml::node& node) {
  SweepSetting s;
  s.key = key;
  if (const auto* str = node.as_string()) {
    std::string quoted = "\"";
    for (char c : str->get()) {
      if (c == '"' || c == '\\') quoted += '\\';
      quoted += c;
    }
    s.value = quoted;
    s.value += '"';
    s.display = str->get();
  } else if (const auto* i = node.as_integer()) {
    s.value = s.display = std::to_string(i->get());
  } else if (const auto* f = node.as_floating_point()) {
    s.value = fmt::format("{:.17g}", f->get());
    if (s.value.find_first_of(".eEn") == std::string::npos) s.value += ".0";
    s.display = fmt::format("{}", f->get());
  } else if (const auto* b = node.as_boolean()) {
    s.value = s.display = b->get() ? "true" : "false";
  } else {
    throw InputError(file.string(), lineOf(node), key, "expected a string, number or boolean");
  }
  return s;
}

bool isResolutionKey(const std::string& key) {
  return key == "render.width" || key == "render.height" || key == "render.samples";
}

std::vector<std::string> overridesOf(const SweepSpec& spec, const SweepConfig& c) {
  std::vector<std::string> out = spec.sceneOverrides;
  for (const SweepSetting& s : c.settings)
    if (s.key != "backend") out.push_back(fmt::format("{}={}", s.key, s.value));
  return out;
}

// The reference of a configuration: its resolution keys, then [reference].
std::vector<std::string> referenceOverridesOf(const SweepSpec& spec, const SweepConfig& c) {
  std::vector<std::string> out = spec.sceneOverrides;
  for (const SweepSetting& s : c.settings)
    if (isResolutionKey(s.key)) out.push_back(fmt::format("{}={}", s.key, s.value));
  for (const SweepSetting& s : spec.reference) out.push_back(fmt::format("{}={}", s.key, s.value));
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q(1, '"');
  for (char c : s) {
    q += c;
    if (c == '"') q += c;
  }
  q += '"';
  return q;
}

std::string number(double v) {
  if (std::isnan(v)) return "";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{:.8g}", v);
}

std::string csvOf(const SweepSpec& spec, const std::vector<SweepRow>& rows) {
  std::vector<std::string> header = {"config"};
  header.insert(header.end(), spec.keys.begin(), spec.keys.end());
  for (const char* c : {"method",
                        "time_median_s",
                        "time_min_s",
                        "gpu_ms_median",
                        "gpu_ms_min",
                        "device",
                        "runs",
                        "steps",
                        "segment_queries",
                        "steps_per_pixel",
                        "steps_max",
                        "pixel_angle",
                        "fate_disagreement",
                        "id_disagreement",
                        "rmse",
                        "psnr_db",
                        "ssim",
                        "delta_e_mean",
                        "delta_e_p99",
                        "delta_e_max",
                        "escape_pixels",
                        "escape_px_mean",
                        "escape_px_p50",
                        "escape_px_p99",
                        "escape_px_max",
                        "hit_pixels",
                        "hit_px_mean",
                        "hit_px_p50",
                        "hit_px_p99",
                        "hit_px_max",
                        "constraint_max",
                        "constraint_p99",
                        "constraint_above_1e-6",
                        "reference_png",
                        "test_png",
                        "diff_png",
                        "steps_png",
                        "note"})
    header.emplace_back(c);
  std::string out;
  for (std::size_t k = 0; k < header.size(); ++k)
    out += fmt::format("{}{}", k ? "," : "", csvField(header[k]));
  out += "\n";
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const SweepRow& row = rows[r];
    std::vector<std::string> f = {std::to_string(r)};
    for (const std::string& key : spec.keys)
      f.push_back(key == "backend" ? row.config.backend : row.config.get(key));
    const CompareResult& m = row.metrics;
    f.push_back(row.method);
    if (row.rendered) {
      for (double v : {row.timeMedian, row.timeMin, row.gpuMsMedian, row.gpuMsMin})
        f.push_back(number(v));
      f.push_back(row.device);
      f.push_back(std::to_string(spec.runs));
      f.push_back(std::to_string(row.steps));
      f.push_back(std::to_string(row.segmentQueries));
      f.push_back(number(m.testStepsMean));
      f.push_back(number(row.stepsMax));
      f.push_back(number(row.pixelAngle));
      for (double v : {m.fateDisagreement, m.idDisagreement, m.rmse, m.psnr, m.ssim, m.deltaE.mean,
                       m.deltaE.p99, m.deltaE.max})
        f.push_back(number(v));
      f.push_back(std::to_string(m.escapeErrorPixels.count));
      const Distribution& e = m.escapeErrorPixels;
      for (double v : {e.mean, e.p50, e.p99, e.max}) f.push_back(number(v));
      // Hit points (compare.h): empty where not measured (no hit channels or camera).
      const Distribution& hp = m.hitErrorPixels;
      f.push_back(m.hitMeasured ? std::to_string(hp.count) : "");
      for (double v : {hp.mean, hp.p50, hp.p99, hp.max})
        f.push_back(m.hitMeasured && hp.count ? number(v) : "");
      for (double v : {m.testConstraint.max, m.testConstraint.p99}) f.push_back(number(v));
      f.push_back(std::to_string(m.testConstraint.aboveThreshold));
    } else {
      f.resize(f.size() + 32);
    }
    for (const std::string* s :
         {&row.referencePng, &row.testPng, &row.diffPng, &row.stepsPng, &row.note})
      f.push_back(*s);
    for (std::size_t k = 0; k < f.size(); ++k)
      out += fmt::format("{}{}", k ? "," : "", csvField(f[k]));
    out += "\n";
  }
  return out;
}

// Numbers in a piece file: JSON has no NaN or infinity (PSNR of identical images).
nlohmann::json jsonNumber(double v) {
  if (std::isnan(v)) return nullptr;
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}
double numberOf(const nlohmann::json& j) {
  if (j.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (j.is_string()) return j.get<std::string>() == "inf" ? kInfinity : -kInfinity;
  return j.get<double>();
}
nlohmann::json distributionJson(const Distribution& d) {
  return {{"count", d.count},         {"mean", jsonNumber(d.mean)}, {"p50", jsonNumber(d.p50)},
          {"p95", jsonNumber(d.p95)}, {"p99", jsonNumber(d.p99)},   {"max", jsonNumber(d.max)}};
}
Distribution distributionFrom(const nlohmann::json& j) {
  Distribution d;
  d.count = j.at("count").get<std::int64_t>();
  d.mean = numberOf(j.at("mean"));
  d.p50 = numberOf(j.at("p50"));
  d.p95 = numberOf(j.at("p95"));
  d.p99 = numberOf(j.at("p99"));
  d.max = numberOf(j.at("max"));
  return d;
}

// What the table, the order fits and the charts read of a row, and back.
nlohmann::json rowJson(const SweepRow& r) {
  const CompareResult& m = r.metrics;
  return {{"rendered", r.rendered},
          {"note", r.note},
          {"method", r.method},
          {"time_median", jsonNumber(r.timeMedian)},
          {"time_min", jsonNumber(r.timeMin)},
          {"gpu_ms_median", jsonNumber(r.gpuMsMedian)},
          {"gpu_ms_min", jsonNumber(r.gpuMsMin)},
          {"device", r.device},
          {"steps", r.steps},
          {"segment_queries", r.segmentQueries},
          {"loop_cap_pixels", r.loopCapPixels},
          {"steps_max", jsonNumber(r.stepsMax)},
          {"pixel_angle", jsonNumber(r.pixelAngle)},
          {"images", {r.testPng, r.diffPng, r.stepsPng, r.referencePng}},
          {"metrics",
           {{"test_steps_mean", jsonNumber(m.testStepsMean)},
            {"fate_mismatches", m.fateMismatches},
            {"fate_disagreement", jsonNumber(m.fateDisagreement)},
            {"id_disagreement", jsonNumber(m.idDisagreement)},
            {"rmse", jsonNumber(m.rmse)},
            {"psnr", jsonNumber(m.psnr)},
            {"ssim", jsonNumber(m.ssim)},
            {"delta_e", distributionJson(m.deltaE)},
            {"escape_px", distributionJson(m.escapeErrorPixels)},
            {"hit_measured", m.hitMeasured},
            {"hit_px", distributionJson(m.hitErrorPixels)},
            {"constraint_max", jsonNumber(m.testConstraint.max)},
            {"constraint_p99", jsonNumber(m.testConstraint.p99)},
            {"constraint_above", m.testConstraint.aboveThreshold}}}};
}
SweepRow rowFrom(const nlohmann::json& j, const SweepConfig& config) {
  SweepRow r;
  r.config = config;
  r.rendered = j.at("rendered").get<bool>();
  r.note = j.at("note").get<std::string>();
  r.method = j.at("method").get<std::string>();
  r.timeMedian = numberOf(j.at("time_median"));
  r.timeMin = numberOf(j.at("time_min"));
  r.gpuMsMedian = numberOf(j.at("gpu_ms_median"));
  r.gpuMsMin = numberOf(j.at("gpu_ms_min"));
  r.device = j.at("device").get<std::string>();
  r.steps = j.at("steps").get<std::int64_t>();
  r.segmentQueries = j.at("segment_queries").get<std::int64_t>();
  r.loopCapPixels = j.at("loop_cap_pixels").get<std::int64_t>();
  r.stepsMax = numberOf(j.at("steps_max"));
  r.pixelAngle = numberOf(j.at("pixel_angle"));
  const auto& images = j.at("images");
  r.testPng = images.at(0).get<std::string>();
  r.diffPng = images.at(1).get<std::string>();
  r.stepsPng = images.at(2).get<std::string>();
  r.referencePng = images.at(3).get<std::string>();
  const auto& m = j.at("metrics");
  CompareResult& c = r.metrics;
  c.testStepsMean = numberOf(m.at("test_steps_mean"));
  c.fateMismatches = m.at("fate_mismatches").get<std::int64_t>();
  c.fateDisagreement = numberOf(m.at("fate_disagreement"));
  c.idDisagreement = numberOf(m.at("id_disagreement"));
  c.rmse = numberOf(m.at("rmse"));
  c.psnr = numberOf(m.at("psnr"));
  c.ssim = numberOf(m.at("ssim"));
  c.deltaE = distributionFrom(m.at("delta_e"));
  c.escapeErrorPixels = distributionFrom(m.at("escape_px"));
  c.hitMeasured = m.at("hit_measured").get<bool>();
  c.hitErrorPixels = distributionFrom(m.at("hit_px"));
  c.testConstraint.max = numberOf(m.at("constraint_max"));
  c.testConstraint.p99 = numberOf(m.at("constraint_p99"));
  c.testConstraint.aboveThreshold = m.at("constraint_above").get<std::int64_t>();
  return r;
}

// results.csv (done), summary.json, the order fits, the charts and report.html.
void writeSweepOutputs(const SweepSpec& spec, SweepOutcome& outcome, const fs::path& dir,
                       const SweepOptions& options) {
  writeFileAtomic(outcome.resultsCsv, csvOf(spec, outcome.rows));
  outcome.orders = fitOrders(outcome.rows, spec.keys);
  nlohmann::json orders = nlohmann::json::array();
  for (const OrderFit& f : outcome.orders)
    orders.push_back(
        {{"key", f.key}, {"series", f.series}, {"points", f.points}, {"order", f.order}});
  nlohmann::json referenceKeys = nlohmann::json::object();
  for (const SweepSetting& s : spec.reference) referenceKeys[s.key] = s.display;
  const nlohmann::json summary = {{"sweep", spec.file.filename().string()},
                                  {"scene", spec.scene.filename().string()},
                                  {"runs", spec.runs},
                                  {"set", spec.sceneOverrides},
                                  {"reference", referenceKeys},
                                  {"keys", spec.keys},
                                  {"error_metric", kSweepErrorColumn},
                                  {"orders", orders}};
  writeFileAtomic(dir / "summary.json", summary.dump(2) + "\n");
  if (!options.quiet)
    for (const OrderFit& f : outcome.orders)
      std::fprintf(stderr, "fitted order of the escape error in %s (%s): %.2f over %d points\n",
                   f.key.c_str(), f.series.c_str(), f.order, f.points);

  if (options.charts) {
    std::string why;
    if (runPythonTool("plot_sweep.py", {dir.string()}, &why) != 0)
      std::fprintf(stderr, "bendray: warning: no sweep charts (%s); results.csv is complete\n",
                   why.c_str());
    writeReport(dir);
  }
}

}  // namespace

std::string SweepConfig::get(const std::string& key) const {
  for (const SweepSetting& s : settings)
    if (s.key == key) return s.display;
  return "";
}

SweepSpec loadSweep(const fs::path& file) {
  SweepSpec spec;
  spec.file = file;
  toml::table root;
  try {
    root = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    if (!fs::exists(file)) throw InputError(file.string(), 0, "", "cannot read the sweep file");
    throw InputError(file.string(), static_cast<int>(e.source().begin.line), "",
                     std::string(e.description()));
  }
  const std::string name = file.string();
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (key != "scene" && key != "runs" && key != "threads" && key != "set" && key != "reference" &&
        key != "grid")
      throw InputError(name, lineOf(v), key,
                       "unknown key (expected scene, runs, threads, set, [reference], [[grid]])");
  }
  const toml::node* sceneNode = root.get("scene");
  if (!sceneNode || !sceneNode->is_string())
    throw InputError(name, sceneNode ? lineOf(*sceneNode) : 0, "scene",
                     "expected the scene file (a string)");
  spec.scene = file.parent_path() / sceneNode->as_string()->get();
  if (!fs::exists(spec.scene))
    throw InputError(name, lineOf(*sceneNode), "scene",
                     fmt::format("no such file '{}'", spec.scene.string()));
  auto integer = [&](const char* key, int lo, int fallback) {
    const toml::node* n = root.get(key);
    if (!n) return fallback;
    if (!n->is_integer() || n->as_integer()->get() < lo || n->as_integer()->get() > 1000000)
      throw InputError(name, lineOf(*n), key, fmt::format("expected an integer >= {}", lo));
    return static_cast<int>(n->as_integer()->get());
  };
  spec.runs = integer("runs", 1, 3);
  spec.threads = integer("threads", 0, 0);
  if (const toml::node* set = root.get("set")) {
    const toml::array* a = set->as_array();
    if (!a)
      throw InputError(name, lineOf(*set), "set",
                       "expected an array of \"section.key=value\" strings");
    for (const toml::node& e : *a) {
      if (!e.is_string() || e.as_string()->get().find('=') == std::string::npos)
        throw InputError(name, lineOf(e), "set", "expected \"section.key=value\" strings");
      spec.sceneOverrides.push_back(e.as_string()->get());
    }
  }
  std::map<std::string, int> lines;  // key -> line, for messages
  if (const toml::node* ref = root.get("reference")) {
    const toml::table* t = ref->as_table();
    if (!t)
      throw InputError(name, lineOf(*ref), "reference", "expected a table of scene overrides");
    std::vector<Leaf> leaves;
    flatten(*t, "", leaves);
    for (const Leaf& l : leaves) {
      if (l.key == "backend")
        throw InputError(name, lineOf(*l.node), "reference.backend", "the reference is always cpu");
      spec.reference.push_back(settingOf(file, fmt::format("reference.{}", l.key), *l.node));
      spec.reference.back().key = l.key;
      lines[fmt::format("reference.{}", l.key)] = lineOf(*l.node);
    }
  }
  std::vector<const toml::table*> grids;
  if (const toml::node* g = root.get("grid")) {
    if (const toml::table* t = g->as_table()) grids.push_back(t);
    else if (const toml::array* a = g->as_array(); a && a->is_array_of_tables())
      for (const toml::node& e : *a) grids.push_back(e.as_table());
    else
      throw InputError(name, lineOf(*g), "grid",
                       "expected [grid] or [[grid]] tables of key = [values]");
  }
  if (grids.empty())
    throw InputError(name, 0, "grid", "missing: a sweep needs at least one [[grid]] table");

  const Scene base = loadScene(spec.scene, spec.sceneOverrides);
  for (const toml::table* g : grids) {
    std::vector<Leaf> leaves;
    flatten(*g, "", leaves);
    std::vector<std::vector<SweepSetting>> axes;
    for (const Leaf& l : leaves) {
      std::vector<SweepSetting> values;
      if (const toml::array* a = l.node->as_array()) {
        if (a->empty())
          throw InputError(name, lineOf(*l.node), fmt::format("grid.{}", l.key),
                           "expected at least one value");
        for (const toml::node& e : *a)
          values.push_back(settingOf(file, fmt::format("grid.{}", l.key), e));
      } else {
        values.push_back(settingOf(file, fmt::format("grid.{}", l.key), *l.node));
      }
      for (SweepSetting& s : values) {
        s.key = l.key;
        if (l.key == "backend" && s.display != "cpu" && s.display != "vulkan")
          throw InputError(name, lineOf(*l.node), "grid.backend",
                           fmt::format("expected cpu or vulkan, found '{}'", s.display));
      }
      lines[l.key] = lineOf(*l.node);
      if (std::find(spec.keys.begin(), spec.keys.end(), l.key) == spec.keys.end())
        spec.keys.push_back(l.key);
      axes.push_back(std::move(values));
    }
    // The Cartesian product of this table's axes, the last key varying fastest.
    std::vector<std::size_t> index(axes.size(), 0);
    while (true) {
      SweepConfig c;
      for (std::size_t a = 0; a < axes.size(); ++a) c.settings.push_back(axes[a][index[a]]);
      // A width alone keeps the scene's aspect ratio.
      if (!c.get("render.width").empty() && c.get("render.height").empty()) {
        const int w = std::stoi(c.get("render.width"));
        const int h =
            std::max(1, static_cast<int>(std::lround(static_cast<double>(w) * base.render.height /
                                                     base.render.width)));
        c.settings.push_back({"render.height", std::to_string(h), std::to_string(h)});
      }
      c.backend = c.get("backend").empty() ? "cpu" : c.get("backend");
      spec.configs.push_back(std::move(c));
      std::size_t a = axes.size();
      while (a > 0 && ++index[a - 1] == axes[a - 1].size()) index[--a] = 0;
      if (a == 0) break;
    }
  }
  if (std::find(spec.keys.begin(), spec.keys.end(), "render.width") != spec.keys.end() &&
      std::find(spec.keys.begin(), spec.keys.end(), "render.height") == spec.keys.end())
    spec.keys.push_back("render.height");

  // Every configuration and reference must load: fail before the first render.
  auto check = [&](const std::vector<std::string>& overrides, const std::string& prefix) {
    try {
      loadScene(spec.scene, overrides);
    } catch (const InputError& e) {
      const std::string key = e.key();
      const auto it = lines.find(prefix + key);
      throw InputError(name, it != lines.end() ? it->second : 0, prefix + key,
                       fmt::format("in scene '{}': {}", spec.scene.string(), e.detail()));
    }
  };
  for (const SweepConfig& c : spec.configs) {
    check(overridesOf(spec, c), "");
    check(referenceOverridesOf(spec, c), "reference.");
  }
  return spec;
}

std::vector<OrderFit> fitOrders(const std::vector<SweepRow>& rows,
                                const std::vector<std::string>& keys) {
  std::vector<OrderFit> fits;
  for (const char* knob : {"integrator.step", "integrator.tolerance", "vulkan.uniform_step"}) {
    if (std::find(keys.begin(), keys.end(), knob) == keys.end()) continue;
    std::map<std::string, std::vector<std::pair<double, double>>> series;
    for (const SweepRow& r : rows) {
      const std::string value = r.config.get(knob);
      const double error = r.metrics.escapeErrorPixels.mean;
      if (!r.rendered || r.loopCapPixels > 0 || value.empty() || !(error > 0)) continue;
      std::string signature;
      for (const SweepSetting& s : r.config.settings)
        if (s.key != knob)
          signature += fmt::format("{}{}={}", signature.empty() ? "" : ", ", s.key, s.display);
      series[signature].push_back({std::stod(value), error});
    }
    for (const auto& [signature, points] : series) {
      std::set<double> distinct;
      for (const auto& p : points) distinct.insert(p.first);
      if (distinct.size() < 2) continue;
      double sx = 0, sy = 0, sxx = 0, sxy = 0;
      const double n = static_cast<double>(points.size());
      for (const auto& [x, y] : points) {
        const double lx = std::log(x), ly = std::log(y);
        sx += lx;
        sy += ly;
        sxx += lx * lx;
        sxy += lx * ly;
      }
      fits.push_back({knob, signature, static_cast<int>(points.size()),
                      (n * sxy - sx * sy) / (n * sxx - sx * sx)});
    }
  }
  return fits;
}

namespace {

constexpr const char* kReferenceKeyAttribute = "bendray:reference_key";

// What a reference image depends on, hashed (16 hex digits): the build (a hash of its
// sources, core/build_id.h), the scene text, the effective overrides, and the contents
// of every file the reference scene reads (meshes, the sky image) and the instance
// transforms (which a transforms file may hold). `hashes` caches file hashes by path.
std::string referenceKey(const std::string& sceneBytes, const std::vector<std::string>& overrides,
                         const Scene& scene, std::map<fs::path, std::uint64_t>& hashes) {
  // Later overrides of a key win, so the hash is over the effective key -> value map.
  std::map<std::string, std::string> effective;
  for (const std::string& o : overrides) {
    const std::size_t eq = o.find('=');
    effective[o.substr(0, eq)] = o.substr(eq + 1);
  }
  std::uint64_t hash = fnv1a64(buildSourceHash());
  hash = fnv1a64(sceneBytes, hash);
  for (const auto& [key, value] : effective)
    hash = fnv1a64(fmt::format("\n{}={}", key, value), hash);
  auto addFile = [&](const fs::path& file) {
    auto it = hashes.find(file);
    if (it == hashes.end()) it = hashes.emplace(file, fnv1a64(readWholeFile(file))).first;
    hash = fnv1a64(fmt::format("\n{} {:016x}", file.filename().string(), it->second), hash);
  };
  if (scene.background.type == BackgroundKind::Image) addFile(scene.background.path);
  for (const ObjectSpec& o : scene.objects) {
    if (o.type != ObjectKind::Mesh && o.type != ObjectKind::Instances) continue;
    addFile(o.path);
    for (const dmat4& m : o.instances)
      hash = fnv1a64(std::string_view(reinterpret_cast<const char*>(&m), sizeof m), hash);
  }
  return fmt::format("{:016x}", hash);
}

}  // namespace

SweepOutcome runSweep(const SweepSpec& spec, const fs::path& dir, const SweepOptions& options) {
  std::error_code error;
  fs::create_directories(dir / "images", error);
  if (error)
    throw RuntimeError(
        fmt::format("cannot create '{}': {}", (dir / "images").string(), error.message()));
  const std::string sceneBytes = readWholeFile(spec.scene);

  SweepOutcome outcome;
  outcome.resultsCsv = dir / "results.csv";
  const bool piece = options.rowLast >= 0;
  const std::size_t first = piece ? static_cast<std::size_t>(options.rowFirst) : 0;
  const std::size_t last =
      piece ? static_cast<std::size_t>(options.rowLast) : spec.configs.size() - 1;
  if (piece && (options.rowFirst < 0 || last >= spec.configs.size() || first > last))
    throw InputError("", 0, "--rows",
                     fmt::format("rows {}..{} are not within the sweep's {} configurations (0..{})",
                                 options.rowFirst, options.rowLast, spec.configs.size(),
                                 spec.configs.size() - 1));
  const fs::path pieceFile =
      piece ? sweepPieceFile(dir, options.rowFirst, options.rowLast) : fs::path();
  if (piece && options.skipComplete &&
      sweepPieceComplete(spec, pieceFile, options.rowFirst, options.rowLast)) {
    if (!options.quiet) std::fprintf(stderr, "%s: complete, skipped\n", pieceFile.string().c_str());
    outcome.resultsCsv = pieceFile;
    return outcome;
  }
  // A piece's rows, kept as JSON for bendray merge.
  nlohmann::json pieceRows = nlohmann::json::array();
  const auto rowDone = [&](const SweepRow& row) {
    if (piece) pieceRows.push_back(rowJson(row));
    else writeFileAtomic(outcome.resultsCsv, csvOf(spec, outcome.rows));
  };
  std::map<std::string, Film> references;           // cache file name -> film
  std::map<fs::path, std::uint64_t> contentHashes;  // of the files the references read
  RenderOptions renderOptions;
  renderOptions.threads = spec.threads;
  renderOptions.quiet = true;
  const std::size_t total = spec.configs.size();
  for (std::size_t n = first; n <= last; ++n) {
    if (interruptFlag()) throw RuntimeError("interrupted");
    const SweepConfig& c = spec.configs[n];
    SweepRow row;
    row.config = c;
    std::string label;
    for (const SweepSetting& s : c.settings)
      label += fmt::format("{}{}={}", label.empty() ? "" : " ", s.key, s.display);
    auto skip = [&](const std::string& note) {
      row.note = note;
      if (!options.quiet)
        std::fprintf(stderr, "[%zu/%zu] %s: %s\n", n + 1, total, label.c_str(), row.note.c_str());
      outcome.rows.push_back(row);
      rowDone(outcome.rows.back());
    };
    const Scene scene = loadScene(spec.scene, overridesOf(spec, c));
    // The Vulkan renderer first: where no Vulkan device exists at all (bendray info lists
    // none) the row is skipped before the reference is rendered; any other Vulkan error
    // (an unsuitable device, device lost, out of memory) ends the sweep with exit 1.
    std::unique_ptr<VulkanRenderer> gpu;
    if (c.backend == "vulkan") {
      try {
        gpu = std::make_unique<VulkanRenderer>(scene);
      } catch (const RuntimeError& e) {
        if (!vk::listDevices().empty()) throw;
        skip(fmt::format("skipped: no Vulkan device ({})", e.what()));
        continue;
      }
    }

    // The reference, cached under its key (referenceKey).
    const std::vector<std::string> refOverrides = referenceOverridesOf(spec, c);
    const Scene refScene = loadScene(spec.scene, refOverrides);
    const std::string refKey = referenceKey(sceneBytes, refOverrides, refScene, contentHashes);
    const std::string refName = "reference-" + refKey;
    const fs::path refFile = dir / (refName + ".exr");
    if (!references.count(refName)) {
      bool cached = false;
      if (fs::exists(refFile)) {
        Film film = readFilm(refFile);
        // A file of that name from elsewhere (or a hash collision) is rendered anew.
        const auto stored = film.metadata.find(kReferenceKeyAttribute);
        if (stored != film.metadata.end() && stored->second == refKey) {
          references[refName] = std::move(film);
          cached = true;
          if (!options.quiet)
            std::fprintf(stderr, "reference %s (cached)\n", refFile.string().c_str());
        }
      }
      if (!cached) {
        if (!options.quiet)
          std::fprintf(stderr, "rendering the reference %s\n", refFile.string().c_str());
        CpuRenderer refRenderer(refScene);
        Film film = refRenderer.render(renderOptions);
        film.metadata[kReferenceKeyAttribute] = refKey;
        film.metadata["bendray:build"] = buildSourceHash();
        writeFilm(film, refFile);
        references[refName] = std::move(film);
      }
      writeFilm(references[refName], dir / "images" / (refName + ".png"));
    }
    const Film& reference = references[refName];
    row.referencePng = fmt::format("images/{}.png", refName);

    std::vector<double> seconds, gpuMs;
    Film film;
    if (gpu) {
      VulkanStats stats;
      for (int run = 0; run < spec.runs; ++run) {
        film = gpu->render(&stats);
        seconds.push_back(stats.seconds);
        gpuMs.push_back(stats.gpuMs);
      }
      row.steps = stats.steps;
      row.segmentQueries = stats.queries;
      row.device = stats.device;
      row.loopCapPixels = stats.loopCapPixels;
      for (const std::string& warning : {loopCapWarning(stats), invalidFateWarning(stats)}) {
        if (warning.empty()) continue;
        row.note += (row.note.empty() ? "" : "; ") + warning;
        std::fprintf(stderr, "bendray: warning: %s: %s\n", label.c_str(), warning.c_str());
      }
      row.gpuMsMedian = median(gpuMs);
      row.gpuMsMin = *std::min_element(gpuMs.begin(), gpuMs.end());
      const bool uniform = scene.vulkan.mode == VulkanMode::Uniform;
      const char* precision = scene.vulkan.precision == VulkanPrecision::Fp64 ? "fp64" : "fp32";
      row.method = uniform ? fmt::format("vulkan uniform {}", precision)
                           : fmt::format("vulkan adaptive {} {}",
                                         stats.tolerance > 0 ? "dopri5" : "rk4", precision);
      gpu.reset();
    } else {
      CpuRenderer renderer(scene);
      RenderStats stats;
      for (int run = 0; run < spec.runs; ++run) {
        film = renderer.render(renderOptions, &stats);
        seconds.push_back(stats.seconds);
      }
      row.steps = stats.steps;
      row.segmentQueries = stats.segmentQueries;
      row.method = toString(renderer.scene().integrator.method);
    }
    row.rendered = true;
    row.timeMedian = median(seconds);
    row.timeMin = *std::min_element(seconds.begin(), seconds.end());
    CompareOptions compareOptions;
    compareOptions.referenceName = refFile.string();
    compareOptions.testName = label;
    row.metrics = compareFilms(reference, film, compareOptions);
    const std::vector<float>& steps = film.plane(Aov::Steps);
    row.stepsMax = steps.empty() ? 0.0 : *std::max_element(steps.begin(), steps.end());
    row.pixelAngle = row.metrics.pixelAngle;

    const std::string stem = fmt::format("images/config-{:03d}", n);
    row.testPng = stem + "-test.png";
    row.diffPng = stem + "-diff.png";
    row.stepsPng = stem + "-steps.png";
    writeFilm(film, dir / row.testPng);
    writePng(compareHeatmap(row.metrics), dir / row.diffPng);
    writePng(stepsPanel(film, "STEPS PER PIXEL"), dir / row.stepsPng);
    if (!options.quiet) {
      const std::string gpuText =
          std::isnan(row.gpuMsMedian) ? "" : fmt::format(" (GPU {:.3f} ms)", row.gpuMsMedian);
      std::fprintf(
          stderr,
          "[%zu/%zu] %s: %.4f s%s median of %d, %.1f steps/px, escape error mean %.3g px, %lld fates differ\n",
          n + 1, total, label.c_str(), row.timeMedian, gpuText.c_str(), spec.runs,
          row.metrics.testStepsMean, row.metrics.escapeErrorPixels.mean,
          static_cast<long long>(row.metrics.fateMismatches));
    }
    // Sweep metrics are kept without the maps (only the PNGs need them).
    row.metrics.disagreement.clear();
    row.metrics.deltaEMap.clear();
    row.metrics.escapeErrorMap.clear();
    outcome.rows.push_back(std::move(row));
    rowDone(outcome.rows.back());
  }
  if (piece) {
    const nlohmann::json j = {{"sweep", fs::absolute(spec.file).lexically_normal().string()},
                              {"sweep_hash", sweepHash(spec)},
                              {"version", BENDRAY_VERSION},
                              {"configs", spec.configs.size()},
                              {"first", options.rowFirst},
                              {"last", options.rowLast},
                              {"rows", pieceRows}};
    writeFileAtomic(pieceFile, j.dump(1) + "\n");
    outcome.resultsCsv = pieceFile;
    return outcome;
  }

  writeSweepOutputs(spec, outcome, dir, options);
  return outcome;
}

}  // namespace bendray

namespace bendray {

std::string sweepHash(const SweepSpec& spec) {
  const Scene base = loadScene(spec.scene, spec.sceneOverrides);
  return sceneHash(base, spec.sceneOverrides, readWholeFile(spec.file));
}

fs::path sweepPieceFile(const fs::path& dir, int first, int last) {
  return dir / fmt::format("sweep-piece-{:03d}-{:03d}.json", first, last);
}

bool sweepPieceComplete(const SweepSpec& spec, const fs::path& file, int first, int last) {
  std::error_code error;
  if (!fs::is_regular_file(file, error)) return false;
  try {
    const nlohmann::json j = nlohmann::json::parse(readWholeFile(file));
    return j.at("sweep_hash").get<std::string>() == sweepHash(spec) &&
           j.at("version").get<std::string>() == BENDRAY_VERSION &&
           j.at("first").get<int>() == first && j.at("last").get<int>() == last &&
           j.at("rows").size() == static_cast<std::size_t>(last - first + 1);
  } catch (const std::exception&) {
    return false;
  }
}

SweepOutcome mergeSweepPieces(const std::vector<fs::path>& pieces, const fs::path& dir,
                              const SweepOptions& options,
                              const std::function<std::string(int)>& missingNote) {
  std::vector<fs::path> files;
  std::vector<std::string> absent;
  for (const fs::path& p : pieces) {
    std::error_code error;
    if (fs::is_directory(p, error)) {
      std::vector<fs::path> found;
      for (const auto& e : fs::directory_iterator(p))
        if (e.path().filename().string().starts_with("sweep-piece-") &&
            e.path().extension() == ".json")
          found.push_back(e.path());
      std::sort(found.begin(), found.end());
      if (found.empty())
        absent.push_back(fmt::format("{} (a folder without sweep-piece-*.json)", p.string()));
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::is_regular_file(p, error)) {
      files.push_back(p);
    } else {
      absent.push_back(fmt::format("{} (no such file)", p.string()));
    }
  }
  if (files.empty())
    throw InputError("", 0, "",
                     fmt::format("no sweep pieces to merge{}{}", absent.empty() ? "" : ": ",
                                 fmt::join(absent, "; ")));
  std::vector<nlohmann::json> read;
  for (const fs::path& f : files) {
    try {
      read.push_back(nlohmann::json::parse(readWholeFile(f)));
      for (const char* key : {"sweep", "sweep_hash", "version", "configs", "first", "last", "rows"})
        if (!read.back().contains(key))
          throw InputError(f.string(), 0, key, "missing: not a sweep piece");
    } catch (const nlohmann::json::exception& e) {
      throw InputError(f.string(), 0, "", fmt::format("not a sweep piece: {}", e.what()));
    }
  }
  const fs::path sweepFile = read.front().at("sweep").get<std::string>();
  const SweepSpec spec = loadSweep(sweepFile);
  const std::string hash = sweepHash(spec);
  std::map<int, std::pair<const nlohmann::json*, fs::path>>
      rows;  // config -> row, its piece's folder
  for (std::size_t k = 0; k < read.size(); ++k) {
    const nlohmann::json& j = read[k];
    if (j.at("version").get<std::string>() != BENDRAY_VERSION)
      throw InputError(files[k].string(), 0, "version",
                       fmt::format("comes from another build: bendray {}, this is {}",
                                   j.at("version").get<std::string>(), BENDRAY_VERSION));
    if (j.at("sweep_hash").get<std::string>() != hash)
      throw InputError(
          files[k].string(), 0, "sweep_hash",
          fmt::format("comes from another sweep: hash {}, '{}' and its scene now hash to {}",
                      j.at("sweep_hash").get<std::string>(), sweepFile.string(), hash));
    const int first = j.at("first").get<int>();
    const nlohmann::json& list = j.at("rows");
    for (std::size_t r = 0; r < list.size(); ++r)
      rows.emplace(first + static_cast<int>(r), std::make_pair(&list[r], files[k].parent_path()));
  }
  std::vector<std::string> missing;
  for (int n = 0; n < static_cast<int>(spec.configs.size()); ++n)
    if (!rows.count(n)) {
      std::string line = fmt::format("configuration {}", n);
      if (missingNote) {
        const std::string note = missingNote(n);
        if (!note.empty()) line += " (" + note + ")";
      }
      missing.push_back(line);
    }
  if (!missing.empty())
    throw InputError("", 0, "",
                     fmt::format("{} of {} sweep configurations missing, nothing written: {}{}{}",
                                 missing.size(), spec.configs.size(), fmt::join(missing, "; "),
                                 absent.empty() ? "" : "; not found: ", fmt::join(absent, ", ")));

  std::error_code error;
  fs::create_directories(dir / "images", error);
  if (error)
    throw RuntimeError(
        fmt::format("cannot create '{}': {}", (dir / "images").string(), error.message()));
  SweepOutcome outcome;
  outcome.resultsCsv = dir / "results.csv";
  for (const auto& [n, entry] : rows) {
    SweepRow row = rowFrom(*entry.first, spec.configs[static_cast<std::size_t>(n)]);
    const fs::path from = entry.second.empty() ? fs::path(".") : entry.second;
    if (!fs::equivalent(from, dir, error)) {
      std::vector<std::string> copies = {row.testPng, row.diffPng, row.stepsPng, row.referencePng};
      // The reference's EXR beside its PNG: the cache a later sweep in `dir` reuses.
      if (!row.referencePng.empty())
        copies.push_back(fs::path(row.referencePng).filename().replace_extension(".exr").string());
      for (const std::string& name : copies)
        if (!name.empty() && fs::exists(from / name) && !fs::exists(dir / name))
          writeFileAtomic(dir / name, readWholeFile(from / name));
    }
    outcome.rows.push_back(std::move(row));
  }
  writeSweepOutputs(spec, outcome, dir, options);
  return outcome;
}

}  // namespace bendray
