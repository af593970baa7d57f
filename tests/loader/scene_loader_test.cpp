// Scene files to Scene: every key reaches its field, defaults hold, and bad input is an
// InputError naming the file, line and key.
#include "loader/scene_loader.h"

#include "../scene/scene_test_util.h"
#include "spacetime/orbits.h"

#include <glm/gtc/matrix_transform.hpp>

#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace bendray {
namespace {

using test::expectInputError;
using test::TempDir;

void expectNear(const dvec3& actual, const dvec3& expected, double tolerance = 1e-12) {
  EXPECT_NEAR(actual.x, expected.x, tolerance);
  EXPECT_NEAR(actual.y, expected.y, tolerance);
  EXPECT_NEAR(actual.z, expected.z, tolerance);
}

dvec3 apply(const dmat4& m, const dvec3& p) { return dvec3(m * dvec4(p, 1.0)); }

TEST(SceneLoader, EmptySectionHasTheDefaults) {
  const Scene s = parseScene("[render]\n", "empty.toml");
  EXPECT_EQ(s.file, std::filesystem::path("empty.toml"));
  EXPECT_EQ(s.render.width, 640);
  EXPECT_EQ(s.render.height, 360);
  EXPECT_EQ(s.render.samples, 1);
  EXPECT_EQ(s.camera.fov, 40);
  expectNear(s.camera.position, {0, 2, -30});
  EXPECT_EQ(s.spacetime.model, ModelKind::Schwarzschild);
  EXPECT_TRUE(s.spacetime.masses.empty());
  EXPECT_EQ(s.integrator.method, IntegratorKind::Dopri5);
  EXPECT_EQ(s.integrator.tolerance, 1e-8);
  EXPECT_EQ(s.background.type, BackgroundKind::Checker);
  EXPECT_EQ(s.vulkan.device, -1);
  // One default diffuse material, no lights, no objects.
  ASSERT_EQ(s.materials.size(), 1u);
  EXPECT_EQ(s.materials[0].type, MaterialKind::Diffuse);
  EXPECT_TRUE(s.lights.empty());
  EXPECT_TRUE(s.objects.empty());
}

TEST(SceneLoader, EveryKeyRoundTrips) {
  TempDir dir;
  dir.write("meshes/cube.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  dir.write("sky.exr", "not read by the loader");
  dir.write("copies.txt",
            "# tx ty tz rx ry rz s\n"
            "1 2 3  0 0 90  2   # a comment after the numbers\n"
            "\n"
            "-1 0 0 0 0 0 0.5\n");
  const std::string text = R"(
[render]
width = 320
height = 200
samples = 4
accuracy = 0.5
max_bounces = 2
seed = 42

[camera]
position = [1, 2, -20]
look_at = [0, 1, 0]
up = [0, 0.5, 0.1]
fov = 55.5

[spacetime]
model = "kerr"

[[spacetime.masses]]
position = [0, 0, 0]
mass = 1.5
spin = 0.9
axis = [0, 2, 0]

[[spacetime.masses]]
position = [10, 0, 0]
mass = 0.5

[integrator]
method = "rk4"
step = 0.1
tolerance = 1e-6
max_steps = 5000
segment_tolerance = 0.01
escape_tolerance = 1e-5

[background]
type = "image"
color = [0.1, 0.2, 0.3]
color2 = [0.4, 0.5, 0.6]
size = 15
density = 2
intensity = 1.5
path = "sky.exr"
rotation = 30

[vulkan]
mode = "uniform"
precision = "fp64"
uniform_step = 0.02
device = 1

[[materials]]
name = "white"
type = "diffuse"
color = [0.9, 0.8, 0.7]

[[materials]]
name = "chrome"
type = "mirror"
color = [1, 1, 1]

[[materials]]
name = "hot"
type = "emissive"
color = [4, 2, 1]
emission = 3

[[lights]]
type = "point"
position = [5, 10, -5]
intensity = 250

[[lights]]
position = [-5, 10, -5]
intensity = [1, 2, 3]

[[objects]]
type = "mesh"
name = "cube"
path = "meshes/cube.obj"
translate = [1, 2, 3]
rotate = [90, 0, 0]
scale = 2
material = "chrome"

[[objects]]
type = "instances"
path = "meshes/cube.obj"
transforms = [ { translate = [0, 0, 5] }, { rotate = [0, 90, 0], scale = [1, 2, 3] } ]
transforms_file = "copies.txt"

[[objects]]
type = "sphere"
center = [0, 0, 30]
radius = 2
mass = 0.3
material = "white"

[[objects]]
type = "disk"
around = 0
outer = 12
shape = "sdf"
thickness = 0.25
material = "hot"

[[objects]]
type = "disk"
around = 2
inner = 3
outer = 4

[[objects]]
type = "plane"
point = [0, -5, 0]
normal = [0, 3, 0]
)";
  const Scene s = parseScene(text, dir.path() / "scene.toml");

  EXPECT_EQ(s.render.width, 320);
  EXPECT_EQ(s.render.height, 200);
  EXPECT_EQ(s.render.samples, 4);
  EXPECT_EQ(s.render.accuracy, 0.5);
  EXPECT_EQ(s.render.maxBounces, 2);
  EXPECT_EQ(s.render.seed, 42u);

  expectNear(s.camera.position, {1, 2, -20});
  expectNear(s.camera.lookAt, {0, 1, 0});
  expectNear(s.camera.up, {0, 0.5, 0.1});
  EXPECT_EQ(s.camera.fov, 55.5);

  EXPECT_EQ(s.spacetime.model, ModelKind::Kerr);
  ASSERT_EQ(s.spacetime.masses.size(), 3u);  // two holes, then the gravitating sphere
  expectNear(s.spacetime.masses[0].position, {0, 0, 0});
  EXPECT_EQ(s.spacetime.masses[0].mass, 1.5);
  EXPECT_EQ(s.spacetime.masses[0].spin, 0.9);
  expectNear(s.spacetime.masses[0].axis, {0, 1, 0});  // normalized
  EXPECT_EQ(s.spacetime.masses[0].object, -1);
  EXPECT_EQ(s.spacetime.masses[0].bodyRadius, 0);
  expectNear(s.spacetime.masses[1].position, {10, 0, 0});
  EXPECT_EQ(s.spacetime.masses[1].spin, 0);
  expectNear(s.spacetime.masses[2].position, {0, 0, 30});
  EXPECT_EQ(s.spacetime.masses[2].mass, 0.3);
  EXPECT_EQ(s.spacetime.masses[2].spin, 0);
  EXPECT_EQ(s.spacetime.masses[2].object, 2);
  EXPECT_EQ(s.spacetime.masses[2].bodyRadius, 2);

  EXPECT_EQ(s.integrator.method, IntegratorKind::Rk4);
  EXPECT_EQ(s.integrator.step, 0.1);
  EXPECT_EQ(s.integrator.tolerance, 1e-6);
  EXPECT_EQ(s.integrator.maxSteps, 5000);
  EXPECT_EQ(s.integrator.segmentTolerance, 0.01);
  EXPECT_EQ(s.integrator.escapeTolerance, 1e-5);

  EXPECT_EQ(s.background.type, BackgroundKind::Image);
  expectNear(s.background.color, {0.1, 0.2, 0.3});
  expectNear(s.background.color2, {0.4, 0.5, 0.6});
  EXPECT_EQ(s.background.checkerSize, 15);
  EXPECT_EQ(s.background.starDensity, 2);
  EXPECT_EQ(s.background.intensity, 1.5);
  EXPECT_EQ(s.background.path, dir.path() / "sky.exr");
  EXPECT_EQ(s.background.rotation, 30);

  EXPECT_EQ(s.vulkan.mode, VulkanMode::Uniform);
  EXPECT_EQ(s.vulkan.precision, VulkanPrecision::Fp64);
  EXPECT_EQ(s.vulkan.uniformStep, 0.02);
  EXPECT_EQ(s.vulkan.device, 1);

  ASSERT_EQ(s.materials.size(), 3u);
  EXPECT_EQ(s.materials[0].name, "white");
  EXPECT_EQ(s.materials[0].type, MaterialKind::Diffuse);
  expectNear(s.materials[0].color, {0.9, 0.8, 0.7});
  EXPECT_EQ(s.materials[1].type, MaterialKind::Mirror);
  EXPECT_EQ(s.materials[2].type, MaterialKind::Emissive);
  expectNear(s.materials[2].color, {4, 2, 1});
  EXPECT_EQ(s.materials[2].emission, 3);

  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_EQ(s.lights[0].type, LightKind::Point);
  expectNear(s.lights[0].position, {5, 10, -5});
  expectNear(s.lights[0].intensity, {250, 250, 250});
  expectNear(s.lights[1].intensity, {1, 2, 3});

  ASSERT_EQ(s.objects.size(), 6u);
  const ObjectSpec& mesh = s.objects[0];
  EXPECT_EQ(mesh.type, ObjectKind::Mesh);
  EXPECT_EQ(mesh.name, "cube");
  EXPECT_EQ(mesh.material, 1);
  EXPECT_EQ(mesh.line, 78);
  EXPECT_EQ(mesh.path, dir.path() / "meshes/cube.obj");
  // T * Rx(90) * S(2): (1, 0, 0) -> (2, 0, 0) + t; (0, 1, 0) -> (0, 0, 2) + t.
  expectNear(apply(mesh.transform, {1, 0, 0}), {3, 2, 3});
  expectNear(apply(mesh.transform, {0, 1, 0}), {1, 2, 5});

  const ObjectSpec& copies = s.objects[1];
  EXPECT_EQ(copies.type, ObjectKind::Instances);
  EXPECT_EQ(copies.material, 0);  // no material: the first
  ASSERT_EQ(copies.instances.size(), 4u);
  expectNear(apply(copies.instances[0], {0, 0, 0}), {0, 0, 5});
  // Ry(90) * S(1, 2, 3): (0, 0, 1) -> (0, 0, 3) -> (3, 0, 0).
  expectNear(apply(copies.instances[1], {0, 0, 1}), {3, 0, 0});
  // From the file: T(1, 2, 3) * Rz(90) * S(2): (1, 0, 0) -> (0, 2, 0) + t.
  expectNear(apply(copies.instances[2], {1, 0, 0}), {1, 4, 3});
  expectNear(apply(copies.instances[3], {2, 0, 0}), {0, 0, 0});

  const ObjectSpec& sphere = s.objects[2];
  EXPECT_EQ(sphere.type, ObjectKind::Sphere);
  expectNear(sphere.center, {0, 0, 30});
  EXPECT_EQ(sphere.radius, 2);
  EXPECT_EQ(sphere.mass, 0.3);
  EXPECT_EQ(sphere.material, 0);

  const ObjectSpec& disk = s.objects[3];
  EXPECT_EQ(disk.type, ObjectKind::Disk);
  EXPECT_EQ(disk.around, 0);
  // Kerr: the prograde ISCO of M = 1.5, a = 0.9 (r = 2.32 M; Bardeen, Press & Teukolsky
  // 1972) at its Kerr-Schild Cartesian radius sqrt(r^2 + a^2), a = 1.35.
  EXPECT_NEAR(disk.inner, std::sqrt(std::pow(1.5 * 2.3208, 2) + 1.35 * 1.35), 2e-3);
  EXPECT_DOUBLE_EQ(disk.inner, iscoCartesianRadius(1.5, 0.9, true));
  EXPECT_EQ(disk.outer, 12);
  EXPECT_EQ(disk.shape, DiskShape::Sdf);
  EXPECT_EQ(disk.thickness, 0.25);
  EXPECT_EQ(disk.material, 2);

  const ObjectSpec& sphereDisk = s.objects[4];  // around the gravitating sphere's mass
  EXPECT_EQ(sphereDisk.around, 2);
  EXPECT_EQ(sphereDisk.inner, 3);
  EXPECT_EQ(sphereDisk.outer, 4);
  EXPECT_EQ(sphereDisk.shape, DiskShape::Thin);

  const ObjectSpec& plane = s.objects[5];
  EXPECT_EQ(plane.type, ObjectKind::Plane);
  expectNear(plane.point, {0, -5, 0});
  expectNear(plane.normal, {0, 1, 0});
}

TEST(SceneLoader, DiskDefaultInnerIsSixMassesUnlessKerr) {
  const std::string disk = R"(
[[spacetime.masses]]
mass = 2
spin = 0.9
[[objects]]
type = "disk"
outer = 40
)";
  // Schwarzschild ignores the spin: ISCO = 6M.
  EXPECT_EQ(parseScene(disk, "s.toml").objects[0].inner, 12.0);
  const Scene kerr = parseScene("[spacetime]\nmodel = \"kerr\"\n" + disk, "k.toml");
  EXPECT_NEAR(kerr.objects[0].inner, std::sqrt(std::pow(2 * 2.3208, 2) + 1.8 * 1.8), 2e-3);
}

