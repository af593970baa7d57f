#include "analysis/compare.h"

#include "analysis/color_metrics.h"
#include "core/error.h"
#include "image/image_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace bendray {

namespace {

int fateOf(float value) {
  const long f = std::lround(value);
  return static_cast<int>(std::clamp<long>(f, 0, kFateCount - 1));
}

ConstraintStats constraintStatsOf(const Film& film) {
  ConstraintStats s;
  const std::vector<float>& plane = film.plane(Aov::Constraint);
  std::vector<double> values(plane.begin(), plane.end());
  const Distribution d = distributionOf(values);
  s.max = d.max;
  s.p99 = d.p99;
  s.aboveThreshold = std::count_if(values.begin(), values.end(),
                                   [](double v) { return v > kConstraintThreshold; });
  return s;
}

double meanOf(const std::vector<float>& plane) {
  if (plane.empty()) return 0;
  return std::accumulate(plane.begin(), plane.end(), 0.0) / static_cast<double>(plane.size());
}

double parsePositive(const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && v > 0 && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  return 0;
}

// The pixel angle: --pixel-angle, else bendray:pixel_angle of either file, else --fov,
// else bendray:fov of either file (2 atan(tan(fov/2) / H), the camera's formula).
void resolvePixelAngle(const Film& ref, const Film& test, const CompareOptions& o,
                       CompareResult& r) {
  auto fromFov = [&](double fovDegrees) {
    return 2.0 *
           std::atan(std::tan(0.5 * fovDegrees * 3.14159265358979323846 / 180.0) / ref.height());
  };
  auto meta = [](const Film& f, const char* key) {
    auto it = f.metadata.find(key);
    return it == f.metadata.end() ? 0.0 : parsePositive(it->second);
  };
  if (o.pixelAngle > 0) {
    r.pixelAngle = o.pixelAngle;
    r.pixelAngleFrom = "--pixel-angle";
  } else if (double a = meta(ref, "bendray:pixel_angle"); a > 0) {
    r.pixelAngle = a;
    r.pixelAngleFrom = "reference metadata bendray:pixel_angle";
  } else if (double b = meta(test, "bendray:pixel_angle"); b > 0) {
    r.pixelAngle = b;
    r.pixelAngleFrom = "test metadata bendray:pixel_angle";
  } else if (o.fovDegrees > 0) {
    r.pixelAngle = fromFov(o.fovDegrees);
    r.pixelAngleFrom = "--fov";
  } else if (double f = meta(ref, "bendray:fov"); f > 0) {
    r.pixelAngle = fromFov(f);
    r.pixelAngleFrom = "reference metadata bendray:fov";
  }
}

// "x,y,z" (bendray:camera_position) to a point; false unless three finite numbers.
bool parsePoint(const std::string& text, dvec3& out) {
  std::size_t start = 0;
  for (int c = 0; c < 3; ++c) {
    const std::size_t end = c < 2 ? text.find(',', start) : text.size();
    if (end == std::string::npos) return false;
    const std::string part = text.substr(start, end - start);
    try {
      std::size_t used = 0;
      out[c] = std::stod(part, &used);
      if (used != part.size() || !std::isfinite(out[c])) return false;
    } catch (const std::exception&) {
      return false;
    }
    start = end + 1;
  }
  return true;
}

// The camera position: --camera, else bendray:camera_position of the reference, then of
// the test. False when none is known.
bool resolveCamera(const Film& ref, const Film& test, const CompareOptions& o, CompareResult& r) {
  if (o.hasCamera) {
    r.cameraPosition = o.camera;
    r.cameraFrom = "--camera";
    return true;
  }
  for (const auto& [film, which] :
       {std::pair<const Film*, const char*>{&ref, "reference"}, {&test, "test"}}) {
    auto it = film->metadata.find("bendray:camera_position");
    if (it != film->metadata.end() && parsePoint(it->second, r.cameraPosition)) {
      r.cameraFrom = fmt::format("{} metadata bendray:camera_position", which);
      return true;
    }
  }
  return false;
}

std::string formatNumber(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{:.6g}", v);
}

nlohmann::json jsonNumber(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

nlohmann::json toJson(const Distribution& d) {
  return {{"count", d.count},         {"mean", jsonNumber(d.mean)}, {"p50", jsonNumber(d.p50)},
          {"p95", jsonNumber(d.p95)}, {"p99", jsonNumber(d.p99)},   {"max", jsonNumber(d.max)}};
}

nlohmann::json toJson(const ConstraintStats& c) {
  return {{"max", jsonNumber(c.max)},
          {"p99", jsonNumber(c.p99)},
          {"threshold", kConstraintThreshold},
          {"above_threshold", c.aboveThreshold}};
}

}  // namespace

double nearestRank(const std::vector<double>& sorted, double p) {
  const auto n = static_cast<double>(sorted.size());
  const auto k = static_cast<std::size_t>(std::max(1.0, std::ceil(p / 100.0 * n)));
  return sorted[std::min(k, sorted.size()) - 1];
}

Distribution distributionOf(std::vector<double> values) {
  Distribution d;
  d.count = static_cast<std::int64_t>(values.size());
  if (values.empty()) return d;
  std::sort(values.begin(), values.end());
  auto rank = [&](double p) { return nearestRank(values, p); };
  d.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  d.p50 = rank(50);
  d.p95 = rank(95);
  d.p99 = rank(99);
  d.max = values.back();
  return d;
}

std::vector<double> displayColors(const Film& film) {
  const std::size_t n = film.pixelCount();
  std::vector<double> out(n * 3);
  const auto& r = film.plane(Aov::R);
  const auto& g = film.plane(Aov::G);
  const auto& b = film.plane(Aov::B);
  for (std::size_t k = 0; k < n; ++k) {
    const dvec3 d = toneMap(dvec3(r[k], g[k], b[k]));
    out[k * 3] = d.x;
    out[k * 3 + 1] = d.y;
    out[k * 3 + 2] = d.z;
  }
  return out;
}

CompareResult compareFilms(const Film& ref, const Film& test, const CompareOptions& options) {
  if (ref.width() != test.width() || ref.height() != test.height()) {
    throw InputError(
        options.testName, 0, "",
        fmt::format("image is {}x{} but the reference '{}' is {}x{}: compare needs equal sizes",
                    test.width(), test.height(), options.referenceName, ref.width(), ref.height()));
  }
  CompareResult r;
  r.width = ref.width();
  r.height = ref.height();
  const std::size_t n = ref.pixelCount();
  r.pixels = static_cast<std::int64_t>(n);
  if (n == 0) return r;

  // Fates and ids.
  r.disagreement.assign(n, 0);
  const auto& rf = ref.plane(Aov::Fate);
  const auto& tf = test.plane(Aov::Fate);
  const auto& rid = ref.plane(Aov::Id);
  const auto& tid = test.plane(Aov::Id);
  for (std::size_t k = 0; k < n; ++k) {
    const int a = fateOf(rf[k]), b = fateOf(tf[k]);
    ++r.fatePairs[a][b];
    const bool idDiffers = std::lround(rid[k]) != std::lround(tid[k]);
    if (a != b) {
      ++r.fateMismatches;
      r.disagreement[k] = 1;
    } else if (idDiffers) {
      r.disagreement[k] = 2;
    }
    if (idDiffers) ++r.idMismatches;
  }
  r.fateDisagreement = static_cast<double>(r.fateMismatches) / static_cast<double>(n);
  r.idDisagreement = static_cast<double>(r.idMismatches) / static_cast<double>(n);

  // Colour on the display image.
  const std::vector<double> rc = displayColors(ref), tc = displayColors(test);
  double squared = 0;
  for (std::size_t k = 0; k < 3 * n; ++k) squared += (rc[k] - tc[k]) * (rc[k] - tc[k]);
  r.rmse = std::sqrt(squared / static_cast<double>(3 * n));
  r.psnr = r.rmse > 0 ? 20.0 * std::log10(1.0 / r.rmse) : std::numeric_limits<double>::infinity();
  Plane rl{r.width, r.height, std::vector<double>(n)},
      tl{r.width, r.height, std::vector<double>(n)};
  r.deltaEMap.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const dvec3 a(rc[k * 3], rc[k * 3 + 1], rc[k * 3 + 2]),
        b(tc[k * 3], tc[k * 3 + 1], tc[k * 3 + 2]);
    rl.values[k] = 0.2126 * a.x + 0.7152 * a.y + 0.0722 * a.z;
    tl.values[k] = 0.2126 * b.x + 0.7152 * b.y + 0.0722 * b.z;
    r.deltaEMap[k] = deltaE2000(srgbToLab(a), srgbToLab(b));
  }
  r.ssim = ssim(rl, tl);
  r.deltaE = distributionOf(r.deltaEMap);

