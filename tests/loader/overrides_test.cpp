// `--set section.key=value` overrides: applied to the TOML before validation, so they
// get the same checks; errors about them name "--set" and the key.
#include "loader/scene_loader.h"

#include "../scene/scene_test_util.h"

#include <string>
#include <vector>

namespace bendray {
namespace {

using test::expectInputError;

constexpr const char* kScene = R"([render]
width = 640

[spacetime]
model = "kerr"

[[spacetime.masses]]
mass = 1

[[spacetime.masses]]
position = [20, 0, 0]
mass = 0.5

[[objects]]
type = "sphere"
center = [0, 0, 10]
radius = 1

[[objects]]
type = "plane"
point = [0, -5, 0]
)";

Scene withOverrides(const std::vector<std::string>& overrides) {
  return parseScene(kScene, "scene.toml", overrides);
}

TEST(Overrides, Number) {
  const Scene s = withOverrides({"render.width=800", "camera.fov = 25.5"});
  EXPECT_EQ(s.render.width, 800);
  EXPECT_EQ(s.camera.fov, 25.5);
  EXPECT_EQ(s.render.height, 360);  // untouched keys keep their values
}

TEST(Overrides, BareWordIsAStringAndMissingSectionsAreCreated) {
  // The scene has no [integrator] and no [background].
  const Scene s = withOverrides({"integrator.method=rk4", "background.type=\"stars\""});
  EXPECT_EQ(s.integrator.method, IntegratorKind::Rk4);
  EXPECT_EQ(s.background.type, BackgroundKind::Stars);
}

TEST(Overrides, Array) {
  const Scene s = withOverrides({"camera.position=[0, 5, -50]", "lights=[{position = [1, 2, 3]}]"});
  EXPECT_EQ(s.camera.position, dvec3(0, 5, -50));
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_EQ(s.lights[0].position, dvec3(1, 2, 3));
}

TEST(Overrides, IndexedArrayOfTablesElement) {
  const Scene s = withOverrides({"objects.0.radius=3", "spacetime.masses.1.spin=0.5"});
  EXPECT_EQ(s.objects[0].radius, 3);
  EXPECT_EQ(s.spacetime.masses[1].spin, 0.5);
  EXPECT_EQ(s.spacetime.masses[0].spin, 0);
  // A whole element replaced by an inline table.
  const Scene replaced = withOverrides({"objects.1={type = \"sphere\", center = [0, 0, 20]}"});
  EXPECT_EQ(replaced.objects[1].type, ObjectKind::Sphere);
  EXPECT_EQ(replaced.objects[1].center, dvec3(0, 0, 20));
}

TEST(Overrides, VectorComponent) {
  const Scene s =
      parseScene("[camera]\nposition = [1, 2, -30]\n", "scene.toml", {"camera.position.1=5"});
  EXPECT_EQ(s.camera.position, dvec3(1, 5, -30));
}

TEST(Overrides, LaterOverridesWin) {
  EXPECT_EQ(withOverrides({"render.width=100", "render.width=200"}).render.width, 200);
}

TEST(Overrides, UnknownKeyNamesTheOverride) {
  const InputError e = expectInputError([] { withOverrides({"camera.fvo=30"}); });
  EXPECT_EQ(e.file(), "--set");
  EXPECT_EQ(e.line(), 0);
  EXPECT_EQ(e.key(), "camera.fvo");
  EXPECT_NE(e.detail().find("unknown key in [camera]"), std::string::npos) << e.what();
  EXPECT_NE(e.detail().find("--set camera.fvo=30"), std::string::npos) << e.what();
}

TEST(Overrides, UnknownSectionNamesTheWholeKey) {
  const InputError e = expectInputError([] { withOverrides({"renderer.width=30"}); });
  EXPECT_EQ(e.file(), "--set");
  EXPECT_EQ(e.key(), "renderer.width");
  EXPECT_NE(e.detail().find("unknown key"), std::string::npos) << e.what();
}

TEST(Overrides, UnknownKeyOfAnObjectType) {
  const InputError e = expectInputError([] { withOverrides({"objects.1.radius=2"}); });
  EXPECT_EQ(e.file(), "--set");
  EXPECT_EQ(e.key(), "objects.1.radius");
  EXPECT_NE(e.detail().find("unknown key in a plane object"), std::string::npos) << e.what();
}

TEST(Overrides, ThenValidation) {
  const InputError fov = expectInputError([] { withOverrides({"camera.fov=200"}); });
  EXPECT_EQ(fov.file(), "--set");
  EXPECT_EQ(fov.line(), 0);
  EXPECT_EQ(fov.key(), "camera.fov");
  EXPECT_NE(fov.detail().find("expected a number in (0, 180), found 200"), std::string::npos)
      << fov.what();

  // A bare word where a number belongs.
  const InputError word = expectInputError([] { withOverrides({"objects.0.radius=big"}); });
  EXPECT_EQ(word.key(), "objects.0.radius");
  EXPECT_NE(word.detail().find("found string \"big\""), std::string::npos) << word.what();

  // In a section the override created.
  const InputError device = expectInputError([] { withOverrides({"vulkan.device=-5"}); });
  EXPECT_EQ(device.file(), "--set");
  EXPECT_EQ(device.key(), "vulkan.device");

  // Cross-key checks see overridden values too: the camera moved into the hole.
  const InputError horizon =
      expectInputError([] { withOverrides({"camera.position=[0, 0, -1]"}); });
  EXPECT_EQ(horizon.file(), "--set");
  EXPECT_EQ(horizon.key(), "camera.position");
  EXPECT_NE(horizon.detail().find("inside the horizon"), std::string::npos) << horizon.what();

  // Spin becomes out of range in an indexed element.
  const InputError spin = expectInputError([] { withOverrides({"spacetime.masses.0.spin=1.5"}); });
  EXPECT_EQ(spin.file(), "--set");
  EXPECT_EQ(spin.key(), "spacetime.masses.0.spin");
}

TEST(Overrides, ErrorsInTheFileKeepTheirLines) {
  const InputError e = expectInputError([] {
    parseScene("[camera]\nfov = 10\n\n[render]\nwidth = -4\n", "scene.toml", {"camera.fov=20"});
  });
  EXPECT_EQ(e.file(), "scene.toml");
  EXPECT_EQ(e.line(), 5);
  EXPECT_EQ(e.key(), "render.width");
}

TEST(Overrides, IndexOutOfRange) {
  const InputError e = expectInputError([] { withOverrides({"objects.5.radius=1"}); });
  EXPECT_EQ(e.file(), "--set");
  EXPECT_EQ(e.key(), "objects.5.radius");
  EXPECT_NE(e.detail().find("index 5 out of range: 'objects' has 2 elements"), std::string::npos)
      << e.what();
  const InputError none = expectInputError([] { withOverrides({"lights.0.position=[0, 1, 0]"}); });
  EXPECT_NE(none.detail().find("no array 'lights'"), std::string::npos) << none.what();
}

TEST(Overrides, Malformed) {
  const InputError noEquals = expectInputError([] { withOverrides({"camera.fov"}); });
  EXPECT_EQ(noEquals.file(), "--set");
  EXPECT_EQ(noEquals.key(), "camera.fov");
  EXPECT_NE(noEquals.detail().find("expected section.key=value"), std::string::npos)
      << noEquals.what();
  const InputError emptyPart = expectInputError([] { withOverrides({"camera..fov=3"}); });
  EXPECT_NE(emptyPart.detail().find("no empty key parts"), std::string::npos) << emptyPart.what();
  const InputError intoValue = expectInputError([] { withOverrides({"render.width.x=3"}); });
  EXPECT_EQ(intoValue.key(), "render.width.x");
  EXPECT_NE(intoValue.detail().find("'render.width' is integer 640, not a table"),
            std::string::npos)
      << intoValue.what();
  const InputError badIndex = expectInputError([] { withOverrides({"objects.first.radius=3"}); });
  EXPECT_NE(badIndex.detail().find("expected an element index, found 'first'"), std::string::npos)
      << badIndex.what();
}

}  // namespace
}  // namespace bendray
