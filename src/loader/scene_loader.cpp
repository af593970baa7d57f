// Scene files (docs/scenes.md) to Scene: the schema of every section, the checks of
// every value, and the resolution of defaults that depend on other keys (disk inner
// radius, gravitating spheres). Typed reading and error reporting are in toml_reader.
#include "loader/scene_loader.h"

#include "core/error.h"
#include "core/math.h"
#include "image/film.h"
#include "loader/toml_reader.h"
#include "shared/kerr_schild.h"
#include "spacetime/orbits.h"

#include <fmt/format.h>

#include <cctype>
#include <charconv>
#include <climits>
#include <fstream>
#include <map>
#include <sstream>

namespace bendray {

namespace {

namespace fs = std::filesystem;

// The film holds one float plane per AOV (image/film.h); refuse resolutions whose film
// would not fit in this much memory, before anything is allocated.
constexpr std::uint64_t kMaxFilmBytes = std::uint64_t{8} << 30;
constexpr std::uint64_t kFilmBytesPerPixel = std::uint64_t{kAovCount} * sizeof(float);

std::string formatVector(const dvec3& v) { return fmt::format("[{}, {}, {}]", v.x, v.y, v.z); }

// Object-to-world matrix T * Rz * Ry * Rx * S: scale, then rotate about x, then y, then z
// (degrees, right-handed: counterclockwise looking down the axis), then translate.
dmat4 composeTransform(const dvec3& translate, const dvec3& rotateDegrees, const dvec3& scale) {
  dmat4 m = glm::translate(dmat4(1.0), translate);
  m = glm::rotate(m, glm::radians(rotateDegrees.z), dvec3(0, 0, 1));
  m = glm::rotate(m, glm::radians(rotateDegrees.y), dvec3(0, 1, 0));
  m = glm::rotate(m, glm::radians(rotateDegrees.x), dvec3(1, 0, 0));
  return glm::scale(m, scale);
}

bool usesSpin(ModelKind model) { return model == ModelKind::Kerr || model == ModelKind::Auto; }

class SceneBuilder {
 public:
  SceneBuilder(const TomlDocument& doc, const toml::table& root, fs::path sceneFile)
      : root_(doc, &root, "", 0), sceneFile_(std::move(sceneFile)) {}

  Scene build() {
    root_.allowOnly({"render", "camera", "spacetime", "integrator", "background", "vulkan",
                     "display", "materials", "lights", "objects"},
                    "the top level of the scene file");
    scene_.file = sceneFile_;
    readRender(root_.subTable("render"));
    const TableReader camera = root_.subTable("camera");
    readCamera(camera);
    readSpacetime(root_.subTable("spacetime"));
    readIntegrator(root_.subTable("integrator"));
    readBackground(root_.subTable("background"));
    readVulkan(root_.subTable("vulkan"));
    readDisplay(root_.subTable("display"));
    readMaterials(root_.tableArray("materials"));
    readLights(root_.tableArray("lights"));
    readObjects(root_.tableArray("objects"));
    checkCameraPlacement(camera);
    return std::move(scene_);
  }

 private:
  // A file named by `key`, relative to the scene file's folder; it must exist.
  fs::path existingFile(const TableReader& t, std::string_view key, std::string_view what) const {
    const fs::path path = resolvePath(t, key);
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
      t.fail(key, fmt::format("{} not found: {}", what, path.string()));
    return path;
  }

  fs::path resolvePath(const TableReader& t, std::string_view key) const {
    const std::string text = t.string(key, "");
    if (text.empty()) t.fail(key, "expected a file path, found an empty string");
    const fs::path p(text);
    return p.is_absolute() ? p : (sceneFile_.parent_path() / p).lexically_normal();
  }

