// Small 8-bit RGB raster for the analysis charts drawn without Python: false-colour
// panels with a title and a colour bar or a legend, text in a built-in 5x7 bitmap font,
// and atomic PNG output. Only what the heatmaps of compare and profile need.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace bendray {

using Rgb8 = std::array<std::uint8_t, 3>;

struct Rgb8Image {
  Rgb8Image() = default;
  Rgb8Image(int w, int h, Rgb8 background);
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes a pixel

  void set(int i, int j, Rgb8 c);  // ignores pixels outside
  Rgb8 get(int i, int j) const;
  void fillRect(int x, int y, int w, int h, Rgb8 c);
  void blit(const Rgb8Image& src, int x, int y);
};

// The sequential colour map of every heatmap: t in [0, 1], dark violet to pale yellow,
// piecewise linear through five anchors chosen for monotone lightness.
Rgb8 colormap(double t);

// Text in the 5x7 font (letters shown upper case), each font pixel `scale` pixels wide.
int textWidth(const std::string& text, int scale);
inline int textHeight(int scale) { return 7 * scale; }
void drawText(Rgb8Image& img, int x, int y, const std::string& text, int scale, Rgb8 color);

// A scalar field as a false-colour panel: title above, the image (nearest-neighbour
// scaled to a readable size), a horizontal colour bar below with the range and units.
// NaN values (no data) show grey. logScale maps log10 between lo and hi (both > 0).
Rgb8Image scalarPanel(const std::vector<double>& values, int width, int height, double lo,
                      double hi, bool logScale, const std::string& title, const std::string& units);

// A categorical field: category[k] indexes `legend` (label, colour); legend below.
Rgb8Image categoryPanel(const std::vector<int>& category, int width, int height,
                        const std::vector<std::pair<std::string, Rgb8>>& legend,
                        const std::string& title);

// A display-sRGB image (values in [0, 1], 3 per pixel) as a panel with a title.
Rgb8Image colorPanel(const std::vector<double>& srgb, int width, int height,
                     const std::string& title);

// Panels side by side on a white background, top-aligned.
Rgb8Image hstack(const std::vector<Rgb8Image>& panels, int gap = 12);

// Writes a PNG completely or not at all (temporary file beside it, then rename).
// Throws RuntimeError when writing fails.
void writePng(const Rgb8Image& img, const std::filesystem::path& file);

}  // namespace bendray