TEST(SceneLoader, CameraHorizonUsesSpinOnlyInKerr) {
  // r+ = 2 at spin 0; r+ = 1 + sqrt(1 - 0.81) = 1.436 at spin 0.9.
  const std::string hole =
      "[[spacetime.masses]]\nmass = 1\nspin = 0.9\n[camera]\nposition = [0, 0, -1.8]\n";
  EXPECT_NO_THROW(parseScene("[spacetime]\nmodel = \"kerr\"\n" + hole, "k.toml"));
  EXPECT_NO_THROW(parseScene("[spacetime]\nmodel = \"flat\"\n" + hole, "f.toml"));
  const InputError e = expectInputError([&] { parseScene(hole, "s.toml"); });
  EXPECT_EQ(e.key(), "camera.position");
  EXPECT_EQ(e.line(), 5);
}

TEST(SceneLoader, NegativeMassOnlyWithNewtonian) {
  const std::string white = "[[spacetime.masses]]\nmass = -1\n";
  const Scene s = parseScene("[spacetime]\nmodel = \"newtonian\"\n" + white, "w.toml");
  EXPECT_EQ(s.spacetime.masses[0].mass, -1);
  EXPECT_THROW(parseScene(white, "w.toml"), InputError);
}

TEST(SceneLoader, ObjectsWithoutMaterialsUseTheDefault) {
  const Scene s =
      parseScene("[[objects]]\ntype = \"sphere\"\n[[objects]]\ntype = \"plane\"\n", "m.toml");
  ASSERT_EQ(s.materials.size(), 1u);
  EXPECT_EQ(s.objects[0].material, 0);
  EXPECT_EQ(s.objects[1].material, 0);
  EXPECT_EQ(s.objects[0].line, 1);
  EXPECT_EQ(s.objects[1].line, 3);
}

