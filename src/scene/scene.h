// The in-memory scene: what a scene file (docs/scenes.md) describes, with every value
// checked and every path resolved. Both renderers read only this.
#pragma once

#include "core/math.h"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace bendray {

struct RenderSettings {
  int width = 640;
  int height = 360;
  int samples = 1;         // rays per pixel, jittered when > 1
  double accuracy = 0.25;  // target error of escape directions and hit points, pixels
  int maxBounces = 4;      // mirror bounces
  std::uint64_t seed = 0;  // jitter seed (output is deterministic for a given seed)
};

// Who carries the camera (docs/conventions.md "Moving observers"): the observer at the
// camera's position, then boosted by `velocity`, measured in that observer's frame along
// the world axes.
enum class ObserverKind { Static, Zamo, Circular, Infall };

struct ObserverSettings {
  ObserverKind kind = ObserverKind::Static;
  bool explicitKind = false;  // `observer` was given (a default static observer inside an
                              // ergoregion falls back to the zero-angular-momentum one)
  bool retrograde = false;    // circular: against the spin (about -axis when spin is 0)
  double infallFrom = 0;      // infall: starting radius (Boyer-Lindquist); 0 = infinity
  dvec3 velocity{0.0};        // 3-velocity relative to the observer, |v| < 1
};

struct CameraSettings {
  dvec3 position{0, 2, -30};
  dvec3 lookAt{0, 0, 0};
  dvec3 up{0, 1, 0};
  double fov = 40;  // vertical field of view, degrees, in (0, 180)
  ObserverSettings observer;
};

enum class ModelKind { Flat, Newtonian, Schwarzschild, Kerr, Auto };

struct MassSpec {
  dvec3 position{0, 0, 0};
  double mass = 1;        // geometric units: Schwarzschild radius 2*mass; < 0 only newtonian
  double spin = 0;        // a/M in [0, 1), kerr only
  dvec3 axis{0, 1, 0};    // spin axis (unit)
  int object = -1;        // index into Scene::objects when the mass is a gravitating sphere
  double bodyRadius = 0;  // radius of that sphere (0 for a hole)
};

struct SpacetimeSettings {
  ModelKind model = ModelKind::Schwarzschild;
  std::vector<MassSpec> masses;  // spacetime.masses, then every sphere with a mass
};

enum class IntegratorKind { Euler, Rk4, Gl4, Dopri5 };

struct IntegratorSettings {
  IntegratorKind method = IntegratorKind::Dopri5;
  double step = 0.05;             // fixed-step methods: h = step * distance to nearest mass
  double tolerance = 1e-8;        // adaptive methods: local error tolerance (relative)
  int maxSteps = 20000;           // step budget per ray (fate 3 when spent)
  double segmentTolerance = 0;    // max chord-to-curve deviation near geometry, scene units;
                                  // 0 = derived from the pixel footprint
  double escapeTolerance = 1e-7;  // radians of bending left when a ray is called escaped
};

enum class BackgroundKind { Color, Checker, Stars, Image };

// How the sky's light is shifted by the redshift g it reaches the camera with
// (docs/scenes.md "[background]", docs/physics.md "Light from matter"). None: as given.
// Bolometric: every channel times g^4. Blackbody: the light of a blackbody at
// `temperature`, seen at g T.
enum class SkyDoppler { None, Bolometric, Blackbody };
// background.temperature's range: a blackbody's linear sRGB colour is positive in every
// channel across it (Emission.SkyBlackbodyRestColourIsPositiveOverItsRange).
inline constexpr double kSkyTemperatureMin = 2500;
inline constexpr double kSkyTemperatureMax = 100000;

struct BackgroundSettings {
  BackgroundKind type = BackgroundKind::Checker;
  dvec3 color{0, 0, 0};        // color: the colour; checker: first colour
  dvec3 color2{1, 1, 1};       // checker: second colour
  double checkerSize = 10;     // checker: square size in degrees
  double starDensity = 1;      // stars: relative density
  double intensity = 1;        // multiplies every background
  std::filesystem::path path;  // image: resolved path
  double rotation = 0;         // image: rotation about +y, degrees
  SkyDoppler doppler = SkyDoppler::None;
  double temperature = 6500;  // doppler = blackbody: the sky's temperature, kelvin
};