  void readRender(const TableReader& t) {
    t.allowOnly({"width", "height", "samples", "accuracy", "max_bounces", "seed"}, "[render]");
    RenderSettings& r = scene_.render;
    r.width = static_cast<int>(t.integer("width", r.width, 1, INT_MAX));
    r.height = static_cast<int>(t.integer("height", r.height, 1, INT_MAX));
    r.samples = static_cast<int>(t.integer("samples", r.samples, 1, INT_MAX));
    r.accuracy = t.number("accuracy", r.accuracy, Range::positive());
    r.maxBounces = static_cast<int>(t.integer("max_bounces", r.maxBounces, 0, INT_MAX));
    r.seed = static_cast<std::uint64_t>(
        t.integer("seed", static_cast<std::int64_t>(r.seed), 0, INT64_MAX));

    const std::uint64_t pixels =
        static_cast<std::uint64_t>(r.width) * static_cast<std::uint64_t>(r.height);
    if (pixels > kMaxFilmBytes / kFilmBytesPerPixel) {
      // pixels < 2^62, so the byte count may not fit 64 bits: print it from a double then.
      const std::string bytes =
          pixels <= UINT64_MAX / kFilmBytesPerPixel
              ? fmt::format("{}", pixels * kFilmBytesPerPixel)
              : fmt::format("{:.4g}",
                            static_cast<double>(pixels) * static_cast<double>(kFilmBytesPerPixel));
      t.fail(
          t.has("width") ? "width" : "height",
          fmt::format("a {} x {} film would need {} bytes ({} float planes per pixel), more than "
                      "the limit of {} bytes (8 GiB); lower render.width or render.height",
                      r.width, r.height, bytes, kAovCount, kMaxFilmBytes));
    }
  }

  void readCamera(const TableReader& t) {
    t.allowOnly(
        {"position", "look_at", "up", "fov", "observer", "velocity", "orbit", "infall_from"},
        "[camera]");
    CameraSettings& c = scene_.camera;
    ObserverSettings& o = c.observer;
    o.explicitKind = t.has("observer");
    o.kind = t.choice("observer", o.kind,
                      {{"static", ObserverKind::Static},
                       {"zamo", ObserverKind::Zamo},
                       {"circular", ObserverKind::Circular},
                       {"infall", ObserverKind::Infall}});
    o.velocity = t.vector3("velocity", o.velocity, Range::open(-1, 1));
    const double speed = glm::length(o.velocity);
    if (speed >= 1)
      t.fail("velocity", fmt::format("expected a speed |velocity| < 1 (the speed of light), found "
                                     "{} of length {:.6g}",
                                     formatVector(o.velocity), speed));
    if (t.has("orbit") && o.kind != ObserverKind::Circular)
      t.fail("orbit", "orbit applies to observer = \"circular\" only");
    o.retrograde = t.choice("orbit", false, {{"prograde", false}, {"retrograde", true}});
    if (t.has("infall_from") && o.kind != ObserverKind::Infall)
      t.fail("infall_from", "infall_from applies to observer = \"infall\" only");
    o.infallFrom = t.number("infall_from", 0.0, Range::positive());
    c.position = t.vector3("position", c.position);
    c.lookAt = t.vector3("look_at", c.lookAt);
    c.up = t.vector3("up", c.up, Range::any(), true);
    c.fov = t.number("fov", c.fov, Range::open(0, 180));
    const dvec3 forward = c.lookAt - c.position;
    if (glm::length(forward) == 0.0)
      t.fail(t.has("look_at") ? "look_at" : "position",
             fmt::format("expected look_at different from position, found both {}",
                         formatVector(c.position)));
    const double sine = glm::length(glm::cross(glm::normalize(forward), glm::normalize(c.up)));
    if (sine < 1e-9)
      t.fail(t.has("up") ? "up" : "look_at",
             fmt::format("expected an up vector not parallel to the view direction, found up {} "
                         "along look_at - position = {}",
                         formatVector(c.up), formatVector(forward)));
  }

  void readDisplay(const TableReader& t) {
    t.allowOnly({"exposure", "key", "tonemap"}, "[display]");
    DisplaySettings& d = scene_.display;
    if (const toml::node* n = t.node("exposure")) {
      if (const auto* word = n->as_string()) {
        if (word->get() != "auto")
          t.failAt(*n, t.keyName("exposure"),
                   "expected \"auto\" or a number of stops, found " + describeNode(*n));
      } else {
        d.autoExposure = false;
        d.exposure = t.number("exposure", 0.0);
      }
    }
    if (t.has("key") && !d.autoExposure)
      t.fail("key", "key sets the automatic exposure; it needs exposure = \"auto\" (the default)");
    d.key = t.number("key", d.key, Range::positive());
    d.tonemap = t.choice("tonemap", d.tonemap,
                         {{"aces", ToneCurve::Aces},
                          {"reinhard", ToneCurve::Reinhard},
                          {"clamp", ToneCurve::Clamp}});
  }

