#include "analysis/report.h"

#include "analysis/text_files.h"
#include "core/atomic_file.h"
#include "core/error.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <map>

namespace bendray {

namespace {

namespace fs = std::filesystem;

std::string escapeHtml(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// An <img> with the PNG embedded; a visible note when the file is missing.
std::string image(const fs::path& file, const std::string& caption) {
  if (!fs::exists(file))
    return fmt::format("<p class=\"missing\">missing: {}</p>",
                       escapeHtml(file.filename().string()));
  return fmt::format(
      "<figure><img alt=\"{0}\" src=\"data:image/png;base64,{1}\"><figcaption>{0}</figcaption></figure>",
      escapeHtml(caption), base64Encode(readWholeFile(file)));
}

std::vector<fs::path> chartsIn(const fs::path& dir) {
  std::vector<fs::path> charts;
  std::error_code error;
  if (fs::is_directory(dir / "charts", error))
    for (const auto& e : fs::directory_iterator(dir / "charts"))
      if (e.path().extension() == ".png") charts.push_back(e.path());
  std::sort(charts.begin(), charts.end());
  return charts;
}

const char* kStyle = R"(<style>
body{font-family:sans-serif;margin:1.5em;color:#222}
table{border-collapse:collapse;font-size:12px}
td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}
th{background:#eee}
figure{display:inline-block;margin:4px;vertical-align:top}
figure img{image-rendering:pixelated;max-width:520px;min-width:160px}
figcaption{font-size:12px;text-align:center}
.missing{color:#b00}
.row{white-space:nowrap;overflow-x:auto}
</style>)";

// Sets data-images-loaded / data-images-total on <body> once every image has decoded
// (naturalWidth > 0), so a headless browser can check the page.
const char* kCheckScript = R"(<script>
window.addEventListener('load', function () {
  var imgs = document.images, ok = 0;
  for (var k = 0; k < imgs.length; ++k) if (imgs[k].complete && imgs[k].naturalWidth > 0) ++ok;
  document.body.setAttribute('data-images-total', imgs.length);
  document.body.setAttribute('data-images-loaded', ok);
});
</script>)";

std::string page(const std::string& title, const std::string& body) {
  return fmt::format(
      "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{0}</title>{1}{2}</head>\n"
      "<body>\n<h1>{0}</h1>\n{3}</body></html>\n",
      escapeHtml(title), kStyle, kCheckScript, body);
}

std::string sweepBody(const fs::path& dir) {
  const auto rows = parseCsv(readWholeFile(dir / "results.csv"));
  if (rows.empty()) throw InputError((dir / "results.csv").string(), 0, "", "empty results table");
  const std::vector<std::string>& header = rows.front();
  std::map<std::string, std::size_t> col;
  for (std::size_t k = 0; k < header.size(); ++k) col[header[k]] = k;
  auto field = [&](const std::vector<std::string>& row, const std::string& name) {
    auto it = col.find(name);
    return it != col.end() && it->second < row.size() ? row[it->second] : std::string();
  };

  std::string body;
  if (fs::exists(dir / "summary.json")) {
    const nlohmann::json s = nlohmann::json::parse(readWholeFile(dir / "summary.json"));
    body += fmt::format(
        "<p>Sweep <code>{}</code> of scene <code>{}</code>, {} run(s) per configuration "
        "(median wall time of the render). Reference: <code>{}</code>. Error metric of the charts and "
        "fits: <code>{}</code> (mean escape-direction error over pixels escaped in both, pixels).</p>\n",
        escapeHtml(s.value("sweep", "")), escapeHtml(s.value("scene", "")), s.value("runs", 0),
        escapeHtml(s["reference"].dump()), escapeHtml(s.value("error_metric", "")));
    if (!s["orders"].empty()) {
      body +=
          "<h2>Fitted orders</h2>\n<table><tr><th>knob</th><th>series</th><th>points</th><th>order</th></tr>\n";
      for (const auto& o : s["orders"])
        body += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.3f}</td></tr>\n",
                            escapeHtml(o.value("key", "")), escapeHtml(o.value("series", "")),
                            o.value("points", 0), o.value("order", 0.0));
      body += "</table>\n";
    }
  }
  body += "<h2>Charts</h2>\n<div>";
  const auto charts = chartsIn(dir);
  if (charts.empty()) body += "<p>No charts (tools/plot_sweep.py did not run).</p>";
  for (const fs::path& c : charts) body += image(c, c.stem().string());
  body += "</div>\n<h2>Results</h2>\n<table id=\"results\">\n<tr>";
  std::vector<std::size_t> shown;
  for (std::size_t k = 0; k < header.size(); ++k)
    if (!header[k].ends_with("_png")) shown.push_back(k);
  for (std::size_t k : shown) body += fmt::format("<th>{}</th>", escapeHtml(header[k]));
  body += "</tr>\n";
  for (std::size_t r = 1; r < rows.size(); ++r) {
    body += "<tr>";
    for (std::size_t k : shown)
      body += fmt::format("<td>{}</td>", escapeHtml(k < rows[r].size() ? rows[r][k] : ""));
    body += "</tr>\n";
  }
  body += "</table>\n<h2>Images</h2>\n";
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& row = rows[r];
    if (field(row, "test_png").empty()) continue;
    std::string label;
    for (std::size_t k = 1; k < header.size() && header[k] != "time_median_s"; ++k)
      if (!row[k].empty())
        label += fmt::format("{}{}={}", label.empty() ? "" : ", ", header[k], row[k]);
    body += fmt::format("<h3>config {}: {}</h3>\n<div class=\"row\">", escapeHtml(row[0]),
                        escapeHtml(label));
    body += image(dir / field(row, "reference_png"), "reference");
    body += image(dir / field(row, "test_png"), "test");
    body += image(dir / field(row, "diff_png"), "difference");
    body += image(dir / field(row, "steps_png"), "steps");
    body += "</div>\n";
  }
  return body;
}