TEST(SceneLoader, LoadSceneReadsFilesAndResolvesPathsAgainstTheirFolder) {
  TempDir dir;
  dir.write("sub/bunny.ply", "anything");
  const auto file =
      dir.write("sub/scene.toml", "[[objects]]\ntype = \"mesh\"\npath = \"bunny.ply\"\n");
  const Scene s = loadScene(file);
  EXPECT_EQ(s.objects[0].path, dir.path() / "sub/bunny.ply");
  EXPECT_EQ(s.file, file);

  const InputError missing = expectInputError([&] { loadScene(dir.path() / "nope.toml"); });
  EXPECT_EQ(missing.file(), (dir.path() / "nope.toml").string());
  EXPECT_NE(std::string(missing.what()).find("cannot open"), std::string::npos);
}

TEST(SceneLoader, TransformsFileErrorsNameThatFileAndLine) {
  TempDir dir;
  dir.write("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  dir.write("t.txt", "# copies\n0 0 0 0 0 0 1\n1 2 3 4 5 6\n");
  const std::string text =
      "[[objects]]\ntype = \"instances\"\npath = \"m.obj\"\ntransforms_file = \"t.txt\"\n";
  const InputError e = expectInputError([&] { parseScene(text, dir.path() / "s.toml"); });
  EXPECT_EQ(e.file(), (dir.path() / "t.txt").string());
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.key(), "objects.0.transforms_file");
  EXPECT_NE(e.detail().find("expected 7 numbers"), std::string::npos) << e.what();

  dir.write("t.txt", "0 0 0 0 0 0 1\n0 0 0 0 0 0 1e-120\n");
  const InputError singular = expectInputError([&] { parseScene(text, dir.path() / "s.toml"); });
  EXPECT_EQ(singular.line(), 2);
  EXPECT_NE(singular.detail().find("singular"), std::string::npos) << singular.what();

  dir.write("t.txt", "0 0 zero 0 0 0 1\n");
  const InputError word = expectInputError([&] { parseScene(text, dir.path() / "s.toml"); });
  EXPECT_EQ(word.line(), 1);
  EXPECT_NE(word.detail().find("'zero'"), std::string::npos) << word.what();

  dir.write("t.txt", "0 0 0 0 0 0 -2\n");
  const InputError scale = expectInputError([&] { parseScene(text, dir.path() / "s.toml"); });
  EXPECT_NE(scale.detail().find("scale s > 0"), std::string::npos) << scale.what();
}

