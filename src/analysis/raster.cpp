#include "analysis/raster.h"

#include "core/error.h"
#include "image/image_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>

namespace bendray {

namespace {

// The 5x7 font: seven rows of five cells per glyph, '#' lit.
using Glyph = std::array<const char*, 7>;
const std::map<char, Glyph>& font() {
  static const std::map<char, Glyph> glyphs = {
      {'0', {" ### ", "#   #", "#  ##", "# # #", "##  #", "#   #", " ### "}},
      {'1', {"  #  ", " ##  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### "}},
      {'2', {" ### ", "#   #", "    #", "   # ", "  #  ", " #   ", "#####"}},
      {'3', {"#####", "   # ", "  #  ", "   # ", "    #", "#   #", " ### "}},
      {'4', {"   # ", "  ## ", " # # ", "#  # ", "#####", "   # ", "   # "}},
      {'5', {"#####", "#    ", "#### ", "    #", "    #", "#   #", " ### "}},
      {'6', {"  ## ", " #   ", "#    ", "#### ", "#   #", "#   #", " ### "}},
      {'7', {"#####", "    #", "   # ", "  #  ", " #   ", " #   ", " #   "}},
      {'8', {" ### ", "#   #", "#   #", " ### ", "#   #", "#   #", " ### "}},
      {'9', {" ### ", "#   #", "#   #", " ####", "    #", "   # ", " ##  "}},
      {'A', {" ### ", "#   #", "#   #", "#####", "#   #", "#   #", "#   #"}},
      {'B', {"#### ", "#   #", "#   #", "#### ", "#   #", "#   #", "#### "}},
      {'C', {" ### ", "#   #", "#    ", "#    ", "#    ", "#   #", " ### "}},
      {'D', {"#### ", "#   #", "#   #", "#   #", "#   #", "#   #", "#### "}},
      {'E', {"#####", "#    ", "#    ", "#### ", "#    ", "#    ", "#####"}},
      {'F', {"#####", "#    ", "#    ", "#### ", "#    ", "#    ", "#    "}},
      {'G', {" ### ", "#   #", "#    ", "# ###", "#   #", "#   #", " ####"}},
      {'H', {"#   #", "#   #", "#   #", "#####", "#   #", "#   #", "#   #"}},
      {'I', {" ### ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### "}},
      {'J', {"  ###", "   # ", "   # ", "   # ", "   # ", "#  # ", " ##  "}},
      {'K', {"#   #", "#  # ", "# #  ", "##   ", "# #  ", "#  # ", "#   #"}},
      {'L', {"#    ", "#    ", "#    ", "#    ", "#    ", "#    ", "#####"}},
      {'M', {"#   #", "## ##", "# # #", "# # #", "#   #", "#   #", "#   #"}},
      {'N', {"#   #", "#   #", "##  #", "# # #", "#  ##", "#   #", "#   #"}},
      {'O', {" ### ", "#   #", "#   #", "#   #", "#   #", "#   #", " ### "}},
      {'P', {"#### ", "#   #", "#   #", "#### ", "#    ", "#    ", "#    "}},
      {'Q', {" ### ", "#   #", "#   #", "#   #", "# # #", "#  # ", " ## #"}},
      {'R', {"#### ", "#   #", "#   #", "#### ", "# #  ", "#  # ", "#   #"}},
      {'S', {" ####", "#    ", "#    ", " ### ", "    #", "    #", "#### "}},
      {'T', {"#####", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  "}},
      {'U', {"#   #", "#   #", "#   #", "#   #", "#   #", "#   #", " ### "}},
      {'V', {"#   #", "#   #", "#   #", "#   #", "#   #", " # # ", "  #  "}},
      {'W', {"#   #", "#   #", "#   #", "# # #", "# # #", "# # #", " # # "}},
      {'X', {"#   #", "#   #", " # # ", "  #  ", " # # ", "#   #", "#   #"}},
      {'Y', {"#   #", "#   #", " # # ", "  #  ", "  #  ", "  #  ", "  #  "}},
      {'Z', {"#####", "    #", "   # ", "  #  ", " #   ", "#    ", "#####"}},
      {'.', {"     ", "     ", "     ", "     ", "     ", " ##  ", " ##  "}},
      {',', {"     ", "     ", "     ", "     ", " ##  ", "  #  ", " #   "}},
      {'-', {"     ", "     ", "     ", "#####", "     ", "     ", "     "}},
      {'+', {"     ", "  #  ", "  #  ", "#####", "  #  ", "  #  ", "     "}},
      {':', {"     ", " ##  ", " ##  ", "     ", " ##  ", " ##  ", "     "}},
      {'/', {"    #", "    #", "   # ", "  #  ", " #   ", "#    ", "#    "}},
      {'%', {"##   ", "##  #", "   # ", "  #  ", " #   ", "#  ##", "   ##"}},
      {'(', {"   # ", "  #  ", " #   ", " #   ", " #   ", "  #  ", "   # "}},
      {')', {" #   ", "  #  ", "   # ", "   # ", "   # ", "  #  ", " #   "}},
      {'=', {"     ", "     ", "#####", "     ", "#####", "     ", "     "}},
      {'<', {"   # ", "  #  ", " #   ", "#    ", " #   ", "  #  ", "   # "}},
      {'>', {" #   ", "  #  ", "   # ", "    #", "   # ", "  #  ", " #   "}},
      {'_', {"     ", "     ", "     ", "     ", "     ", "     ", "#####"}},
      {' ', {"     ", "     ", "     ", "     ", "     ", "     ", "     "}},
      {'?', {" ### ", "#   #", "    #", "   # ", "  #  ", "     ", "  #  "}},
  };
  return glyphs;
}

const Glyph& glyphOf(char c) {
  const auto& f = font();
  auto it = f.find(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
  return it != f.end() ? it->second : f.at('?');
}

constexpr Rgb8 kWhite{255, 255, 255}, kInk{20, 20, 20}, kNoData{150, 150, 150};
constexpr int kTextScale = 2, kMargin = 6;

// Display size of a width x height field: small fields are enlarged by an integer
// factor to about 256 pixels wide, large ones shrunk to at most 1024.
std::pair<int, int> displaySize(int width, int height) {
  int ow = width;
  if (width < 360) ow = width * ((360 + width - 1) / width);
  else if (width > 1024) ow = 1024;
  const int oh =
      std::max(1, static_cast<int>(std::lround(static_cast<double>(height) * ow / width)));
  return {ow, oh};
}

// A panel frame: title on top, `body` rows for the field, `footer` rows below.
Rgb8Image framed(const Rgb8Image& field, const std::string& title, int footer,
                 int footerWidth = 0) {
  const int titleRows = textHeight(kTextScale) + 2 * kMargin;
  const int w = std::max({field.width, textWidth(title, kTextScale), footerWidth}) + 2 * kMargin;
  Rgb8Image panel(w, titleRows + field.height + footer, kWhite);
  drawText(panel, kMargin, kMargin, title, kTextScale, kInk);
  panel.blit(field, kMargin, titleRows);
  return panel;
}

template <class PixelColor>
Rgb8Image scaledField(int width, int height, PixelColor colorOf) {
  const auto [ow, oh] = displaySize(width, height);
  Rgb8Image field(ow, oh, kWhite);
  for (int y = 0; y < oh; ++y) {
    const int j = std::min(height - 1, y * height / oh);
    for (int x = 0; x < ow; ++x) {
      const int i = std::min(width - 1, x * width / ow);
      field.set(x, y, colorOf(static_cast<std::size_t>(j) * width + i));
    }
  }
  return field;
}

std::string tickLabel(double v) {
  if (v == 0) return "0";
  const double a = std::abs(v);
  if (a >= 1e-2 && a < 1e5) return fmt::format("{:.4g}", v);
  return fmt::format("{:.2g}", v);
}

}  // namespace

Rgb8Image::Rgb8Image(int w, int h, Rgb8 background)
    : width(w), height(h), rgb(static_cast<std::size_t>(w) * h * 3) {
  for (std::size_t k = 0; k < rgb.size(); k += 3)
    std::copy(background.begin(), background.end(), rgb.begin() + k);
}

void Rgb8Image::set(int i, int j, Rgb8 c) {
  if (i < 0 || j < 0 || i >= width || j >= height) return;
  std::copy(c.begin(), c.end(), rgb.begin() + (static_cast<std::size_t>(j) * width + i) * 3);
}

Rgb8 Rgb8Image::get(int i, int j) const {
  const std::size_t k = (static_cast<std::size_t>(j) * width + i) * 3;
  return {rgb[k], rgb[k + 1], rgb[k + 2]};
}

void Rgb8Image::fillRect(int x, int y, int w, int h, Rgb8 c) {
  for (int j = y; j < y + h; ++j)
    for (int i = x; i < x + w; ++i) set(i, j, c);
}

void Rgb8Image::blit(const Rgb8Image& src, int x, int y) {
  for (int j = 0; j < src.height; ++j)
    for (int i = 0; i < src.width; ++i) set(x + i, y + j, src.get(i, j));
}

Rgb8 colormap(double t) {
  static constexpr std::array<std::array<double, 3>, 5> anchors = {{{0.05, 0.03, 0.15},
                                                                    {0.30, 0.08, 0.50},
                                                                    {0.75, 0.20, 0.42},
                                                                    {0.98, 0.55, 0.15},
                                                                    {0.99, 0.98, 0.75}}};
  if (!(t >= 0)) t = 0;
  t = std::min(t, 1.0) * (anchors.size() - 1);
  const std::size_t k = std::min<std::size_t>(static_cast<std::size_t>(t), anchors.size() - 2);
  const double f = t - static_cast<double>(k);
  Rgb8 out{};
  for (int c = 0; c < 3; ++c)
    out[c] = static_cast<std::uint8_t>(
        std::lround(255.0 * ((1 - f) * anchors[k][c] + f * anchors[k + 1][c])));
  return out;
}

int textWidth(const std::string& text, int scale) {
  return text.empty() ? 0 : static_cast<int>(text.size()) * 6 * scale - scale;
}

void drawText(Rgb8Image& img, int x, int y, const std::string& text, int scale, Rgb8 color) {
  for (std::size_t n = 0; n < text.size(); ++n) {
    const Glyph& g = glyphOf(text[n]);
    const int x0 = x + static_cast<int>(n) * 6 * scale;
    for (int row = 0; row < 7; ++row)
      for (int col = 0; col < 5; ++col)
        if (g[row][col] == '#')
          img.fillRect(x0 + col * scale, y + row * scale, scale, scale, color);
  }
}

Rgb8Image scalarPanel(const std::vector<double>& values, int width, int height, double lo,
                      double hi, bool logScale, const std::string& title,
                      const std::string& units) {
  if (logScale) {
    lo = std::max(lo, 1e-300);
    hi = std::max(hi, lo * 10);
  } else if (!(hi > lo)) {
    hi = lo + 1;
  }
  auto normalized = [&](double v) {
    if (logScale)
      return (std::log10(std::max(v, lo)) - std::log10(lo)) / (std::log10(hi) - std::log10(lo));
    return (v - lo) / (hi - lo);
  };
  const Rgb8Image field = scaledField(width, height, [&](std::size_t k) {
    const double v = values[k];
    return std::isnan(v) ? kNoData : colormap(normalized(v));
  });
  const int barRows = 14, th = textHeight(kTextScale);
  const int footer = kMargin + barRows + 4 + 3 * (th + 4) + kMargin;
  const std::string caption = units + (logScale ? " (LOG SCALE)" : "");
  const std::string noData = "GREY: NO DATA";
  Rgb8Image panel = framed(field, title, footer,
                           std::max(textWidth(caption, kTextScale), textWidth(noData, kTextScale)));
  const int y0 = panel.height - footer + kMargin;
  const int barWidth = field.width;
  for (int x = 0; x < barWidth; ++x)
    panel.fillRect(kMargin + x, y0, 1, barRows,
                   colormap(static_cast<double>(x) / std::max(1, barWidth - 1)));
  // Ticks at both ends and in the middle (the geometric middle on a log scale).
  const double mid = logScale ? std::sqrt(lo * hi) : 0.5 * (lo + hi);
  const int ty = y0 + barRows + 4;
  const std::string loText = tickLabel(lo), midText = tickLabel(mid), hiText = tickLabel(hi);
  drawText(panel, kMargin, ty, loText, kTextScale, kInk);
  drawText(panel, kMargin + (barWidth - textWidth(midText, kTextScale)) / 2, ty, midText,
           kTextScale, kInk);
  drawText(panel, kMargin + barWidth - textWidth(hiText, kTextScale), ty, hiText, kTextScale, kInk);
  drawText(panel, kMargin, ty + th + 4, caption, kTextScale, kInk);
  drawText(panel, kMargin, ty + 2 * (th + 4), noData, kTextScale, kInk);
  return panel;
}

Rgb8Image categoryPanel(const std::vector<int>& category, int width, int height,
                        const std::vector<std::pair<std::string, Rgb8>>& legend,
                        const std::string& title) {
  const Rgb8Image field = scaledField(width, height, [&](std::size_t k) {
    const int c = category[k];
    return c >= 0 && c < static_cast<int>(legend.size())
               ? legend[static_cast<std::size_t>(c)].second
               : kNoData;
  });
  const int th = textHeight(kTextScale), rowHeight = th + 6;
  const int footer = kMargin + static_cast<int>(legend.size()) * rowHeight + kMargin;
  int legendWidth = 0;
  for (const auto& entry : legend)
    legendWidth = std::max(legendWidth, th + 8 + textWidth(entry.first, kTextScale));
  Rgb8Image panel = framed(field, title, footer, legendWidth);
  int y = panel.height - footer + kMargin;
  for (const auto& [label, color] : legend) {
    panel.fillRect(kMargin, y, th, th, kInk);
    panel.fillRect(kMargin + 1, y + 1, th - 2, th - 2, color);
    drawText(panel, kMargin + th + 8, y, label, kTextScale, kInk);
    y += rowHeight;
  }
  return panel;
}

Rgb8Image colorPanel(const std::vector<double>& srgb, int width, int height,
                     const std::string& title) {
  const Rgb8Image field = scaledField(width, height, [&](std::size_t k) {
    Rgb8 c{};
    for (int ch = 0; ch < 3; ++ch)
      c[ch] =
          static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(srgb[k * 3 + ch], 0.0, 1.0)));
    return c;
  });
  return framed(field, title, kMargin);
}

Rgb8Image hstack(const std::vector<Rgb8Image>& panels, int gap) {
  int w = 0, h = 0;
  for (const Rgb8Image& p : panels) {
    w += p.width + (w > 0 ? gap : 0);
    h = std::max(h, p.height);
  }
  Rgb8Image out(std::max(w, 1), std::max(h, 1), kWhite);
  int x = 0;
  for (const Rgb8Image& p : panels) {
    out.blit(p, x, 0);
    x += p.width + gap;
  }
  return out;
}

void writePng(const Rgb8Image& img, const std::filesystem::path& file) {
  writeRgb8(img.width, img.height, img.rgb, file);
}

}  // namespace bendray
