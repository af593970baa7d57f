// The camera's observer keys and the [display] table: values reach the scene, and a
// scene whose observer cannot exist is refused with its file, line, key and reason.
#include "loader/scene_loader.h"

#include "../scene/scene_test_util.h"

#include <gtest/gtest.h>

#include <string>

namespace bendray {
namespace {

using test::expectInputError;

// A Kerr hole (a = 0.9, axis +y: the equator is the plane y = 0); the camera's own keys
// start on line 8.
std::string kerrScene(const std::string& camera, const std::string& model = "kerr") {
  return "[spacetime]\nmodel = \"" + model +
         "\"\n[[spacetime.masses]]\nmass = 1\nspin = 0.9\n"
         "[camera]\nlook_at = [0, 0, 0]\n" +
         camera;
}

void expectRefused(const std::string& text, const std::string& key, int line,
                   const std::string& reason) {
  const InputError e = expectInputError([&] { parseScene(text, "obs.toml"); });
  EXPECT_EQ(e.file(), "obs.toml");
  EXPECT_EQ(e.key(), key) << e.what();
  EXPECT_EQ(e.line(), line) << e.what();
  EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
}

}  // namespace

TEST(ObserverKeys, ValuesReachTheScene) {
  const Scene s = parseScene(kerrScene("position = [0, 0, -10]\nobserver = \"circular\"\n"
                                       "orbit = \"retrograde\"\nvelocity = [0.1, 0, -0.2]\n"),
                             "obs.toml");
  EXPECT_EQ(s.camera.observer.kind, ObserverKind::Circular);
  EXPECT_TRUE(s.camera.observer.explicitKind);
  EXPECT_TRUE(s.camera.observer.retrograde);
  EXPECT_EQ(s.camera.observer.velocity, dvec3(0.1, 0, -0.2));
  const Scene f = parseScene(
      kerrScene("position = [0, 3, -10]\nobserver = \"infall\"\ninfall_from = 40\n"), "obs.toml");
  EXPECT_EQ(f.camera.observer.kind, ObserverKind::Infall);
  EXPECT_EQ(f.camera.observer.infallFrom, 40);
  const Scene d = parseScene("[render]\n", "d.toml");
  EXPECT_EQ(d.camera.observer.kind, ObserverKind::Static);
  EXPECT_FALSE(d.camera.observer.explicitKind);
  EXPECT_TRUE(d.display.autoExposure);
  EXPECT_EQ(d.display.tonemap, ToneCurve::Aces);
}

TEST(ObserverKeys, ImpossibleObserversAreRefusedWithTheReason) {
  // Equatorial ergosurface at r = 2; sqrt(1.8^2 + 0.81) = 2.0125 is r = 1.8.
  expectRefused(kerrScene("position = [0, 0, -2.0124611797498106]\nobserver = \"static\"\n"),
                "camera.observer", 9, "inside the ergosphere");
  EXPECT_NO_THROW(parseScene(
      kerrScene("position = [0, 0, -2.0124611797498106]\nobserver = \"zamo\"\n"), "obs.toml"));
  // Retrograde photon orbit of a = 0.9 at r = 3.91: a retrograde orbit at r = 3 is refused.
  expectRefused(kerrScene("position = [0, 0, -3.1320919526731650]\nobserver = \"circular\"\n"
                          "orbit = \"retrograde\"\n"),
                "camera.observer", 9, "inside the photon orbit");
  EXPECT_NO_THROW(parseScene(
      kerrScene("position = [0, 0, -3.1320919526731650]\nobserver = \"circular\"\n"), "obs.toml"));
  expectRefused(kerrScene("position = [0, 1, -10]\nobserver = \"circular\"\n"), "camera.position",
                8, "equatorial plane");
  expectRefused(kerrScene("position = [0, 0, -10]\nvelocity = [0.6, 0.8, 0]\n"), "camera.velocity",
                9, "|velocity| < 1");
  expectRefused(kerrScene("position = [0, 0, -10]\nvelocity = [1, 0, 0]\n"), "camera.velocity", 9,
                "");
  expectRefused(kerrScene("position = [0, 0, -10]\nobserver = \"infall\"\ninfall_from = 8\n"),
                "camera.infall_from", 10, "above the camera");
  expectRefused(kerrScene("position = [0, 0, -10]\norbit = \"prograde\"\n"), "camera.orbit", 9,
                "circular");
  expectRefused(kerrScene("position = [0, 0, -10]\nobserver = \"zamo\"\n", "newtonian"),
                "camera.observer", 9, "newtonian");
  expectRefused("[spacetime]\nmodel = \"flat\"\n[camera]\nobserver = \"infall\"\n",
                "camera.observer", 4, "moves about a mass");
  expectRefused(
      "[[spacetime.masses]]\nmass = 1\n[[spacetime.masses]]\nmass = 1\nposition = [5, 0, 0]\n"
      "[camera]\nobserver = \"zamo\"\n",
      "camera.observer", 7, "single mass");
}

TEST(DisplayKeys, ExposureTonemapAndKey) {
  const Scene s =
      parseScene("[display]\nexposure = -1.5\ntonemap = \"reinhard\"\n", "display.toml");
  EXPECT_FALSE(s.display.autoExposure);
  EXPECT_EQ(s.display.exposure, -1.5);
  EXPECT_EQ(s.display.tonemap, ToneCurve::Reinhard);
  const Scene a = parseScene("[display]\nexposure = \"auto\"\nkey = 0.3\n", "display.toml");
  EXPECT_TRUE(a.display.autoExposure);
  EXPECT_EQ(a.display.key, 0.3);
  expectRefused("[display]\nexposure = \"bright\"\n", "display.exposure", 2, "\"auto\"");
  expectRefused("[display]\nexposure = 1\nkey = 0.2\n", "display.key", 3, "auto");
  expectRefused("[display]\ntonemap = \"hable\"\n", "display.tonemap", 2, "reinhard");
}

}  // namespace bendray
