#include "viewer/display.h"

#include "image/image_io.h"
#include "vulkan/vulkan_renderer.h"

#include <shared/display.h>

#include <algorithm>
#include <cmath>

namespace bendray {

std::array<std::uint8_t, 3> fateColour(int fate) {
  const std::uint32_t c = shared::fateColourRgb(std::clamp(fate, 0, kFateCount - 1));
  return {static_cast<std::uint8_t>(c >> 16), static_cast<std::uint8_t>((c >> 8) & 0xFFu),
          static_cast<std::uint8_t>(c & 0xFFu)};
}

namespace {

std::uint8_t toByte(double v) { return static_cast<std::uint8_t>(shared::displayByte(v)); }

}  // namespace

void toDisplay(const gpu::GpuPixel* pixels, int width, int height, Overlay overlay,
               double colourScale, int samplesTraced, DisplayFrame& out) {
  const std::size_t n = static_cast<std::size_t>(width) * height;
  out.width = width;
  out.height = height;
  out.bgra.resize(n * 4);
  out.fates.fill(0);
  double steps = 0, mostSteps = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double recorded = pixels[k].steps;
    const double s = recorded > 0 ? recorded : 0.0;  // NaN too
    steps += s;
    mostSteps = std::max(mostSteps, s);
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
      const dvec3 c = shared::heatColour(shared::heatPosition(p.steps, mostSteps));
      rgb = {toByte(c.x), toByte(c.y), toByte(c.z)};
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
