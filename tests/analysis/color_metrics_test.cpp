// CIEDE2000 against the published test data, CIELAB of known colours, and SSIM against
// values derived in closed form.
#include "analysis/color_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace bendray {
namespace {

// Sharma, Wu & Dalal (2005), Table 1: all 34 pairs (L1 a1 b1, L2 a2 b2, dE00), rounded
// to 4 decimals as published.
struct Pair {
  double l1, a1, b1, l2, a2, b2, de;
};
constexpr Pair kSharmaPairs[] = {
    {50.0000, 2.6772, -79.7751, 50.0000, 0.0000, -82.7485, 2.0425},
    {50.0000, 3.1571, -77.2803, 50.0000, 0.0000, -82.7485, 2.8615},
    {50.0000, 2.8361, -74.0200, 50.0000, 0.0000, -82.7485, 3.4412},
    {50.0000, -1.3802, -84.2814, 50.0000, 0.0000, -82.7485, 1.0000},
    {50.0000, -1.1848, -84.8006, 50.0000, 0.0000, -82.7485, 1.0000},
    {50.0000, -0.9009, -85.5211, 50.0000, 0.0000, -82.7485, 1.0000},
    {50.0000, 0.0000, 0.0000, 50.0000, -1.0000, 2.0000, 2.3669},
    {50.0000, -1.0000, 2.0000, 50.0000, 0.0000, 0.0000, 2.3669},
    {50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0009, 7.1792},
    {50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0010, 7.1792},
    {50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0011, 7.2195},
    {50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0012, 7.2195},
    {50.0000, -0.0010, 2.4900, 50.0000, 0.0009, -2.4900, 4.8045},
    {50.0000, -0.0010, 2.4900, 50.0000, 0.0010, -2.4900, 4.8045},
    {50.0000, -0.0010, 2.4900, 50.0000, 0.0011, -2.4900, 4.7461},
    {50.0000, 2.5000, 0.0000, 50.0000, 0.0000, -2.5000, 4.3065},
    {50.0000, 2.5000, 0.0000, 73.0000, 25.0000, -18.0000, 27.1492},
    {50.0000, 2.5000, 0.0000, 61.0000, -5.0000, 29.0000, 22.8977},
    {50.0000, 2.5000, 0.0000, 56.0000, -27.0000, -3.0000, 31.9030},
    {50.0000, 2.5000, 0.0000, 58.0000, 24.0000, 15.0000, 19.4535},
    {50.0000, 2.5000, 0.0000, 50.0000, 3.1736, 0.5854, 1.0000},
    {50.0000, 2.5000, 0.0000, 50.0000, 3.2972, 0.0000, 1.0000},
    {50.0000, 2.5000, 0.0000, 50.0000, 1.8634, 0.5757, 1.0000},
    {50.0000, 2.5000, 0.0000, 50.0000, 3.2592, 0.3350, 1.0000},
    {60.2574, -34.0099, 36.2677, 60.4626, -34.1751, 39.4387, 1.2644},
    {63.0109, -31.0961, -5.8663, 62.8187, -29.7946, -4.0864, 1.2630},
    {61.2901, 3.7196, -5.3901, 61.4292, 2.2480, -4.9620, 1.8731},
    {35.0831, -44.1164, 3.7933, 35.0232, -40.0716, 1.5901, 1.8645},
    {22.7233, 20.0904, -46.6940, 23.0331, 14.9730, -42.5619, 2.0373},
    {36.4612, 47.8580, 18.3852, 36.2715, 50.5065, 21.2231, 1.4146},
    {90.8027, -2.0831, 1.4410, 91.1528, -1.6435, 0.0447, 1.4441},
    {90.9257, -0.5406, -0.9208, 88.6381, -0.8985, -0.7239, 1.5381},
    {6.7747, -0.2908, -2.4247, 5.8714, -0.0985, -2.2286, 0.6377},
    {2.0776, 0.0795, -1.1350, 0.9033, -0.0636, -0.5514, 0.9082},
};

TEST(DeltaE2000, SharmaTestPairs) {
  for (const Pair& p : kSharmaPairs) {
    const dvec3 a(p.l1, p.a1, p.b1), b(p.l2, p.a2, p.b2);
    // Published to 4 decimals: agreement within half a unit of the last place.
    EXPECT_NEAR(deltaE2000(a, b), p.de, 0.5e-4) << p.l1 << " " << p.a1 << " " << p.b1;
    EXPECT_NEAR(deltaE2000(b, a), p.de, 0.5e-4) << "symmetry";
  }
}

TEST(DeltaE2000, IdenticalColoursAreZero) {
  EXPECT_EQ(deltaE2000(dvec3(50, 10, -20), dvec3(50, 10, -20)), 0.0);
  EXPECT_EQ(deltaE2000(dvec3(0, 0, 0), dvec3(0, 0, 0)), 0.0);
}

TEST(Lab, KnownColours) {
  const dvec3 white = srgbToLab(dvec3(1, 1, 1));
  EXPECT_NEAR(white.x, 100.0, 1e-9);
  EXPECT_NEAR(white.y, 0.0, 1e-9);
  EXPECT_NEAR(white.z, 0.0, 1e-9);
  const dvec3 black = srgbToLab(dvec3(0, 0, 0));
  EXPECT_NEAR(black.x, 0.0, 1e-12);
  // sRGB red and mid grey: L* a* b* of the sRGB primaries (e.g. Lindbloom's tables,
  // 53.24 80.09 67.20 for red with Xn = 0.95047; the 4-digit matrix white moves a*, b*
  // by about 0.01).
  const dvec3 red = srgbToLab(dvec3(1, 0, 0));
  EXPECT_NEAR(red.x, 53.24, 0.02);
  EXPECT_NEAR(red.y, 80.09, 0.05);
  EXPECT_NEAR(red.z, 67.20, 0.05);
  // Grey 0.5 (display) is linear 0.21404: L* = 116 * 0.21404^(1/3) - 16 = 53.389.
  EXPECT_NEAR(srgbToLab(dvec3(0.5, 0.5, 0.5)).x, 116.0 * std::cbrt(srgbDecode(0.5)) - 16.0, 1e-9);
  EXPECT_NEAR(srgbToLab(dvec3(0.5, 0.5, 0.5)).x, 53.389, 1e-3);
}

Plane constantPlane(int w, int h, double v) {
  return {w, h, std::vector<double>(static_cast<std::size_t>(w) * h, v)};
}

// a + d * s with s = +-1 on a one-pixel checkerboard.
Plane checker(int w, int h, double a, double d) {
  Plane p = constantPlane(w, h, a);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i)
      p.values[static_cast<std::size_t>(j) * w + i] += ((i + j) % 2 ? -d : d);
  return p;
}