// Where the time went, as profile.json's time_split has it (docs/analysis.md).
std::string timeSplitTable(const nlohmann::json& p) {
  const nlohmann::json& t = p.value("time_split", nlohmann::json::object());
  const auto number = [&](const char* key) {
    return t.contains(key) && t[key].is_number() ? t[key].get<double>() : NAN;
  };
  std::string rows;
  const auto row = [&](const std::string& what, double value, const std::string& unit,
                       double share) {
    if (std::isnan(value)) return;
    rows += fmt::format("<tr><td>{}</td><td>{:.4g} {}</td><td>{}</td></tr>\n", escapeHtml(what),
                        value, unit, std::isnan(share) ? "" : fmt::format("{:.1f} %", 100 * share));
  };
  if (p.value("backend", "") == "vulkan") {
    const double gpu = number("gpu_ms");
    row("GPU time (timestamps)", gpu, "ms", NAN);
    row("primary rays", number("primary_gpu_ms"), "ms", number("primary_gpu_ms") / gpu);
    row("shading, shadow and mirror rays", number("shading_and_secondary_gpu_ms"), "ms",
        number("shading_and_secondary_gpu_ms") / gpu);
    row("integration (shader clock)", number("integration_ms"), "ms",
        number("integration_fraction"));
    row("scene queries (shader clock)", number("intersection_ms"), "ms",
        number("intersection_fraction"));
    row("shading, control, idle lanes (shader clock)", gpu * number("other_fraction"), "ms",
        number("other_fraction"));
    row("step lanes busy", 100 * number("step_lane_occupancy"), "%", NAN);
  } else {
    const double total =
        number("integration_seconds") + number("intersection_seconds") + number("other_seconds");
    row("integration", number("integration_seconds"), "s", number("integration_seconds") / total);
    row("intersection", number("intersection_seconds"), "s",
        number("intersection_seconds") / total);
    row("shading, shadow and mirror rays", number("other_seconds"), "s",
        number("other_seconds") / total);
  }
  if (rows.empty()) return "";
  return "<h2>Time split</h2>\n<table id=\"time-split\"><tr><th>part</th><th>time</th><th>share</th></tr>\n" +
         rows + "</table>\n";
}

