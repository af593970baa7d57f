// The procedural star field: grid, determinism, counts, brightness law, flux conservation.
#include "image/star_field.h"

#include "image/background.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <thread>

namespace bendray {
namespace {

TEST(StarField, GridCoversTheSphereOnce) {
  double total = 0;
  for (int cell = 0; cell < StarField::kCellCount; ++cell) {
    const double omega = StarField::cellSolidAngle(cell);
    ASSERT_GT(omega, 0) << cell;
    total += omega;
    ASSERT_EQ(StarField::cellOf(StarField::cellCenter(cell)), cell);
  }
  EXPECT_NEAR(total, 4 * kPi, 1e-9);
  // Cube-map cells are close to equal-area: the corner cells are the smallest.
  const double mean = 4 * kPi / StarField::kCellCount;
  EXPECT_NEAR(StarField::cellSolidAngle(0) / mean, 0.35, 0.1);
}

TEST(StarField, IsDeterministic) {
  const StarField a(1.0), b(1.0);
  ASSERT_EQ(a.stars().size(), b.stars().size());
  for (std::size_t s = 0; s < a.stars().size(); ++s) {
    ASSERT_EQ(a.stars()[s].direction, b.stars()[s].direction);
    ASSERT_EQ(a.stars()[s].flux, b.stars()[s].flux);
  }
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int k = 0; k < 200; ++k) {
    const dvec3 d = glm::normalize(dvec3(normal(rng), normal(rng), normal(rng)));
    EXPECT_EQ(a.radiance(d, 1e-3), b.radiance(d, 1e-3));
  }
  // Through the factory too.
  BackgroundSettings settings;
  settings.type = BackgroundKind::Stars;
  const auto c = makeBackground(settings, "scene.toml");
  const dvec3 nearStar = a.stars()[10].direction;
  EXPECT_EQ(c->radiance(nearStar, 2e-4), a.radiance(nearStar, 2e-4));
  EXPECT_GT(a.radiance(nearStar, 2e-4).y, 0);
}

TEST(StarField, CountScalesWithDensity) {
  const StarField one(1.0), three(3.0);
  const double expected = 9000;  // Poisson: standard deviation ~95
  EXPECT_NEAR(static_cast<double>(one.stars().size()), expected, 400);
  EXPECT_NEAR(static_cast<double>(three.stars().size()), 3 * expected, 700);
  EXPECT_TRUE(StarField(0.0).stars().empty());
  // Spread evenly: the +y hemisphere holds half of them.
  int north = 0;
  for (const Star& s : three.stars()) north += s.direction.y > 0;
  EXPECT_NEAR(north / static_cast<double>(three.stars().size()), 0.5, 0.02);
}

TEST(StarField, MagnitudesFollowTheEuclideanCountLaw) {
  const StarField field(3.0);
  // N(<m) ∝ 10^(0.6 m) - 10^(0.6 m_brightest), truncated at m_faintest.
  auto cumulative = [](double m) {
    return std::pow(10.0, 0.6 * m) - std::pow(10.0, 0.6 * StarField::kBrightestMagnitude);
  };
  const double total = cumulative(StarField::kFaintestMagnitude);
  for (double m : {3.5, 4.5, 5.5}) {
    int brighter = 0;
    for (const Star& s : field.stars()) brighter += s.magnitude < m;
    EXPECT_NEAR(brighter / static_cast<double>(field.stars().size()), cumulative(m) / total, 0.01)
        << m;
  }
  for (const Star& s : field.stars()) {
    ASSERT_GE(s.magnitude, StarField::kBrightestMagnitude);
    ASSERT_LE(s.magnitude, StarField::kFaintestMagnitude);
    ASSERT_NEAR(glm::dot(s.tint, dvec3(0.2126, 0.7152, 0.0722)), 1.0, 1e-12);
  }
}

TEST(StarField, HotStarsAreBlueAndCoolStarsRed) {
  const StarField field(1.0);
  int blue = 0, red = 0;
  for (const Star& s : field.stars()) {
    blue += s.tint.z > s.tint.x;
    red += s.tint.x > s.tint.z;
  }
  EXPECT_GT(blue, 0);
  EXPECT_GT(red, 0);
}

TEST(StarField, OneSpotIntegratesToItsFlux) {
  Star star;
  star.direction = glm::normalize(dvec3(0.2, -0.1, 1));
  star.flux = 2.0;
  star.tint = {1, 1, 1};
  const Frame frame = Frame::fromAxis(star.direction);
  for (double footprint : {0.0, 1e-3, 1e-2}) {
    const double sigma = std::sqrt(StarField::kStarAngularSigma * StarField::kStarAngularSigma +
                                   footprint * footprint);
    const double half = 6 * sigma;
    constexpr int kN = 200;
    const double h = 2 * half / kN;
    double sum = 0;
    for (int a = 0; a < kN; ++a) {
      for (int b = 0; b < kN; ++b) {
        const double u = -half + (a + 0.5) * h, v = -half + (b + 0.5) * h;
        const dvec3 d = glm::normalize(star.direction + u * frame.e1 + v * frame.e2);
        const double dOmega = h * h / std::pow(1 + u * u + v * v, 1.5);
        sum += StarField::starRadiance(star, d, footprint).x * dOmega;
      }
    }
    EXPECT_NEAR(sum / star.flux, 1.0, 1e-3) << footprint;
  }
  // A fixed angular size: the spot's half-maximum radius does not depend on anything else.
  const dvec3 atSigma = glm::normalize(star.direction + StarField::kStarAngularSigma * frame.e1);
  EXPECT_NEAR(StarField::starRadiance(star, atSigma, 0).x /
                  StarField::starRadiance(star, star.direction, 0).x,
              std::exp(-0.5), 1e-4);
}

TEST(StarField, LookupFindsEveryStarInReach) {
  const StarField field(2.0);
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  std::uniform_int_distribution<std::size_t> pick(0, field.stars().size() - 1);
  const double footprints[] = {0.0, 3e-4, 3e-3, 2e-2};
  int checked = 0;
  for (int k = 0; k < 120; ++k) {
    // Near a random star, and near cube edges and corners where cells change faces.
    dvec3 d =
        field.stars()[pick(rng)].direction + 1e-3 * dvec3(normal(rng), normal(rng), normal(rng));
    if (k % 3 == 1) d = dvec3(1, 1, 0.2 * normal(rng));
    if (k % 3 == 2) d = dvec3(1, -1, 1) + 0.02 * dvec3(normal(rng), normal(rng), normal(rng));
    d = glm::normalize(d);
    const double footprint = footprints[k % 4];
    dvec3 brute(0);
    for (const Star& s : field.stars()) brute += StarField::starRadiance(s, d, footprint);
    const dvec3 fast = field.radiance(d, footprint);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(fast[c], brute[c], 1e-12 * (1 + brute[c])) << k;
    checked += brute.y > 0;
  }
  EXPECT_GT(checked, 20);
}

TEST(StarField, ConcurrentLookupsAgreeWithSerialOnes) {
  const StarField field(2.0);
  constexpr int kCount = 4000;
  const int stars = static_cast<int>(field.stars().size());
  auto direction = [&](int k) {
    return glm::normalize(field.stars()[k % stars].direction + dvec3(1e-4 * (k % 5)));
  };
  auto footprint = [](int k) { return 1e-4 * (k % 11); };
  std::vector<dvec3> serial(kCount), parallel(kCount);
  for (int k = 0; k < kCount; ++k) serial[k] = field.radiance(direction(k), footprint(k));
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int k = t; k < kCount; k += 4) parallel[k] = field.radiance(direction(k), footprint(k));
    });
  }
  for (auto& th : threads) th.join();
  for (int k = 0; k < kCount; ++k) ASSERT_EQ(parallel[k], serial[k]) << k;
}