  void readSpacetime(const TableReader& t) {
    t.allowOnly({"model", "masses"}, "[spacetime]");
    SpacetimeSettings& s = scene_.spacetime;
    s.model = t.choice("model", s.model,
                       {{"flat", ModelKind::Flat},
                        {"newtonian", ModelKind::Newtonian},
                        {"schwarzschild", ModelKind::Schwarzschild},
                        {"kerr", ModelKind::Kerr},
                        {"auto", ModelKind::Auto}});
    for (const TableReader& m : t.tableArray("masses")) {
      m.allowOnly({"position", "mass", "spin", "axis"}, "[[spacetime.masses]]");
      MassSpec spec;
      spec.position = m.vector3("position", spec.position);
      spec.mass = m.number("mass", spec.mass);
      if (spec.mass == 0.0) m.fail("mass", "expected a nonzero mass, found 0");
      if (spec.mass < 0.0 && s.model != ModelKind::Newtonian)
        m.fail("mass",
               fmt::format("a negative mass (white hole) needs spacetime.model = \"newtonian\"; "
                           "found mass {} with model \"{}\"",
                           spec.mass, toString(s.model)));
      spec.spin = m.number("spin", spec.spin, Range::closedOpen(0, 1));
      spec.axis = glm::normalize(m.vector3("axis", spec.axis, Range::any(), true));
      s.masses.push_back(spec);
    }
  }

  void readIntegrator(const TableReader& t) {
    t.allowOnly(
        {"method", "step", "tolerance", "max_steps", "segment_tolerance", "escape_tolerance"},
        "[integrator]");
    IntegratorSettings& i = scene_.integrator;
    i.method = t.choice("method", i.method,
                        {{"euler", IntegratorKind::Euler},
                         {"rk4", IntegratorKind::Rk4},
                         {"gl4", IntegratorKind::Gl4},
                         {"dopri5", IntegratorKind::Dopri5}});
    i.step = t.number("step", i.step, Range::openClosed(0, 1));
    i.tolerance = t.number("tolerance", i.tolerance, Range::open(0, 1));
    i.maxSteps = static_cast<int>(t.integer("max_steps", i.maxSteps, 1, INT_MAX));
    i.segmentTolerance = t.number("segment_tolerance", i.segmentTolerance, Range::nonNegative());
    i.escapeTolerance = t.number("escape_tolerance", i.escapeTolerance, Range::open(0, 1));
  }

  void readBackground(const TableReader& t) {
    // Every key is accepted whatever the type, so that `--set background.type=...` can
    // switch types; keys the type does not use are ignored.
    t.allowOnly({"type", "color", "color2", "size", "density", "intensity", "path", "rotation",
                 "doppler", "temperature"},
                "[background]");
    BackgroundSettings& b = scene_.background;
    b.type = t.choice("type", b.type,
                      {{"color", BackgroundKind::Color},
                       {"checker", BackgroundKind::Checker},
                       {"stars", BackgroundKind::Stars},
                       {"image", BackgroundKind::Image}});
    b.color = t.vector3("color", b.color, Range::nonNegative());
    b.color2 = t.vector3("color2", b.color2, Range::nonNegative());
    b.checkerSize = t.number("size", b.checkerSize, Range::openClosed(0, 180));
    b.starDensity = t.number("density", b.starDensity, Range::positive());
    b.intensity = t.number("intensity", b.intensity, Range::nonNegative());
    b.rotation = t.number("rotation", b.rotation);
    b.doppler = t.choice("doppler", b.doppler,
                         {{"none", SkyDoppler::None},
                          {"bolometric", SkyDoppler::Bolometric},
                          {"blackbody", SkyDoppler::Blackbody}});
    b.temperature = t.number("temperature", b.temperature,
                             Range::closed(kSkyTemperatureMin, kSkyTemperatureMax));
    if (b.type == BackgroundKind::Image) {
      if (!t.has("path"))
        t.fail("path", "missing: background type \"image\" needs a path to an image file");
      b.path = existingFile(t, "path", "background image");
    } else if (t.has("path")) {
      b.path = resolvePath(t, "path");
    }
  }

  void readVulkan(const TableReader& t) {
    t.allowOnly({"mode", "precision", "uniform_step", "device"}, "[vulkan]");
    VulkanSettings& v = scene_.vulkan;
    v.mode = t.choice("mode", v.mode,
                      {{"adaptive", VulkanMode::Adaptive}, {"uniform", VulkanMode::Uniform}});
    v.precision = t.choice("precision", v.precision,
                           {{"fp32", VulkanPrecision::Fp32}, {"fp64", VulkanPrecision::Fp64}});
    v.uniformStep = t.number("uniform_step", v.uniformStep, Range::positive());
    v.device = static_cast<int>(t.integer("device", v.device, -1, INT_MAX));
  }

