// The sky seen by a moving camera (background.doppler, docs/physics.md "Light from
// matter"): a camera boosted through flat space sees a uniform sky brighter ahead and
// dimmer behind by the Doppler factor D = gamma (1 + v cos th) to the fourth power
// ("bolometric"), and a blackbody sky ahead with the chromaticity of a Planck spectrum at
// D T ("blackbody"), checked against the CIE's illuminant A; "none" leaves it as given.
#include "cpu/cpu_renderer.h"

#include <gtest/gtest.h>
#include <shared/cie.h>

#include <algorithm>
#include <cmath>

using namespace bendray;

namespace {

Scene boostedCamera(double v, int width, int height, SkyDoppler doppler) {
  Scene s;
  s.render.width = width;
  s.render.height = height;
  s.spacetime.model = ModelKind::Flat;
  s.background.type = BackgroundKind::Color;
  s.background.color = dvec3(0.2, 0.3, 0.4);
  s.background.doppler = doppler;
  s.camera.position = dvec3(0.0);
  s.camera.lookAt = dvec3(0, 0, 1);
  s.camera.up = dvec3(0, 1, 0);
  s.camera.fov = 150;
  s.camera.observer.velocity = dvec3(0.6 * v, 0, 0.8 * v);
  return s;
}

Film render(const Scene& s) {
  CpuRenderer renderer(s);
  return renderer.render(RenderOptions{.threads = 2, .quiet = true});
}

}  // namespace

// Every pixel of a uniform sky (0.2, 0.3, 0.4) times D^4, D from the static frame's
// direction of the escaped ray (tests/geodesic/moving_camera_test.cpp holds D itself),
// across a 150-degree view at v = 0.6 whose direction of motion is 37 degrees off its axis.
TEST(SkyDoppler, ABoostedCameraSeesAUniformSkyScaledByDToTheFourth) {
  const double v = 0.6, gamma = 1 / std::sqrt(1 - v * v);
  const dvec3 vhat(0.6, 0, 0.8);
  const Film film = render(boostedCamera(v, 15, 11, SkyDoppler::Bolometric));
  double lo = 1e9, hi = 0;
  for (int j = 0; j < film.height(); ++j)
    for (int i = 0; i < film.width(); ++i) {
      ASSERT_EQ(film.at(Aov::Fate, i, j), static_cast<float>(Fate::Escaped));
      const dvec3 escape(film.at(Aov::EscapeX, i, j), film.at(Aov::EscapeY, i, j),
                         film.at(Aov::EscapeZ, i, j));
      const double d = gamma * (1 + v * glm::dot(glm::normalize(escape), vhat));
      lo = std::min(lo, d);
      hi = std::max(hi, d);
      EXPECT_NEAR(film.at(Aov::Redshift, i, j), d, 1e-6 * d) << i << "," << j;
      const double d4 = d * d * d * d;
      EXPECT_NEAR(film.at(Aov::R, i, j), 0.2 * d4, 1e-6 * d4) << i << "," << j;
      EXPECT_NEAR(film.at(Aov::B, i, j), 0.4 * d4, 2e-6 * d4) << i << "," << j;
    }
  EXPECT_GT(hi / lo, 1.9);  // the view spans a wide range of D
  // Without the shift the sky is as given, whatever the camera's motion.
  const Film plain = render(boostedCamera(v, 15, 11, SkyDoppler::None));
  for (int j = 0; j < plain.height(); ++j)
    for (int i = 0; i < plain.width(); ++i) EXPECT_FLOAT_EQ(plain.at(Aov::G, i, j), 0.3f);
}

// A sky of the colour of a blackbody at T seen straight ahead by a camera moving at v is a
// blackbody at D T, D = sqrt((1 + v) / (1 - v)), and straight behind at T / D: with
// T = 2856 K / D (ahead) or 2856 K D (behind) it has the chromaticity of the CIE's
// illuminant A (a Planck spectrum at 2856 K; CIE 015:2004, Table T.1: x = 0.44758,
// y = 0.40745). Linear sRGB back to XYZ with IEC 61966-2-1's matrix, here independently of
// the renderer's.
TEST(SkyDoppler, ABlackbodySkyAheadAndBehindHasTheChromaticityOfItsShiftedTemperature) {
  for (const double v : {0.1, -0.5}) {  // ahead at 0.1 (2583 K), behind at 0.5 (4947 K)
    const double speed = std::abs(v), ahead = v > 0 ? 1.0 : -1.0;
    const double d = std::pow((1 + speed) / (1 - speed), 0.5 * ahead), kelvin = 2856.0 / d;
    Scene s = boostedCamera(speed, 9, 9, SkyDoppler::Blackbody);
    s.camera.lookAt = ahead * dvec3(0.6, 0, 0.8);
    s.background.temperature = kelvin;
    s.background.color = shared::blackbodyColor(kelvin, kelvin);
    const Film film = render(s);
    const double r = film.at(Aov::R, 4, 4), g = film.at(Aov::G, 4, 4), b = film.at(Aov::B, 4, 4);
    EXPECT_NEAR(film.at(Aov::Redshift, 4, 4), d, 1e-6 * d);
    const double x = 0.4124 * r + 0.3576 * g + 0.1805 * b;
    const double y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    const double z = 0.0193 * r + 0.1192 * g + 0.9505 * b;
    EXPECT_NEAR(x / (x + y + z), 0.44758, 3e-4) << "v = " << v;
    EXPECT_NEAR(y / (x + y + z), 0.40745, 3e-4) << "v = " << v;
    // The sky at rest has Y = 1: ahead a hotter blackbody, brighter; behind a cooler one.
    if (v > 0) {
      EXPECT_GT(y, 1.2) << "v = " << v;
    }
    if (v < 0) {
      EXPECT_LT(y, 0.5) << "v = " << v;
    }
  }
}

// background.temperature's range keeps the blackbody's rest colour positive in every
// channel, so the per-channel ratio of skyDopplerShift is defined.
TEST(SkyDoppler, TheRestColourIsPositiveOverTheTemperatureRange) {
  for (double t = kSkyTemperatureMin; t <= kSkyTemperatureMax * 1.0001; t *= 1.25) {
    const dvec3 c = shared::blackbodyColor(t, t);
    EXPECT_GT(std::min({c.x, c.y, c.z}), 1e-3) << t << " K";
  }
}