// --- bad scenes ----------------------------------------------------------------------

struct BadScene {
  const char* name;
  const char* toml;
  int line;
  const char* key;
  const char* message;  // a substring of the message
};

// Files the bad scenes may refer to: they exist, so the error is about something else.
void writeFixtures(const TempDir& dir) {
  dir.write("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
}

const BadScene kBadScenes[] = {
    {"SyntaxError", "[render]\nwidth = = 3\n", 2, "", "TOML syntax error"},
    {"UnknownSection", "[rendr]\nwidth = 3\n", 1, "rendr", "did you mean 'render'"},
    {"UnknownRenderKey", "[render]\nwidht = 3\n", 2, "render.widht", "unknown key in [render]"},
    {"SectionNotATable", "render = 3\n", 1, "render", "expected a table, found integer 3"},
    {"WidthZero", "[render]\nwidth = 0\n", 2, "render.width", "expected an integer >= 1, found 0"},
    {"HeightFloat", "[render]\nheight = 2.5\n", 2, "render.height",
     "expected an integer, found float 2.5"},
    {"SamplesZero", "[render]\n\nsamples = 0\n", 3, "render.samples", ">= 1, found 0"},
    {"AccuracyString", "[render]\naccuracy = \"high\"\n", 2, "render.accuracy",
     "expected a number, found string \"high\""},
    {"SeedNegative", "[render]\nseed = -1\n", 2, "render.seed", ">= 0, found -1"},
    {"FilmTooLarge", "[render]\nwidth = 100000\nheight = 100000\n", 2, "render.width",
     "would need 640000000000 bytes"},
    {"FovTooWide", "[camera]\nfov = 180\n", 2, "camera.fov",
     "expected a number in (0, 180), found 180"},
    {"FovNan", "[camera]\nfov = nan\n", 2, "camera.fov",
     "expected a finite number, found float nan"},
    {"PositionTwoComponents", "[camera]\nposition = [1, 2]\n", 2, "camera.position",
     "expected an array of 3 numbers, found an array of 2 elements"},
    {"PositionInfinite", "[camera]\nposition = [1,\n inf, 2]\n", 3, "camera.position", "finite"},
    {"UpZero", "[camera]\nup = [0, 0, 0]\n", 2, "camera.up", "nonzero vector"},
    {"LookAtIsPosition", "[camera]\nposition = [1, 2, 3]\nlook_at = [1, 2, 3]\n", 3,
     "camera.look_at", "different from position"},
    {"UpAlongForward", "[camera]\nposition = [0, 0, -10]\nlook_at = [0, 0, 0]\nup = [0, 0, 2]\n", 4,
     "camera.up", "not parallel"},
    {"CameraInHorizon", "[camera]\nposition = [0, 0, -1.5]\n[[spacetime.masses]]\nmass = 1\n", 2,
     "camera.position", "inside the horizon of spacetime.masses.0"},
    // a = 0.9 on the equator at |x| = 1.6: the Kerr-Schild radius r = 1.32 is inside
    // r+ = 1.44 although |x - c| is not (no static observer or ZAMO exists there).
    {"CameraInKerrHorizonOffAxis",
     "[camera]\nposition = [1.6, 0, 0]\nlook_at = [0, 0, 9]\n[spacetime]\nmodel = \"kerr\"\n"
     "[[spacetime.masses]]\nmass = 1\nspin = 0.9\n",
     2, "camera.position", "r = 1.32288 <= r+ = 1.43589"},
    // The spin axis along x puts (0, 1.6, 0) on the equator: inside too.
    {"CameraInTiltedKerrHorizon",
     "[camera]\nposition = [0, 1.6, 0]\nlook_at = [0, 0, 9]\n[spacetime]\nmodel = \"kerr\"\n"
     "[[spacetime.masses]]\nmass = 1\nspin = 0.9\naxis = [1, 0, 0]\n",
     2, "camera.position", "inside the horizon"},
    {"EmptyFile", "", 1, "", "the scene file is empty"},
    {"OnlyComments", "# a scene\n\n   # nothing else\n", 1, "", "the scene file is empty"},
    {"CameraInSphere", "[camera]\nposition = [0, 0, 0.5]\n[[objects]]\ntype = \"sphere\"\n", 2,
     "camera.position", "inside sphere objects.0"},
    {"ModelUnknown", "[spacetime]\nmodel = \"einstein\"\n", 2, "spacetime.model",
     "expected one of \"flat\", \"newtonian\", \"schwarzschild\", \"kerr\", \"auto\", found string \"einstein\""},
    {"SpinOne", "[spacetime]\nmodel = \"kerr\"\n[[spacetime.masses]]\nspin = 1.0\n", 4,
     "spacetime.masses.0.spin", "in [0, 1), found 1"},
    {"MassZero", "[[spacetime.masses]]\nmass = 0\n", 2, "spacetime.masses.0.mass", "nonzero mass"},
    {"NegativeMassNotNewtonian",
     "[[spacetime.masses]]\nposition = [0, 0, 9]\n\n[[spacetime.masses]]\nmass = -1\n", 5,
     "spacetime.masses.1.mass", "needs spacetime.model = \"newtonian\""},
    {"AxisZero", "[[spacetime.masses]]\naxis = [0, 0, 0]\n", 2, "spacetime.masses.0.axis",
     "nonzero"},
    {"MassUnknownKey", "[[spacetime.masses]]\nspn = 0.5\n", 2, "spacetime.masses.0.spn",
     "did you mean 'spin'"},
    {"MassesNotTables", "[spacetime]\nmasses = 3\n", 2, "spacetime.masses",
     "expected an array of tables"},
    {"MethodUnknown", "[integrator]\nmethod = \"rk45\"\n", 2, "integrator.method",
     "found string \"rk45\""},
    {"StepZero", "[integrator]\nstep = 0\n", 2, "integrator.step", "in (0, 1], found 0"},
    {"StepAboveOne", "[integrator]\nstep = 1.5\n", 2, "integrator.step", "in (0, 1], found 1.5"},
    {"ToleranceOne", "[integrator]\ntolerance = 1\n", 2, "integrator.tolerance",
     "in (0, 1), found 1"},
    {"MaxStepsZero", "[integrator]\nmax_steps = 0\n", 2, "integrator.max_steps", ">= 1, found 0"},
    {"EscapeToleranceNegative", "[integrator]\nescape_tolerance = -1e-7\n", 2,
     "integrator.escape_tolerance", "in (0, 1)"},
    {"BackgroundTypeUnknown", "[background]\ntype = \"sky\"\n", 2, "background.type",
     "\"checker\""},
    {"BackgroundImageWithoutPath", "[background]\ntype = \"image\"\n", 1, "background.path",
     "needs a path"},
    {"BackgroundImageMissing", "[background]\ntype = \"image\"\npath = \"nope.exr\"\n", 3,
     "background.path", "background image not found"},
    {"CheckerSizeNegative", "[background]\nsize = -10\n", 2, "background.size", "in (0, 180]"},
    {"BackgroundColorNegative", "[background]\ncolor = [0, -1, 0]\n", 2, "background.color",
     "expected components >= 0, found -1 as element 1"},
    {"VulkanPrecision", "[vulkan]\nprecision = \"fp16\"\n", 2, "vulkan.precision", "\"fp64\""},
    {"VulkanDevice", "[vulkan]\ndevice = -2\n", 2, "vulkan.device", "found -2"},
    {"MaterialWithoutName", "[[materials]]\ntype = \"mirror\"\n", 1, "materials.0.name",
     "needs a name"},
    {"MaterialDuplicate", "[[materials]]\nname = \"a\"\n[[materials]]\nname = \"a\"\n", 4,
     "materials.1.name", "duplicate material name \"a\""},
    {"DiffuseAlbedoAboveOne", "[[materials]]\nname = \"a\"\ncolor = [1.5, 0, 0]\n", 3,
     "materials.0.color", "in [0, 1]"},
    {"MaterialTypeUnknown", "[[materials]]\nname = \"a\"\ntype = \"glass\"\n", 3,
     "materials.0.type", "\"mirror\""},
    {"LightIntensityNegative", "[[lights]]\nintensity = -5\n", 2, "lights.0.intensity",
     ">= 0, found -5"},
    {"LightTypeUnknown", "[[lights]]\ntype = \"spot\"\n", 2, "lights.0.type", "\"point\""},
    {"LightUnknownKey", "[[lights]]\ncolor = [1, 1, 1]\n", 2, "lights.0.color",
     "unknown key in [[lights]]"},
    {"ObjectsNotAnArray", "objects = 3\n", 1, "objects",
     "expected an array of tables ([[objects]])"},
    {"ObjectWithoutType", "[[objects]]\nradius = 2\n", 1, "objects.0.type", "missing"},
    {"ObjectTypeNotString", "[[objects]]\ntype = 3\n", 2, "objects.0.type", "found integer 3"},
    {"ObjectTypeUnknown", "[[objects]]\ntype = \"cube\"\n", 2, "objects.0.type", "\"sphere\""},
    {"SphereHasNoNormal", "[[objects]]\ntype = \"sphere\"\nnormal = [0, 1, 0]\n", 3,
     "objects.0.normal", "unknown key in a sphere object"},
    {"UnknownMaterial",
     "[[materials]]\nname = \"white\"\n[[objects]]\ntype = \"plane\"\nmaterial = \"red\"\n", 5,
     "objects.0.material", "unknown material \"red\"; the scene defines \"white\""},
    {"SphereRadiusNegative", "[[objects]]\ntype = \"sphere\"\nradius = -1\n", 3, "objects.0.radius",
     "> 0, found -1"},
    {"SphereTooCompact",
     "[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 10]\nradius = 1\nmass = 0.5\n", 5,
     "objects.0.mass", "radius > 2 * mass"},
    {"SphereMassNegative", "[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 10]\nmass = -0.1\n", 4,
     "objects.0.mass", ">= 0"},
    {"DiskWithoutMasses", "[[objects]]\ntype = \"disk\"\n", 1, "objects.0.around", "has none"},
    {"DiskAroundOutOfRange", "[[spacetime.masses]]\n[[objects]]\ntype = \"disk\"\naround = 1\n", 4,
     "objects.0.around", "in [0, 0], found 1"},
    {"DiskInnerAboveOuter",
     "[[spacetime.masses]]\n[[objects]]\ntype = \"disk\"\ninner = 8\nouter = 7\n", 4,
     "objects.0.inner", "inner < outer"},
    {"DiskInnerNegative", "[[spacetime.masses]]\n[[objects]]\ntype = \"disk\"\ninner = -1\n", 4,
     "objects.0.inner", ">= 0, found -1"},
    {"DiskOuterInsideIsco", "[[spacetime.masses]]\n[[objects]]\ntype = \"disk\"\nouter = 5\n", 4,
     "objects.0.outer", "prograde ISCO"},
    {"DiskShapeUnknown", "[[spacetime.masses]]\n[[objects]]\ntype = \"disk\"\nshape = \"thick\"\n",
     4, "objects.0.shape", "\"sdf\""},
    {"DiskThicknessZero", "[[spacetime.masses]]\n[[objects]]\ntype = \"disk\"\nthickness = 0\n", 4,
     "objects.0.thickness", "> 0"},
    {"PlaneNormalZero", "[[objects]]\ntype = \"plane\"\nnormal = [0, 0, 0]\n", 3,
     "objects.0.normal", "nonzero"},
    {"MeshWithoutPath", "[[objects]]\ntype = \"mesh\"\n", 1, "objects.0.path", "needs the path"},
    {"MeshFileMissing", "[[objects]]\ntype = \"mesh\"\npath = \"nope.obj\"\n", 3, "objects.0.path",
     "mesh file not found"},
    {"MeshPathEmpty", "[[objects]]\ntype = \"mesh\"\npath = \"\"\n", 3, "objects.0.path",
     "empty string"},
    {"MeshScaleZero", "[[objects]]\ntype = \"mesh\"\npath = \"tri.obj\"\nscale = 0\n", 4,
     "objects.0.scale", "> 0, found 0"},
    {"MeshScaleVectorNegative",
     "[[objects]]\ntype = \"mesh\"\npath = \"tri.obj\"\nscale = [1, -1, 1]\n", 4, "objects.0.scale",
     "> 0"},
    {"MeshScaleUnderflows", "[[objects]]\ntype = \"mesh\"\npath = \"tri.obj\"\nscale = 1e-120\n", 4,
     "objects.0.scale", "singular in double precision"},
    {"InstanceScaleUnderflows",
     "[[objects]]\ntype = \"instances\"\npath = \"tri.obj\"\ntransforms = [{ scale = [1, 1e-200, 1e-200] }]\n",
     4, "objects.0.transforms.0.scale", "singular in double precision"},
    {"MeshRotateString", "[[objects]]\ntype = \"mesh\"\npath = \"tri.obj\"\nrotate = \"x\"\n", 4,
     "objects.0.rotate", "expected an array of 3 numbers, found string \"x\""},
    {"InstancesWithoutTransforms", "[[objects]]\ntype = \"instances\"\npath = \"tri.obj\"\n", 1,
     "objects.0.transforms", "needs transforms"},
    {"InstancesTransformUnknownKey",
     "[[objects]]\ntype = \"instances\"\npath = \"tri.obj\"\ntransforms = [{ translat = [1, 0, 0] }]\n",
     4, "objects.0.transforms.0.translat", "did you mean 'translate'"},
    {"InstancesFileMissing",
     "[[objects]]\ntype = \"instances\"\npath = \"tri.obj\"\ntransforms_file = \"t.txt\"\n", 4,
     "objects.0.transforms_file", "transforms file not found"},
    {"SecondObjectLine",
     "[[objects]]\ntype = \"plane\"\n\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 9]\nradius = \"big\"\n",
     7, "objects.1.radius", "expected a number, found string \"big\""},
};

// On the spin axis (+y by default) the Kerr-Schild radius is |x|: at 1.6 the camera is outside
// r+ = 1.44 and the loader must not refuse it (a radius test stricter than r would).
TEST(SceneLoader, CameraOutsideKerrHorizonOnTheAxisLoads) {
  const Scene s = parseScene(
      "[camera]\nposition = [0, 1.6, 0]\nlook_at = [9, 0, 0]\n[spacetime]\nmodel = \"kerr\"\n"
      "[[spacetime.masses]]\nmass = 1\nspin = 0.9\n",
      "axis.toml");
  EXPECT_EQ(s.camera.position, dvec3(0, 1.6, 0));
}

class BadSceneTest : public ::testing::TestWithParam<BadScene> {};

TEST_P(BadSceneTest, NamesFileLineKeyAndProblem) {
  const BadScene& bad = GetParam();
  TempDir dir;
  writeFixtures(dir);
  const std::filesystem::path file = dir.path() / "bad.toml";
  const InputError e = expectInputError([&] { parseScene(bad.toml, file); });
  EXPECT_EQ(e.file(), file.string()) << e.what();
  EXPECT_EQ(e.line(), bad.line) << e.what();
  EXPECT_EQ(e.key(), bad.key) << e.what();
  EXPECT_NE(e.detail().find(bad.message), std::string::npos)
      << "message \"" << e.detail() << "\" lacks \"" << bad.message << "\"";
  // The formatted message leads with the place, so a user can jump to it.
  EXPECT_EQ(std::string(e.what()).rfind(
                file.string() + (bad.line > 0 ? ":" + std::to_string(bad.line) : ""), 0),
            0u)
      << e.what();
}

INSTANTIATE_TEST_SUITE_P(Scenes, BadSceneTest, ::testing::ValuesIn(kBadScenes),
                         [](const ::testing::TestParamInfo<BadScene>& param) {
                           return std::string(param.param.name);
                         });

TEST(BadScenes, AtLeastThirty) { EXPECT_GE(std::size(kBadScenes), 30u); }

}  // namespace
}  // namespace bendray