  void readMaterials(const std::vector<TableReader>& tables) {
    std::map<std::string, std::size_t> seen;
    for (const TableReader& t : tables) {
      t.allowOnly({"name", "type", "color", "emission", "temperature", "peak_temperature"},
                  "[[materials]]");
      Material m;
      if (!t.has("name"))
        t.fail("name", "missing: every material needs a name (objects refer to it)");
      m.name = t.string("name", "");
      if (m.name.empty()) t.fail("name", "expected a nonempty material name, found \"\"");
      if (const auto it = seen.find(m.name); it != seen.end())
        t.fail("name", fmt::format("duplicate material name \"{}\": materials.{} has it already",
                                   m.name, it->second));
      seen.emplace(m.name, scene_.materials.size());
      m.type = t.choice("type", m.type,
                        {{"diffuse", MaterialKind::Diffuse},
                         {"mirror", MaterialKind::Mirror},
                         {"emissive", MaterialKind::Emissive},
                         {"page_thorne", MaterialKind::PageThorne},
                         {"blackbody", MaterialKind::Blackbody}});
      const bool emits = m.type == MaterialKind::Emissive || m.type == MaterialKind::PageThorne ||
                         m.type == MaterialKind::Blackbody;
      // Page-Thorne and blackbody light is white unless tinted.
      if (m.type == MaterialKind::PageThorne || m.type == MaterialKind::Blackbody)
        m.color = dvec3(1.0);
      // Albedo and reflectance are fractions; emitted radiance is unbounded.
      m.color = t.vector3("color", m.color, emits ? Range::nonNegative() : Range::closed(0, 1));
      m.emission = t.number("emission", m.emission, Range::nonNegative());
      for (const char* key : {"temperature", "peak_temperature"})
        if (t.has(key) && m.type != MaterialKind::Blackbody)
          t.fail(key, "only a blackbody material has a temperature (type = \"blackbody\")");
      if (m.type == MaterialKind::Blackbody) {
        if (!t.has("temperature") && !t.has("peak_temperature"))
          t.fail("type",
                 "a blackbody material needs temperature (kelvin, for a sphere or mesh) or "
                 "peak_temperature (kelvin, the maximum of a disk's profile)");
        m.temperature = t.number("temperature", 0, Range::positive());
        m.peakTemperature = t.number("peak_temperature", 0, Range::positive());
      }
      scene_.materials.push_back(m);
    }
    if (scene_.materials.empty()) {
      Material fallback;
      fallback.name = "default";
      scene_.materials.push_back(fallback);
    }
  }

  void readLights(const std::vector<TableReader>& tables) {
    for (const TableReader& t : tables) {
      t.allowOnly({"type", "position", "intensity"}, "[[lights]]");
      Light l;
      l.type = t.choice("type", l.type, {{"point", LightKind::Point}});
      l.position = t.vector3("position", l.position);
      l.intensity = t.scalarOrVector3("intensity", l.intensity, Range::nonNegative());
      scene_.lights.push_back(l);
    }
  }

  int materialIndex(const TableReader& t) const {
    const auto name = t.optionalString("material");
    if (!name) return 0;
    for (std::size_t i = 0; i < scene_.materials.size(); ++i)
      if (scene_.materials[i].name == *name) return static_cast<int>(i);
    std::string known;
    for (const Material& m : scene_.materials)
      known += (known.empty() ? "\"" : ", \"") + m.name + "\"";
    t.fail("material", fmt::format("unknown material \"{}\"; the scene defines {}", *name, known));
  }