  // Escape directions.
  resolvePixelAngle(ref, test, options, r);
  r.escapeErrorMap.assign(n, std::numeric_limits<double>::quiet_NaN());
  std::vector<double> errors;
  const auto& rx = ref.plane(Aov::EscapeX);
  const auto& ry = ref.plane(Aov::EscapeY);
  const auto& rz = ref.plane(Aov::EscapeZ);
  const auto& tx = test.plane(Aov::EscapeX);
  const auto& ty = test.plane(Aov::EscapeY);
  const auto& tz = test.plane(Aov::EscapeZ);
  for (std::size_t k = 0; k < n; ++k) {
    if (fateOf(rf[k]) != 0 || fateOf(tf[k]) != 0) continue;
    const dvec3 a(rx[k], ry[k], rz[k]), b(tx[k], ty[k], tz[k]);
    if (!(glm::length(a) > 0) || !(glm::length(b) > 0)) continue;
    // atan2 of |a x b| and a.b: accurate for tiny angles, where acos is not.
    errors.push_back(std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)));
    r.escapeErrorMap[k] = errors.back();
  }

  // Hit points: the angle at the camera between the two hit points (atan2 again), over
  // pixels that hit the same object in both.
  r.hitErrorMap.assign(n, std::numeric_limits<double>::quiet_NaN());
  std::vector<double> hitErrors;
  if (!ref.hasHitPoints || !test.hasHitPoints) {
    r.hitNote = fmt::format("the {} has no hit.x hit.y hit.z channels",
                            ref.hasHitPoints ? "test" : "reference");
  } else if (!resolveCamera(ref, test, options, r)) {
    r.hitNote = "no camera position (bendray:camera_position metadata): pass --camera X,Y,Z";
  } else {
    r.hitMeasured = true;
    const auto& rhx = ref.plane(Aov::HitX);
    const auto& rhy = ref.plane(Aov::HitY);
    const auto& rhz = ref.plane(Aov::HitZ);
    const auto& thx = test.plane(Aov::HitX);
    const auto& thy = test.plane(Aov::HitY);
    const auto& thz = test.plane(Aov::HitZ);
    for (std::size_t k = 0; k < n; ++k) {
      if (fateOf(rf[k]) != 2 || fateOf(tf[k]) != 2 || std::lround(rid[k]) != std::lround(tid[k]))
        continue;
      const dvec3 a = dvec3(rhx[k], rhy[k], rhz[k]) - r.cameraPosition;
      const dvec3 b = dvec3(thx[k], thy[k], thz[k]) - r.cameraPosition;
      if (!(glm::length(a) > 0) || !(glm::length(b) > 0)) continue;
      hitErrors.push_back(std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)));
      r.hitErrorMap[k] = hitErrors.back();
    }
  }

  if (!errors.empty() || !hitErrors.empty()) {
    if (!(r.pixelAngle > 0)) {
      throw InputError(
          options.referenceName, 0, "--pixel-angle",
          "the images carry no bendray:pixel_angle (or bendray:fov) metadata, so escape and hit "
          "errors cannot be given in pixels: pass --pixel-angle RAD or --fov DEG");
    }
    for (std::vector<double>* v : {&errors, &r.escapeErrorMap, &hitErrors, &r.hitErrorMap})
      for (double& e : *v)
        if (!std::isnan(e)) e /= r.pixelAngle;
  }
  r.escapeErrorPixels = distributionOf(std::move(errors));
  r.hitErrorPixels = distributionOf(std::move(hitErrors));

  r.referenceConstraint = constraintStatsOf(ref);
  r.testConstraint = constraintStatsOf(test);
  r.referenceStepsMean = meanOf(ref.plane(Aov::Steps));
  r.testStepsMean = meanOf(test.plane(Aov::Steps));
  return r;
}