constexpr double kC1 = 0.01 * 0.01, kC2 = 0.03 * 0.03;

TEST(Ssim, IdenticalIsOne) {
  const Plane x = checker(40, 30, 0.4, 0.2);
  EXPECT_NEAR(ssim(x, x), 1.0, 1e-12);
  const Plane small = checker(8, 6, 0.4, 0.2);  // smaller than the window: cropped windows
  EXPECT_NEAR(ssim(small, small), 1.0, 1e-12);
}

TEST(Ssim, ConstantImagesGiveTheLuminanceTerm) {
  // Both flat: sigma = 0 everywhere, SSIM = (2ab + C1) / (a^2 + b^2 + C1) exactly.
  const double a = 0.3, b = 0.5;
  EXPECT_NEAR(ssim(constantPlane(32, 32, a), constantPlane(32, 32, b)),
              (2 * a * b + kC1) / (a * a + b * b + kC1), 1e-12);
}

TEST(Ssim, ContrastChangesOfACheckerboard) {
  // x = a + d s, y = a + k d s. The Gaussian window's weighted mean of s is ~1e-10 (the
  // window's response at the Nyquist frequency), so mu_x = mu_y = a, sigma_x^2 = d^2,
  // sigma_y^2 = k^2 d^2, sigma_xy = k d^2 and SSIM = (2 k d^2 + C2) / ((1 + k^2) d^2 + C2).
  const double a = 0.5, d = 0.2;
  for (double k : {-1.0, 0.5, 0.25}) {
    const double expected = (2 * k * d * d + kC2) / ((1 + k * k) * d * d + kC2);
    EXPECT_NEAR(ssim(checker(48, 40, a, d), checker(48, 40, a, k * d)), expected, 1e-6)
        << "k = " << k;
  }
  // Inversion: -0.0791 / 0.0809.
  EXPECT_NEAR(ssim(checker(48, 40, a, d), checker(48, 40, a, -d)), -0.977750, 1e-6);
}

}  // namespace
}  // namespace bendray