  void readObjects(const std::vector<TableReader>& tables) {
    for (std::size_t index = 0; index < tables.size(); ++index) {
      const TableReader& t = tables[index];
      ObjectSpec o;
      o.line = t.line();
      if (!t.has("type"))
        t.fail(
            "type",
            "missing: expected type = one of \"mesh\", \"instances\", \"sphere\", \"disk\", \"plane\"");
      o.type = t.choice("type", o.type,
                        {{"mesh", ObjectKind::Mesh},
                         {"instances", ObjectKind::Instances},
                         {"sphere", ObjectKind::Sphere},
                         {"disk", ObjectKind::Disk},
                         {"plane", ObjectKind::Plane}});
      switch (o.type) {
        case ObjectKind::Mesh:
          t.allowOnly(
              {"type", "name", "material", "path", "translate", "rotate", "scale", "subdivide"},
              "a mesh object");
          break;
        case ObjectKind::Instances:
          t.allowOnly(
              {"type", "name", "material", "path", "transforms", "transforms_file", "subdivide"},
              "an instances object");
          break;
        case ObjectKind::Sphere:
          t.allowOnly({"type", "name", "material", "center", "radius", "mass"}, "a sphere object");
          break;
        case ObjectKind::Disk:
          t.allowOnly({"type", "name", "material", "around", "inner", "outer", "shape", "thickness",
                       "orbit"},
                      "a disk object");
          break;
        case ObjectKind::Plane:
          t.allowOnly({"type", "name", "material", "point", "normal"}, "a plane object");
          break;
      }
      o.name = t.string("name", "");
      o.material = materialIndex(t);
      switch (o.type) {
        case ObjectKind::Mesh: readMesh(t, o); break;
        case ObjectKind::Instances: readInstances(t, o); break;
        case ObjectKind::Sphere: readSphere(t, o, static_cast<int>(index)); break;
        case ObjectKind::Disk: break;  // after every sphere has added its mass
        case ObjectKind::Plane:
          o.point = t.vector3("point", o.point);
          o.normal = glm::normalize(t.vector3("normal", o.normal, Range::any(), true));
          break;
      }
      if (o.type != ObjectKind::Disk) checkEmitterMaterial(t, o);
      scene_.objects.push_back(std::move(o));
    }
    for (std::size_t index = 0; index < tables.size(); ++index)
      if (scene_.objects[index].type == ObjectKind::Disk)
        readDisk(tables[index], scene_.objects[index]);
  }

  // Page-Thorne emission belongs to a disk; a blackbody sphere, mesh or plane has one
  // temperature.
  void checkEmitterMaterial(const TableReader& t, const ObjectSpec& o) const {
    const Material& mat = scene_.materials[static_cast<std::size_t>(o.material)];
    if (mat.type == MaterialKind::PageThorne)
      t.fail("material",
             fmt::format("material \"{}\" is page_thorne, the emission of a disk; this object "
                         "is not a disk",
                         mat.name));
    if (mat.type == MaterialKind::Blackbody && mat.temperature <= 0)
      t.fail("material", fmt::format("material \"{}\" is a blackbody without temperature, "
                                     "which an object other than a disk needs",
                                     mat.name));
  }

  void readMesh(const TableReader& t, ObjectSpec& o) const {
    if (!t.has("path")) t.fail("path", "missing: a mesh object needs the path of a mesh file");
    o.path = existingFile(t, "path", "mesh file");
    o.transform = readTransform(t);
    o.subdivide = static_cast<int>(t.integer("subdivide", 0, 0, 4));
  }

  dmat4 readTransform(const TableReader& t) const {
    const dvec3 translate = t.vector3("translate", dvec3(0));
    const dvec3 rotate = t.vector3("rotate", dvec3(0));
    const dvec3 scale = t.scalarOrVector3("scale", dvec3(1), Range::positive());
    const dmat4 m = composeTransform(translate, rotate, scale);
    if (!invertible(m))
      t.fail("scale",
             fmt::format("the transform is singular in double precision (scale {}); both renderers "
                         "need its inverse",
                         formatVector(scale)));
    return m;
  }

  // Both renderers invert object-to-world matrices (normals, instance rays): a matrix
  // whose linear part underflows to a zero determinant, or that is not finite, has none.
  static bool invertible(const dmat4& m) {
    return std::abs(glm::determinant(dmat3(m))) > 0 && std::isfinite(glm::determinant(m));
  }

  void readInstances(const TableReader& t, ObjectSpec& o) const {
    if (!t.has("path"))
      t.fail("path", "missing: an instances object needs the path of a mesh file");
    o.subdivide = static_cast<int>(t.integer("subdivide", 0, 0, 4));
    o.path = existingFile(t, "path", "mesh file");
    if (!t.has("transforms") && !t.has("transforms_file"))
      t.fail("transforms",
             "missing: an instances object needs transforms, transforms_file or both");
    for (const TableReader& copy : t.tableArray("transforms")) {
      copy.allowOnly({"translate", "rotate", "scale"}, "an instance transform");
      o.instances.push_back(readTransform(copy));
    }
    if (t.has("transforms_file")) {
      const fs::path file = existingFile(t, "transforms_file", "transforms file");
      readTransformsFile(file, t.keyName("transforms_file"), o.instances);
    }
    if (o.instances.empty())
      t.fail(t.has("transforms_file") ? "transforms_file" : "transforms",
             "expected at least one instance transform, found none");
  }