nlohmann::json toJson(const CompareResult& r) {
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& row : r.fatePairs) pairs.push_back(row);
  nlohmann::json names = nlohmann::json::array();
  for (int f = 0; f < kFateCount; ++f) names.push_back(toString(static_cast<Fate>(f)));
  return {
      {"width", r.width},
      {"height", r.height},
      {"pixels", r.pixels},
      {"fates",
       {{"names", names},
        {"pairs_reference_by_test", pairs},
        {"mismatches", r.fateMismatches},
        {"disagreement", r.fateDisagreement}}},
      {"ids", {{"mismatches", r.idMismatches}, {"disagreement", r.idDisagreement}}},
      {"color",
       {{"space", "tone-mapped sRGB, [0, 1]"},
        {"rmse", r.rmse},
        {"psnr_db", jsonNumber(r.psnr)},
        {"ssim", r.ssim},
        {"delta_e2000", toJson(r.deltaE)}}},
      {"escape_error_pixels", toJson(r.escapeErrorPixels)},
      {"hit_error_pixels", toJson(r.hitErrorPixels)},
      {"hit_points",
       {{"measured", r.hitMeasured},
        {"note", r.hitNote},
        {"camera_position",
         r.hitMeasured ? nlohmann::json{r.cameraPosition.x, r.cameraPosition.y, r.cameraPosition.z}
                       : nlohmann::json(nullptr)},
        {"camera_from", r.cameraFrom}}},
      {"pixel_angle", {{"radians", r.pixelAngle}, {"from", r.pixelAngleFrom}}},
      {"constraint",
       {{"reference", toJson(r.referenceConstraint)}, {"test", toJson(r.testConstraint)}}},
      {"steps_mean", {{"reference", r.referenceStepsMean}, {"test", r.testStepsMean}}},
  };
}