namespace bendray {
namespace {

TEST(DemoScene, LoadsAsDescribed) {
  const Scene s = loadScene(std::filesystem::path(BENDRAY_SOURCE_DIR) / "scenes/demo.toml");
  EXPECT_EQ(s.render.width, 480);
  EXPECT_EQ(s.render.height, 270);
  EXPECT_EQ(s.spacetime.model, ModelKind::Schwarzschild);
  ASSERT_EQ(s.spacetime.masses.size(), 1u);
  EXPECT_EQ(s.spacetime.masses[0].mass, 1);
  EXPECT_EQ(s.integrator.method, IntegratorKind::Dopri5);
  EXPECT_EQ(s.background.type, BackgroundKind::Checker);
  EXPECT_EQ(s.camera.position, dvec3(0, 3, -30));
  ASSERT_EQ(s.objects.size(), 3u);
  EXPECT_EQ(s.objects[0].type, ObjectKind::Disk);
  EXPECT_EQ(s.objects[0].inner, 6);  // the Schwarzschild ISCO
  EXPECT_EQ(s.objects[0].outer, 15);
  EXPECT_EQ(s.objects[1].type, ObjectKind::Sphere);
  EXPECT_EQ(s.lights.size(), 1u);
}

}  // namespace
}  // namespace bendray