// Emissive: a flat colour. PageThorne: the bolometric Page-Thorne flux of the disk it is
// on, seen through the redshift as g^4 F / pi. Blackbody: the CIE colour of a Planck
// spectrum at g T (docs/physics.md "Light from matter").
enum class MaterialKind { Diffuse, Mirror, Emissive, PageThorne, Blackbody };

struct Material {
  std::string name;
  MaterialKind type = MaterialKind::Diffuse;
  dvec3 color{0.8, 0.8, 0.8};  // albedo, mirror reflectance, emitted radiance or tint
  double emission = 1;         // emissive, page_thorne, blackbody: multiplies the radiance
  double temperature = 0;      // blackbody on a sphere or mesh: kelvin (> 0 when set)
  double peakTemperature = 0;  // blackbody on a disk: the maximum of T(r), kelvin
};

enum class LightKind { Point };

struct Light {
  LightKind type = LightKind::Point;
  dvec3 position{0, 10, 0};
  dvec3 intensity{100, 100, 100};  // radiant intensity per colour channel
};

enum class ObjectKind { Mesh, Instances, Sphere, Disk, Plane };
enum class DiskShape { Thin, Sdf };

struct ObjectSpec {
  ObjectKind type = ObjectKind::Sphere;
  std::string name;  // optional label
  int material = 0;  // index into Scene::materials
  int line = 0;      // line of the [[objects]] entry in the scene file

  // mesh, instances
  std::filesystem::path path;    // resolved mesh file
  dmat4 transform{1.0};          // mesh: object-to-world (translate * rotate * scale)
  std::vector<dmat4> instances;  // instances: one object-to-world matrix per copy
  int subdivide = 0;             // mesh, instances: midpoint subdivision levels (x4 each)

  // sphere
  dvec3 center{0, 0, 0};
  double radius = 1;
  double mass = 0;  // > 0: the sphere gravitates (also in masses)

  // disk (annulus in the equatorial plane of spacetime.masses[around])
  int around = 0;
  double inner = 0;  // resolved: default is the prograde ISCO
  double outer = 20;
  DiskShape shape = DiskShape::Thin;
  double thickness = 0.1;  // sdf disk: full thickness
  bool prograde = true;    // disk matter orbits along the spin of `around` (else against)

  // plane
  dvec3 point{0, 0, 0};
  dvec3 normal{0, 1, 0};
};

enum class VulkanMode { Adaptive, Uniform };
enum class VulkanPrecision { Fp32, Fp64 };

// [vulkan]: settings only the Vulkan backend reads.
struct VulkanSettings {
  VulkanMode mode = VulkanMode::Adaptive;
  VulkanPrecision precision = VulkanPrecision::Fp32;
  double uniformStep = 0.1;  // uniform mode: fixed step length, scene units
  int device = -1;           // -1: the first suitable device
};

// How the linear radiance becomes 8-bit display colour in .png/.jpg output (docs/scenes.md
// "[display]"); EXR keeps the linear radiance.
enum class ToneCurve { Aces, Reinhard, Clamp };

struct DisplaySettings {
  bool autoExposure = true;  // scale so the log-average luminance maps to `key`
  double key = 0.18;         // middle grey of the automatic exposure (Reinhard et al. 2002)
  double exposure = 0;       // stops, on top of the automatic scale (or alone)
  ToneCurve tonemap = ToneCurve::Aces;
};

struct Scene {
  std::filesystem::path file;  // the scene file ("" when built in code)
  RenderSettings render;
  CameraSettings camera;
  DisplaySettings display;
  SpacetimeSettings spacetime;
  IntegratorSettings integrator;
  BackgroundSettings background;
  VulkanSettings vulkan;
  std::vector<Material> materials;
  std::vector<Light> lights;
  std::vector<ObjectSpec> objects;
};

const char* toString(ModelKind);
const char* toString(IntegratorKind);

}  // namespace bendray