// Flux of a patch of sky: Σ W L dΩ over a square patch (gnomonic, 24 degrees across,
// about `centre`) sampled on n × n pixels whose footprint is their angular half-width.
// W is a smooth window (a Gaussian of 3.5 degrees, 0.3% at the patch's edges): with a hard
// edge the flux of a star on the edge would depend on how much its blurred spot spills
// across, which is not a property of the sky; with a smooth window it does not (to
// order footprint² / window², 0.5% here).
constexpr double kWindowSigma = 3.5 * kPi / 180;

double window(const dvec3& d, const dvec3& centre) {
  const double angle = 2 * std::asin(std::min(1.0, glm::length(d - centre) / 2));
  return std::exp(-0.5 * angle * angle / (kWindowSigma * kWindowSigma));
}

double patchFlux(const Background& sky, const dvec3& centre, int n) {
  const Frame frame = Frame::fromAxis(centre);
  const double half = std::tan(12.0 * kPi / 180);
  const double h = 2 * half / n;
  double flux = 0;
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      const double u = -half + (a + 0.5) * h, v = -half + (b + 0.5) * h;
      const double r2 = 1 + u * u + v * v;
      const dvec3 d = glm::normalize(centre + u * frame.e1 + v * frame.e2);
      const double footprint = 0.5 * h / r2;
      const double luminance = glm::dot(sky.radiance(d, footprint), dvec3(0.2126, 0.7152, 0.0722));
      flux += window(d, centre) * luminance * h * h / std::pow(r2, 1.5);
    }
  }
  return flux;
}

TEST(StarField, FluxOfAPatchIsTheSameAtAnyResolution) {
  const StarField field(3.0);
  for (const dvec3& centre :
       {glm::normalize(dvec3(0.3, 0.2, 1)), glm::normalize(dvec3(-1, 0.9, -0.8))}) {
    const double coarse = patchFlux(field, centre, 48);  // pixels of 0.5 degrees
    const double fine =
        patchFlux(field, centre, 480);  // pixels of 0.05 degrees: footprints 10x apart
    // What the stars carry, weighted by the window at their centres.
    double stars = 0;
    for (const Star& s : field.stars()) stars += s.flux * window(s.direction, centre);
    ASSERT_GT(stars, 0);
    EXPECT_NEAR(coarse / fine, 1.0, 0.02);
    EXPECT_NEAR(fine / stars, 1.0, 0.02);
    EXPECT_NEAR(coarse / stars, 1.0, 0.02);
  }
}

}  // namespace
}  // namespace bendray