std::string summaryText(const CompareResult& r, const CompareOptions& o) {
  std::string s = fmt::format("compare {} (reference) with {} (test): {}x{}, {} pixels\n",
                              o.referenceName, o.testName, r.width, r.height, r.pixels);
  s += fmt::format("fates: {} pixels differ ({:.4f}%); object ids: {} differ ({:.4f}%)\n",
                   r.fateMismatches, 100.0 * r.fateDisagreement, r.idMismatches,
                   100.0 * r.idDisagreement);
  s += fmt::format("  {:>18}", "ref \\ test");
  for (int f = 0; f < kFateCount; ++f) s += fmt::format(" {:>17}", toString(static_cast<Fate>(f)));
  s += "\n";
  for (int a = 0; a < kFateCount; ++a) {
    s += fmt::format("  {:>18}", toString(static_cast<Fate>(a)));
    for (int b = 0; b < kFateCount; ++b) s += fmt::format(" {:>17}", r.fatePairs[a][b]);
    s += "\n";
  }
  s += fmt::format("colour (tone-mapped sRGB): RMSE {}, PSNR {} dB, SSIM {:.6f}\n",
                   formatNumber(r.rmse), formatNumber(r.psnr), r.ssim);
  s += fmt::format("  CIEDE2000: mean {}, p50 {}, p99 {}, max {}\n", formatNumber(r.deltaE.mean),
                   formatNumber(r.deltaE.p50), formatNumber(r.deltaE.p99),
                   formatNumber(r.deltaE.max));
  const Distribution& e = r.escapeErrorPixels;
  if (e.count > 0) {
    s += fmt::format(
        "escape direction error over {} pixels escaped in both (pixel angle {:.6g} rad from {}):\n",
        e.count, r.pixelAngle, r.pixelAngleFrom);
    s += fmt::format("  mean {} px, p50 {} px, p99 {} px, max {} px\n", formatNumber(e.mean),
                     formatNumber(e.p50), formatNumber(e.p99), formatNumber(e.max));
  } else {
    s += "escape direction error: no pixel escaped in both images\n";
  }
  const Distribution& h = r.hitErrorPixels;
  if (!r.hitMeasured) {
    s += fmt::format("hit point error: not measured ({})\n", r.hitNote);
  } else if (h.count > 0) {
    s += fmt::format(
        "hit point error over {} pixels that hit the same object in both (angle at the camera "
        "({:.6g}, {:.6g}, {:.6g}) from {}):\n",
        h.count, r.cameraPosition.x, r.cameraPosition.y, r.cameraPosition.z, r.cameraFrom);
    s += fmt::format("  mean {} px, p50 {} px, p99 {} px, max {} px\n", formatNumber(h.mean),
                     formatNumber(h.p50), formatNumber(h.p99), formatNumber(h.max));
  } else {
    s += "hit point error: no pixel hit the same object in both images\n";
  }
  auto constraint = [](const char* which, const ConstraintStats& c) {
    return fmt::format("constraint |H|/p_t^2 ({}): max {}, p99 {}, {} pixels above {:g}\n", which,
                       formatNumber(c.max), formatNumber(c.p99), c.aboveThreshold,
                       kConstraintThreshold);
  };
  s += constraint("reference", r.referenceConstraint);
  s += constraint("test", r.testConstraint);
  s += fmt::format("steps per pixel: reference {:.1f}, test {:.1f}\n", r.referenceStepsMean,
                   r.testStepsMean);
  return s;
}