namespace bendray {
namespace {

// The self-contained example at the end of docs/scenes.md must stay a valid scene.
TEST(SceneDocs, CompleteExampleParses) {
  std::ifstream in(std::filesystem::path(BENDRAY_SOURCE_DIR) / "docs/scenes.md");
  ASSERT_TRUE(in);
  const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t section = doc.find("## A complete scene");
  ASSERT_NE(section, std::string::npos);
  const std::size_t begin = doc.find("```toml\n", section);
  ASSERT_NE(begin, std::string::npos);
  const std::size_t end = doc.find("```", begin + 8);
  ASSERT_NE(end, std::string::npos);
  const Scene s = parseScene(doc.substr(begin + 8, end - begin - 8), "docs/scenes.md");
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects[0].inner, 6);
  EXPECT_EQ(s.materials[0].name, "hot");
}

TEST(SceneLoader, EmittersOfMatterReadTheirKeys) {
  const Scene s = parseScene(R"([spacetime]
model = "kerr"
[[spacetime.masses]]
mass = 1
spin = 0.9
[[materials]]
name = "pt"
type = "page_thorne"
emission = 3
[[materials]]
name = "bb"
type = "blackbody"
peak_temperature = 6000
temperature = 4000
[[objects]]
type = "disk"
material = "pt"
orbit = "retrograde"
[[objects]]
type = "sphere"
center = [0, 0, 30]
material = "bb"
)",
                             "m.toml");
  EXPECT_EQ(s.materials[0].type, MaterialKind::PageThorne);
  EXPECT_EQ(s.materials[0].color, dvec3(1.0));  // white unless tinted
  EXPECT_EQ(s.materials[0].emission, 3.0);
  EXPECT_EQ(s.materials[1].type, MaterialKind::Blackbody);
  EXPECT_EQ(s.materials[1].peakTemperature, 6000.0);
  EXPECT_EQ(s.materials[1].temperature, 4000.0);
  EXPECT_FALSE(s.objects[0].prograde);
  // A retrograde disk starts at the retrograde ISCO (8.717 M at a = 0.9).
  EXPECT_NEAR(s.objects[0].inner, std::sqrt(8.7173 * 8.7173 + 0.81), 1e-3);
}

