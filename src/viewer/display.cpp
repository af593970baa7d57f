#include "viewer/display.h"

#include "image/image_io.h"
#include "vulkan/vulkan_renderer.h"

#include <algorithm>
#include <cmath>

namespace bendray {

const char* toString(Overlay overlay) {
  switch (overlay) {
    case Overlay::Colour: return "colour";
    case Overlay::Fates: return "fates";
    case Overlay::Steps: return "steps";
  }
  return "colour";
}

std::array<std::uint8_t, 3> fateColour(int fate) {
  // escaped: sky blue, captured: black, hit: green, budget exhausted: orange, numerical
  // failure: magenta.
  static constexpr std::array<std::array<std::uint8_t, 3>, kFateCount> kColours = {
      {{70, 130, 220}, {0, 0, 0}, {60, 200, 80}, {250, 160, 20}, {240, 0, 220}}};
  return kColours[static_cast<std::size_t>(std::clamp(fate, 0, kFateCount - 1))];
}

namespace {

std::uint8_t toByte(double v) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
}

// A perceptually ordered ramp for the steps heat map (black, purple, red, yellow, white).
std::array<std::uint8_t, 3> heat(double t) {
  static constexpr double kStops[5][3] = {
      {0, 0, 0}, {0.35, 0.05, 0.55}, {0.85, 0.15, 0.15}, {1, 0.8, 0.1}, {1, 1, 1}};
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const int k = std::min(static_cast<int>(t), 3);
  const double f = t - k;
  std::array<std::uint8_t, 3> out{};
  for (int c = 0; c < 3; ++c) out[c] = toByte(kStops[k][c] * (1 - f) + kStops[k + 1][c] * f);
  return out;
}

}  // namespace

void toDisplay(const gpu::GpuPixel* pixels, int width, int height, Overlay overlay,
               double colourScale, int samplesTraced, DisplayFrame& out) {
  const std::size_t n = static_cast<std::size_t>(width) * height;
  out.width = width;
  out.height = height;
  out.bgra.resize(n * 4);
  out.fates.fill(0);
  double steps = 0, mostSteps = 1;
  for (std::size_t k = 0; k < n; ++k) {
    steps += pixels[k].steps;
    mostSteps = std::max(mostSteps, static_cast<double>(pixels[k].steps));
    ++out.fates[static_cast<std::size_t>(decodeGpuFate(pixels[k].fate).fate)];
  }
  const double traced = std::max(samplesTraced, 1);
  out.stepsPerPixel = n > 0 ? steps / (static_cast<double>(n) * traced) : 0;
  for (std::size_t k = 0; k < n; ++k) {
    const gpu::GpuPixel& p = pixels[k];
    std::array<std::uint8_t, 3> rgb{};
    if (overlay == Overlay::Colour) {
      const dvec3 c = toneMap(dvec3(p.color) * colourScale);
      rgb = {toByte(c.x), toByte(c.y), toByte(c.z)};
    } else if (overlay == Overlay::Fates) {
      rgb = fateColour(static_cast<int>(decodeGpuFate(p.fate).fate));
    } else {
      // log scale up to the frame's most steps
      rgb = heat(std::log1p(static_cast<double>(p.steps)) / std::log1p(mostSteps));
    }
    std::uint8_t* o = &out.bgra[k * 4];
    o[0] = rgb[2], o[1] = rgb[1], o[2] = rgb[0], o[3] = 255;
  }
}

void differenceDisplay(const CompareResult& r, DisplayFrame& out) {
  const std::size_t n = static_cast<std::size_t>(r.width) * r.height;
  out.width = r.width;
  out.height = r.height;
  out.bgra.assign(n * 4, 255);
  out.fates.fill(0);
  out.stepsPerPixel = 0;
  for (std::size_t k = 0; k < n; ++k) {
    std::array<std::uint8_t, 3> rgb = kNoErrorColour;
    const int d = k < r.disagreement.size() ? r.disagreement[k] : 0;
    const double escape = k < r.escapeErrorMap.size() ? r.escapeErrorMap[k] : std::nan("");
    const double hit = k < r.hitErrorMap.size() ? r.hitErrorMap[k] : std::nan("");
    const double e = !std::isnan(escape) ? escape : hit;
    if (d == 1) rgb = kFateDiffersColour;
    else if (d == 2) rgb = kIdDiffersColour;
    else if (e > kDifferenceScalePx) rgb = kAboveScaleColour;
    else if (!std::isnan(e)) {
      const std::uint8_t g = toByte(e / kDifferenceScalePx);
      rgb = {g, g, g};
    }
    std::uint8_t* o = &out.bgra[k * 4];
    o[0] = rgb[2], o[1] = rgb[1], o[2] = rgb[0];
  }
}

}  // namespace bendray