Rgb8Image compareHeatmap(const CompareResult& r) {
  const std::vector<std::pair<std::string, Rgb8>> legend = {
      {"AGREE", {225, 225, 225}},
      {fmt::format("FATE DIFFERS ({})", r.fateMismatches), {210, 30, 30}},
      {fmt::format("SAME FATE, ID DIFFERS ({})",
                   std::count(r.disagreement.begin(), r.disagreement.end(), 2)),
       {245, 165, 0}},
  };
  Rgb8Image fates = categoryPanel(r.disagreement, r.width, r.height, legend, "FATE / OBJECT ID");
  const double deMax = std::max(1.0, r.deltaE.max);
  Rgb8Image de =
      scalarPanel(r.deltaEMap, r.width, r.height, 0.0, deMax, false, "CIEDE2000", "DELTA E");
  const double eMax = r.escapeErrorPixels.max;
  Rgb8Image esc =
      eMax > 0 ? scalarPanel(r.escapeErrorMap, r.width, r.height, std::max(eMax * 1e-4, 1e-9), eMax,
                             true, "ESCAPE DIRECTION ERROR", "PIXELS")
               : scalarPanel(r.escapeErrorMap, r.width, r.height, 0.0, 1.0, false,
                             "ESCAPE DIRECTION ERROR", "PIXELS");
  if (!r.hitMeasured) return hstack({fates, de, esc});
  const double hMax = r.hitErrorPixels.max;
  Rgb8Image hit = hMax > 0
                      ? scalarPanel(r.hitErrorMap, r.width, r.height, std::max(hMax * 1e-4, 1e-9),
                                    hMax, true, "HIT POINT ERROR", "PIXELS")
                      : scalarPanel(r.hitErrorMap, r.width, r.height, 0.0, 1.0, false,
                                    "HIT POINT ERROR", "PIXELS");
  return hstack({fates, de, esc, hit});
}

}  // namespace bendray