TEST(SceneLoader, EmittersOfMatterOnTheWrongObjectsAreErrorsWithTheirLine) {
  const std::string hole = "[[spacetime.masses]]\nmass = 1\n";
  const auto error = [&](const std::string& text) {
    return expectInputError([&] { parseScene(hole + text, "e.toml"); });
  };
  // Page-Thorne emission belongs to a disk.
  InputError e = error(
      "[[materials]]\nname = \"pt\"\ntype = \"page_thorne\"\n[[objects]]\ntype = \"sphere\"\n"
      "center = [0, 0, 20]\nmaterial = \"pt\"\n");
  EXPECT_EQ(e.key(), "objects.0.material");
  EXPECT_EQ(e.line(), 9);
  // A blackbody sphere needs temperature; a blackbody disk peak_temperature.
  e = error(
      "[[materials]]\nname = \"bb\"\ntype = \"blackbody\"\npeak_temperature = 5000\n"
      "[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 20]\nmaterial = \"bb\"\n");
  EXPECT_EQ(e.key(), "objects.0.material");
  e = error(
      "[[materials]]\nname = \"bb\"\ntype = \"blackbody\"\ntemperature = 5000\n"
      "[[objects]]\ntype = \"disk\"\nmaterial = \"bb\"\n");
  EXPECT_EQ(e.key(), "objects.0.material");
  // A blackbody needs a temperature at all; only a blackbody has one; kelvin are > 0.
  e = error("[[materials]]\nname = \"bb\"\ntype = \"blackbody\"\n");
  EXPECT_EQ(e.key(), "materials.0.type");
  EXPECT_EQ(e.line(), 5);
  e = error("[[materials]]\nname = \"e\"\ntype = \"emissive\"\ntemperature = 3000\n");
  EXPECT_EQ(e.key(), "materials.0.temperature");
  EXPECT_EQ(e.line(), 6);
  e = error("[[materials]]\nname = \"bb\"\ntype = \"blackbody\"\ntemperature = -3\n");
  EXPECT_EQ(e.key(), "materials.0.temperature");
  e = error("[[objects]]\ntype = \"disk\"\norbit = \"sideways\"\n");
  EXPECT_EQ(e.key(), "objects.0.orbit");
  EXPECT_EQ(e.line(), 5);
}

TEST(SceneLoader, TheSkysDopplerShiftReadsItsKeysAndRefusesBadOnes) {
  const Scene s = parseScene(
      "[background]\ntype = \"stars\"\ndoppler = \"blackbody\"\ntemperature = 4000\n", "d.toml");
  EXPECT_EQ(s.background.doppler, SkyDoppler::Blackbody);
  EXPECT_EQ(s.background.temperature, 4000.0);
  EXPECT_EQ(parseScene("[render]\n", "d.toml").background.doppler, SkyDoppler::None);
  InputError e =
      expectInputError([] { parseScene("[background]\ndoppler = \"relativistic\"\n", "d.toml"); });
  EXPECT_EQ(e.key(), "background.doppler");
  EXPECT_EQ(e.line(), 2);
  e = expectInputError([] { parseScene("[background]\ntemperature = 900\n", "d.toml"); });
  EXPECT_EQ(e.key(), "background.temperature");
  EXPECT_NE(std::string(e.what()).find("2500"), std::string::npos) << e.what();
}

}  // namespace
}  // namespace bendray