std::string profileBody(const fs::path& dir) {
  const nlohmann::json p = nlohmann::json::parse(readWholeFile(dir / "profile.json"));
  std::string body = fmt::format("<p>Scene <code>{}</code>, {}x{}, {} integrator.</p>\n",
                                 escapeHtml(p.value("scene", "")), p.value("width", 0),
                                 p.value("height", 0), escapeHtml(p.value("integrator", "")));
  body += "<div class=\"row\">" + image(dir / "render.png", "render") +
          image(dir / "steps_heatmap.png", "steps");
  // Written only where they apply: CPU scenes with masses, Vulkan devices with the shader clock.
  if (fs::exists(dir / "steps_outside_regions.png"))
    body += image(dir / "steps_outside_regions.png", "steps outside influence regions");
  if (fs::exists(dir / "gpu_cycles_heatmap.png"))
    body += image(dir / "gpu_cycles_heatmap.png", "GPU clock cycles");
  body += "</div>\n";
  body += timeSplitTable(p);
  body += "<h2>Charts</h2>\n<div>";
  for (const fs::path& c : chartsIn(dir)) body += image(c, c.stem().string());
  body +=
      "</div>\n<h2>Slowest pixels</h2>\n<table id=\"results\"><tr><th>pixel</th><th>steps</th><th>fate</th>"
      "<th>cause</th><th>min r / r_ph</th><th>hit |cos|</th></tr>\n";
  for (const auto& s : p["slowest_percent"]["pixels"])
    body += fmt::format(
        "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3f}</td></tr>\n",
        escapeHtml(s["pixel"].dump()), s.value("steps", 0.0), escapeHtml(s.value("fate", "")),
        escapeHtml(s.value("cause", "")), escapeHtml(s["min_r_over_photon_orbit"].dump()),
        s.value("hit_cosine", 0.0));
  body += "</table>\n<h2>profile.json</h2>\n<pre>";
  nlohmann::json shown = p;
  shown.erase("steps_histogram");
  shown["slowest_percent"].erase("pixels");
  body += escapeHtml(shown.dump(2)) + "</pre>\n";
  return body;
}

}  // namespace

std::vector<std::vector<std::string>> parseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false, any = false;
  for (std::size_t k = 0; k < text.size(); ++k) {
    const char c = text[k];
    if (quoted) {
      if (c == '"' && k + 1 < text.size() && text[k + 1] == '"') {
        field += '"';
        ++k;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = any = true;
    } else if (c == ',') {
      row.push_back(std::move(field));
      field.clear();
      any = true;
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && k + 1 < text.size() && text[k + 1] == '\n') ++k;
      row.push_back(std::move(field));
      field.clear();
      rows.push_back(std::move(row));
      row.clear();
      any = false;
    } else {
      field += c;
      any = true;
    }
  }
  if (any || !field.empty()) {
    row.push_back(std::move(field));
    rows.push_back(std::move(row));
  }
  return rows;
}

fs::path writeReport(const fs::path& dir) {
  std::string html;
  if (fs::exists(dir / "results.csv"))
    html = page("bendray sweep: " + dir.filename().string(), sweepBody(dir));
  else if (fs::exists(dir / "profile.json"))
    html = page("bendray profile: " + dir.filename().string(), profileBody(dir));
  else
    throw InputError(
        dir.string(), 0, "",
        "neither results.csv (a sweep) nor profile.json (a profile) is in this folder");
  const fs::path out = dir / "report.html";
  writeFileAtomic(out, html);
  return out;
}

}  // namespace bendray