  // One copy a line: `tx ty tz rx ry rz s` (degrees, uniform scale); `#` starts a comment.
  static void readTransformsFile(const fs::path& file, const std::string& key,
                                 std::vector<dmat4>& out) {
    std::ifstream in(file);
    if (!in) throw InputError(file.string(), 0, key, "cannot open the transforms file");
    std::string line;
    int lineNumber = 0;
    while (std::getline(in, line)) {
      ++lineNumber;
      if (const std::size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
      std::vector<double> fields;
      const char* p = line.data();
      const char* end = line.data() + line.size();
      while (true) {
        while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
        if (p >= end) break;
        const char* tokenEnd = p;
        while (tokenEnd < end && !std::isspace(static_cast<unsigned char>(*tokenEnd))) ++tokenEnd;
        double v = 0;
        const auto [next, ec] = std::from_chars(p, tokenEnd, v);
        if (ec != std::errc() || next != tokenEnd || !std::isfinite(v))
          throw InputError(
              file.string(), lineNumber, key,
              fmt::format("expected a finite number, found '{}'", std::string(p, tokenEnd)));
        fields.push_back(v);
        p = tokenEnd;
      }
      if (fields.empty()) continue;
      if (fields.size() != 7)
        throw InputError(
            file.string(), lineNumber, key,
            fmt::format("expected 7 numbers 'tx ty tz rx ry rz s', found {}", fields.size()));
      if (!(fields[6] > 0))
        throw InputError(file.string(), lineNumber, key,
                         fmt::format("expected a scale s > 0, found {}", fields[6]));
      out.push_back(composeTransform({fields[0], fields[1], fields[2]},
                                     {fields[3], fields[4], fields[5]}, dvec3(fields[6])));
      if (!invertible(out.back()))
        throw InputError(
            file.string(), lineNumber, key,
            fmt::format("the transform is singular in double precision (scale {})", fields[6]));
    }
  }

  void readSphere(const TableReader& t, ObjectSpec& o, int index) {
    o.center = t.vector3("center", o.center);
    o.radius = t.number("radius", o.radius, Range::positive());
    o.mass = t.number("mass", 0.0, Range::nonNegative());
    if (o.mass > 0) {
      // A body smaller than its Schwarzschild radius would be a black hole.
      if (!(o.radius > 2 * o.mass))
        t.fail("mass",
               fmt::format("a gravitating sphere needs radius > 2 * mass (its Schwarzschild "
                           "radius); found radius {} and mass {}",
                           o.radius, o.mass));
      MassSpec spec;
      spec.position = o.center;
      spec.mass = o.mass;
      spec.object = index;
      spec.bodyRadius = o.radius;
      scene_.spacetime.masses.push_back(spec);
    }
  }

  void readDisk(const TableReader& t, ObjectSpec& o) const {
    const auto& masses = scene_.spacetime.masses;
    if (masses.empty())
      t.fail(
          "around",
          "a disk needs a mass to lie around, but the scene has none (spacetime.masses is empty)");
    o.around = static_cast<int>(
        t.integer("around", o.around, 0, static_cast<std::int64_t>(masses.size()) - 1));
    const MassSpec& m = masses[static_cast<std::size_t>(o.around)];
    o.prograde = t.choice("orbit", true, {{"prograde", true}, {"retrograde", false}});
    // Default inner edge: the ISCO of the disk's orbits (Bardeen, Press & Teukolsky 1972),
    // 6M at spin 0; in Kerr at its Cartesian radius sqrt(r_isco^2 + a^2) (disks are annuli
    // in rho).
    const double defaultInner = usesSpin(scene_.spacetime.model)
                                    ? iscoCartesianRadius(std::abs(m.mass), m.spin, o.prograde)
                                    : 6.0 * std::abs(m.mass);
    o.inner = t.number("inner", defaultInner, Range::nonNegative());
    o.outer = t.number("outer", o.outer, Range::positive());
    if (!(o.inner < o.outer)) {
      if (t.has("inner"))
        t.fail("inner", fmt::format("expected inner < outer, found inner {} and outer {}", o.inner,
                                    o.outer));
      t.fail("outer",
             fmt::format("expected outer > inner, found outer {} and inner {} (the default, the "
                         "{} ISCO of spacetime.masses.{})",
                         o.outer, o.inner, o.prograde ? "prograde" : "retrograde", o.around));
    }
    o.shape = t.choice("shape", o.shape, {{"thin", DiskShape::Thin}, {"sdf", DiskShape::Sdf}});
    o.thickness = t.number("thickness", o.thickness, Range::positive());
    const Material& mat = scene_.materials[static_cast<std::size_t>(o.material)];
    if (mat.type == MaterialKind::Blackbody && mat.peakTemperature <= 0)
      t.fail("material", fmt::format("material \"{}\" is a blackbody without peak_temperature, "
                                     "which a disk's temperature profile needs",
                                     mat.name));
    if ((mat.type == MaterialKind::PageThorne || mat.type == MaterialKind::Blackbody) &&
        m.mass <= 0)
      t.fail("material", fmt::format("material \"{}\" needs a disk around a positive mass "
                                     "(spacetime.masses.{} has mass {})",
                                     mat.name, o.around, m.mass));
  }

  // The camera is carried by a static observer: none exists inside a horizon, and a
  // camera inside a solid sphere sees nothing.
  void checkCameraPlacement(const TableReader& camera) const {
    const dvec3 p = scene_.camera.position;
    const char* key = "position";
    const auto& s = scene_.spacetime;
    if (s.model != ModelKind::Flat) {
      for (std::size_t i = 0; i < s.masses.size(); ++i) {
        const MassSpec& m = s.masses[i];
        if (m.object >= 0 || m.mass <= 0) continue;
        // The horizon is the spheroid r = r+ of the Kerr-Schild radius r (kernels/shared/
        // kerr_schild.h), which reaches beyond |x - c| = r+ off the spin axis (to
        // sqrt(r+^2 + a^2) on the equator): a camera farther than r+ from the centre may
        // still be inside (a = 0.9, equator, |x| = 1.6: r = 1.32 < r+ = 1.44).
        const double spin = usesSpin(s.model) ? m.spin : 0.0;
        const double horizon = horizonRadius(m.mass, spin);
        const double a = spin * m.mass;
        const dvec3 local = Frame::fromAxis(glm::length(m.axis) > 0 ? m.axis : dvec3(0, 0, 1))
                                .toLocal(p - m.position);
        const double r = a == 0 ? glm::length(local) : shared::kerrSchildRadius(local, a);
        if (r <= horizon)
          camera.fail(
              key,
              fmt::format("the camera at {} is inside the horizon of spacetime.masses.{} "
                          "(radius r = {:.6g} <= r+ = {:.6g}); no static observer exists there",
                          formatVector(p), i, r, horizon));
      }
    }
    checkObserver(camera);
    for (std::size_t i = 0; i < scene_.objects.size(); ++i) {
      const ObjectSpec& o = scene_.objects[i];
      if (o.type != ObjectKind::Sphere) continue;
      const double distance = glm::length(p - o.center);
      if (distance <= o.radius)
        camera.fail(
            key,
            fmt::format("the camera at {} is inside sphere objects.{} (distance {} <= radius {})",
                        formatVector(p), i, distance, o.radius));
    }
  }

  // Where the camera's observer cannot exist (docs/scenes.md "[camera]"), with the same
  // Kerr-Schild radius as the horizon check.
  void checkObserver(const TableReader& camera) const {
    const ObserverSettings& o = scene_.camera.observer;
    const auto& s = scene_.spacetime;
    const char* kind = o.kind == ObserverKind::Static     ? "static"
                       : o.kind == ObserverKind::Zamo     ? "zamo"
                       : o.kind == ObserverKind::Circular ? "circular"
                                                          : "infall";
    const bool moving = o.kind != ObserverKind::Static || o.velocity != dvec3(0.0);
    if (s.model == ModelKind::Newtonian && moving)
      camera.fail(o.kind != ObserverKind::Static ? "observer" : "velocity",
                  "the newtonian model traces unit-speed particles in flat space, with no metric "
                  "and no 4-velocity to boost: it takes only the static camera (no observer other "
                  "than \"static\", velocity zero); use model \"schwarzschild\" or \"kerr\"");
    const bool flat = s.model == ModelKind::Flat || s.masses.empty();
    if (o.kind == ObserverKind::Circular || o.kind == ObserverKind::Infall) {
      if (flat)
        camera.fail("observer", fmt::format("observer = \"{}\" moves about a mass; the scene's "
                                            "spacetime has none (model \"{}\", {} masses)",
                                            kind, toString(s.model), s.masses.size()));
    }
    if (o.kind != ObserverKind::Static && !flat && s.masses.size() != 1)
      camera.fail("observer", fmt::format("observer = \"{}\" is defined about a single mass; the "
                                          "scene has {} (spacetime.masses and spheres with a mass)",
                                          kind, s.masses.size()));
    if (flat || s.model == ModelKind::Newtonian) return;
    if (o.kind == ObserverKind::Zamo && s.masses.size() != 1) return;
    if (o.kind == ObserverKind::Static && !o.explicitKind) return;
    for (std::size_t i = 0; i < s.masses.size(); ++i) {
      const MassSpec& m = s.masses[i];
      const double M = m.mass;
      const double spin = usesSpin(s.model) ? m.spin : 0.0;
      const double a = spin * M;
      const dvec3 local = Frame::fromAxis(glm::length(m.axis) > 0 ? m.axis : dvec3(0, 0, 1))
                              .toLocal(scene_.camera.position - m.position);
      const double r = a == 0 ? glm::length(local) : shared::kerrSchildRadius(local, a);
      const double cosTheta = r > 0 ? local.z / r : 0.0;
      if (r <= horizonRadius(M, spin)) return;  // checkCameraPlacement's message
      switch (o.kind) {
        case ObserverKind::Static: {
          // g_tt = -(1 - 2 M r / Sigma) >= 0 inside the ergosurface
          // r_E = M + sqrt(M^2 - a^2 cos^2(theta)).
          const double ergo = M + std::sqrt(M * M - a * a * cosTheta * cosTheta);
          if (r <= ergo)
            camera.fail(
                "observer",
                fmt::format("no static observer exists at the camera {}: it is inside the "
                            "ergosphere of spacetime.masses.{} (r = {:.6g} <= r_E = {:.6g}), "
                            "where staying at rest would be faster than light; use "
                            "observer = \"zamo\"",
                            formatVector(scene_.camera.position), i, r, ergo));
          break;
        }
        case ObserverKind::Circular: {
          if (std::abs(local.z) > 1e-9 * r)
            camera.fail("position",
                        fmt::format("observer = \"circular\" orbits in the equatorial plane of "
                                    "spacetime.masses.{} (perpendicular to its axis through its "
                                    "position); the camera at {} is {:.6g} off it",
                                    i, formatVector(scene_.camera.position), local.z));
          const double photon = photonOrbitRadius(M, spin, !o.retrograde);
          if (r <= photon)
            camera.fail(
                "observer",
                fmt::format("no {} circular orbit exists at the camera's radius r = {:.6g} about "
                            "spacetime.masses.{}: it is inside the photon orbit r = {:.6g}, where "
                            "the orbit would be faster than light",
                            o.retrograde ? "retrograde" : "prograde", r, i, photon));
          break;
        }
        case ObserverKind::Infall:
          if (o.infallFrom > 0 && o.infallFrom <= r)
            camera.fail("infall_from",
                        fmt::format("expected a starting radius above the camera's r = {:.6g} "
                                    "(Boyer-Lindquist, about spacetime.masses.{}), found {}",
                                    r, i, o.infallFrom));
          break;
        case ObserverKind::Zamo: break;
      }
    }
  }

  TableReader root_;
  fs::path sceneFile_;
  Scene scene_;
};

}  // namespace

Scene parseScene(std::string_view text, const std::filesystem::path& file,
                 const std::vector<std::string>& overrides) {
  TomlDocument doc(file.string(), parseOverrides(overrides));
  toml::table root;
  try {
    root = toml::parse(text, file.string());
  } catch (const toml::parse_error& e) {
    throw InputError(file.string(), static_cast<int>(e.source().begin.line), "",
                     fmt::format("TOML syntax error: {}", e.description()));
  }
  // Nothing but whitespace and comments: every value would be a default, which is never
  // what a user who names a scene file means.
  if (root.empty())
    throw InputError(file.string(), 1, "",
                     "the scene file is empty (it holds no table or key); a scene needs at least a "
                     "[camera] or [render] section (docs/scenes.md)");
  applyOverrides(root, doc.overrides());
  return SceneBuilder(doc, root, file).build();
}

Scene loadScene(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), 0, "", "cannot open the scene file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(file.string(), 0, "", "cannot read the scene file");
  return parseScene(text.str(), file, overrides);
}

}  // namespace bendray
