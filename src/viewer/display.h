// What the viewer shows of a view's pixels: the colour tone mapped as `render` writes a
// PNG (image_io.h toneMap), each pixel's fate in the fate colours, or a heat map of its
// integration steps; 8-bit sRGB, blue-green-red-alpha (docs/viewer.md, "The HUD"). The
// viewer converts its frames on the device (vulkan/display_pass.h); toDisplay is the same
// conversion on the host, of pixels read back (the tests hold the two to each other), and
// differenceDisplay draws a comparison's map.
#pragma once

#include "analysis/compare.h"
#include "geodesic/fate.h"
#include "vulkan/display_pass.h"

#include <shared/gpu_scene.h>

#include <array>
#include <cstdint>
#include <vector>

namespace bendray {

struct DisplayFrame {
  int width = 0, height = 0;
  std::vector<std::uint8_t> bgra;                // width x height x 4, rows from the top
  double stepsPerPixel = 0;                      // primary steps per pixel per sample
  std::array<std::int64_t, kFateCount> fates{};  // pixels per Fate
};

// The fate colours of the Fates overlay (sRGB bytes, red-green-blue), by fate number.
std::array<std::uint8_t, 3> fateColour(int fate);

// Fills `out` from the kernel's pixels: the colour scaled by `colourScale` (samples the
// colour is averaged over / samples traced so far, while jittered samples accumulate),
// the steps divided by `samplesTraced`.
void toDisplay(const gpu::GpuPixel* pixels, int width, int height, Overlay overlay,
               double colourScale, int samplesTraced, DisplayFrame& out);

// The difference map of a comparison with the CPU reference (docs/viewer.md, "Comparing
// with the CPU"), at the compared size: a fate that differs red, the same fate with
// another object orange, the escape-direction or hit-point error grey from black (0 px)
// to white (kDifferenceScalePx), yellow above it, and pixels with neither (captured,
// budget exhausted in both) dark blue.
inline constexpr double kDifferenceScalePx = 0.25;
inline constexpr std::array<std::uint8_t, 3> kFateDiffersColour{230, 30, 30};
inline constexpr std::array<std::uint8_t, 3> kIdDiffersColour{245, 165, 0};
inline constexpr std::array<std::uint8_t, 3> kAboveScaleColour{255, 230, 0};
inline constexpr std::array<std::uint8_t, 3> kNoErrorColour{25, 25, 70};
void differenceDisplay(const CompareResult& r, DisplayFrame& out);

}  // namespace bendray
