#include "analysis/color_metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace bendray {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr int kRadius = 5;  // SSIM window: 11 taps
constexpr double kSigma = 1.5;
double radians(double deg) { return deg * kPi / 180.0; }
double degrees(double rad) { return rad * 180.0 / kPi; }

// CIE 15:2004 eq. 8.6: the cube root with its linear segment near black.
double labF(double t) {
  constexpr double delta = 6.0 / 29.0;
  if (t > delta * delta * delta) return std::cbrt(t);
  return t / (3.0 * delta * delta) + 4.0 / 29.0;
}

// Hue angle in degrees in [0, 360); 0 for the achromatic a = b = 0 (Sharma et al. eq. 7).
double hueDegrees(double b, double a) {
  if (a == 0 && b == 0) return 0;
  double h = degrees(std::atan2(b, a));
  if (h < 0) h += 360.0;
  return h;
}
}  // namespace

double srgbDecode(double encoded) {
  if (encoded <= 0.04045) return encoded / 12.92;
  return std::pow((encoded + 0.055) / 1.055, 2.4);
}

dvec3 srgbToLab(const dvec3& srgb) {
  const double r = srgbDecode(srgb.x), g = srgbDecode(srgb.y), b = srgbDecode(srgb.z);
  const double x = 0.4124 * r + 0.3576 * g + 0.1805 * b;
  const double y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
  const double z = 0.0193 * r + 0.1192 * g + 0.9505 * b;
  constexpr double xn = 0.4124 + 0.3576 + 0.1805, yn = 0.2126 + 0.7152 + 0.0722,
                   zn = 0.0193 + 0.1192 + 0.9505;
  const double fx = labF(x / xn), fy = labF(y / yn), fz = labF(z / zn);
  return {116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)};
}

double deltaE2000(const dvec3& lab1, const dvec3& lab2) {
  const double l1 = lab1.x, a1 = lab1.y, b1 = lab1.z;
  const double l2 = lab2.x, a2 = lab2.y, b2 = lab2.z;
  constexpr double k25pow7 = 6103515625.0;  // 25^7

  // Eq. 2-7: a' rescaled by G, C', h'.
  const double c1 = std::hypot(a1, b1), c2 = std::hypot(a2, b2);
  const double cMean7 = std::pow(0.5 * (c1 + c2), 7);
  const double g = 0.5 * (1.0 - std::sqrt(cMean7 / (cMean7 + k25pow7)));
  const double a1p = (1.0 + g) * a1, a2p = (1.0 + g) * a2;
  const double c1p = std::hypot(a1p, b1), c2p = std::hypot(a2p, b2);
  const double h1p = hueDegrees(b1, a1p), h2p = hueDegrees(b2, a2p);

  // Eq. 8-12: the differences.
  const double dLp = l2 - l1;
  const double dCp = c2p - c1p;
  double dhp = 0;
  if (c1p * c2p != 0) {
    dhp = h2p - h1p;
    if (dhp > 180.0) dhp -= 360.0;
    else if (dhp < -180.0) dhp += 360.0;
  }
  const double dHp = 2.0 * std::sqrt(c1p * c2p) * std::sin(radians(dhp) / 2.0);

  // Eq. 13-22: the weighting functions.
  const double lMean = 0.5 * (l1 + l2);
  const double cMeanP = 0.5 * (c1p + c2p);
  double hMean = h1p + h2p;
  if (c1p * c2p != 0) {
    if (std::abs(h1p - h2p) <= 180.0) hMean = 0.5 * (h1p + h2p);
    else if (h1p + h2p < 360.0) hMean = 0.5 * (h1p + h2p + 360.0);
    else hMean = 0.5 * (h1p + h2p - 360.0);
  }
  const double t =
      1.0 - 0.17 * std::cos(radians(hMean - 30.0)) + 0.24 * std::cos(radians(2.0 * hMean)) +
      0.32 * std::cos(radians(3.0 * hMean + 6.0)) - 0.20 * std::cos(radians(4.0 * hMean - 63.0));
  const double dTheta = 30.0 * std::exp(-std::pow((hMean - 275.0) / 25.0, 2));
  const double cMeanP7 = std::pow(cMeanP, 7);
  const double rc = 2.0 * std::sqrt(cMeanP7 / (cMeanP7 + k25pow7));
  const double l50 = (lMean - 50.0) * (lMean - 50.0);
  const double sl = 1.0 + 0.015 * l50 / std::sqrt(20.0 + l50);
  const double sc = 1.0 + 0.045 * cMeanP;
  const double sh = 1.0 + 0.015 * cMeanP * t;
  const double rt = -std::sin(radians(2.0 * dTheta)) * rc;

  // Eq. 23.
  const double tl = dLp / sl, tc = dCp / sc, th = dHp / sh;
  return std::sqrt(std::max(0.0, tl * tl + tc * tc + th * th + rt * tc * th));
}

double ssim(const Plane& x, const Plane& y, std::vector<double>* map) {
  constexpr double c1 = (0.01 * 1.0) * (0.01 * 1.0), c2 = (0.03 * 1.0) * (0.03 * 1.0);
  const int w = x.width, h = x.height;
  std::array<double, 2 * kRadius + 1> taps{};
  for (int k = -kRadius; k <= kRadius; ++k)
    taps[k + kRadius] = std::exp(-(k * k) / (2.0 * kSigma * kSigma));

  // Window centres: those where the whole window fits, or all of them along a direction
  // shorter than the window.
  auto centres = [](int size) {
    return size >= 2 * kRadius + 1 ? std::pair{kRadius, size - kRadius} : std::pair{0, size};
  };
  const auto [i0, i1] = centres(w);
  const auto [j0, j1] = centres(h);
  if (map) map->assign(static_cast<std::size_t>(w) * h, std::numeric_limits<double>::quiet_NaN());

  double sum = 0;
  long count = 0;
  for (int cj = j0; cj < j1; ++cj)
    for (int ci = i0; ci < i1; ++ci) {
      double wsum = 0, mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0;
      for (int j = std::max(0, cj - kRadius); j <= std::min(h - 1, cj + kRadius); ++j)
        for (int i = std::max(0, ci - kRadius); i <= std::min(w - 1, ci + kRadius); ++i) {
          const double wt = taps[i - ci + kRadius] * taps[j - cj + kRadius];
          const double a = x.at(i, j), b = y.at(i, j);
          wsum += wt;
          mx += wt * a;
          my += wt * b;
          sxx += wt * a * a;
          syy += wt * b * b;
          sxy += wt * a * b;
        }
      mx /= wsum;
      my /= wsum;
      const double varX = sxx / wsum - mx * mx, varY = syy / wsum - my * my,
                   cov = sxy / wsum - mx * my;
      const double value =
          ((2 * mx * my + c1) * (2 * cov + c2)) / ((mx * mx + my * my + c1) * (varX + varY + c2));
      if (map) (*map)[static_cast<std::size_t>(cj) * w + ci] = value;
      sum += value;
      ++count;
    }
  return count > 0 ? sum / static_cast<double>(count) : 1.0;
}

}  // namespace bendray
