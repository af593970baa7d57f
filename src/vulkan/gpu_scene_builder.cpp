#include "vulkan/gpu_scene_builder.h"

#include "core/error.h"
#include "image/image_module.h"
#include "image/star_field.h"
#include "render/disk_matter.h"
#include "render/influence.h"
#include "render/render_setup.h"
#include "render/scene_bounds.h"
#include "render/sky_light.h"
#include "scene/mesh.h"
#include "spacetime/orbits.h"
#include "vulkan/bvh_builder.h"

#include <fmt/format.h>
#include <shared/primitives.h>
#include <shared/sky.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>

namespace bendray {

using namespace gpu;

void splitHiLo(double x, float& hi, float& lo) {
  hi = static_cast<float>(x);
  lo = static_cast<float>(x - static_cast<double>(hi));
}
void splitHiLo(const dvec3& v, vec3& hi, vec3& lo) {
  for (int i = 0; i < 3; ++i) splitHiLo(v[i], hi[i], lo[i]);
}
void splitHiLo(const dvec4& v, vec4& hi, vec4& lo) {
  for (int i = 0; i < 4; ++i) splitHiLo(v[i], hi[i], lo[i]);
}

namespace {

// sRGB decoding (IEC 61966-2-1:1999): kernels/shared/sky.h.
using shared::srgbDecode;

// The packing of one scene (buildGpuScene).
class GpuSceneBuilder {
 public:
  GpuSceneBuilder(const Scene& scene, ModelKind model, const Spacetime& spacetime,
                  const Camera& camera)
      : scene_(scene), model_(model), spacetime_(spacetime), camera_(camera) {}

  GpuScene build() {
    packScene();
    return std::move(out_);
  }

 private:
  void packScene();
  std::optional<Bounds3f> packMeshes();  // the box of every mesh placement, none without meshes
  void packBackground();

  const Scene& scene_;
  ModelKind model_;
  const Spacetime& spacetime_;
  const Camera& camera_;
  GpuScene out_;
};

void GpuSceneBuilder::packScene() {
  const auto& terms = spacetime_.masses();

  // Analytic primitives (EmbreeScene::addAnalytic semantics). The loader has refused every
  // object the renderers cannot draw; what it guarantees is only asserted here.
  for (std::size_t o = 0; o < scene_.objects.size(); ++o) {
    const ObjectSpec& spec = scene_.objects[o];
    GpuPrimitive p{};
    p.object = static_cast<int>(o);
    p.material = spec.material;
    p.diskMass = -1;
    Frame frame;
    switch (spec.type) {
      case ObjectKind::Sphere:
        BENDRAY_CHECK(spec.radius > 0, "a sphere radius the loader would refuse");
        p.kind = BR_PRIM_SPHERE;
        p.center = vec3(spec.center);
        p.radius = static_cast<float>(spec.radius);
        break;
      case ObjectKind::Plane: {
        const double length = glm::length(spec.normal);
        BENDRAY_CHECK(length > 0, "a plane normal the loader would refuse");
        p.kind = BR_PRIM_PLANE;
        frame = Frame::fromAxis(spec.normal / length);
        p.center = vec3(spec.point);
        break;
      }
      case ObjectKind::Disk: {
        BENDRAY_CHECK(
            spec.around >= 0 && spec.around < static_cast<int>(scene_.spacetime.masses.size()),
            "a disk around a mass the loader would refuse");
        BENDRAY_CHECK(spec.outer > spec.inner && spec.inner >= 0,
                      "disk radii the loader would refuse");
        const MassSpec& mass = scene_.spacetime.masses[static_cast<std::size_t>(spec.around)];
        frame = Frame::fromAxis(mass.axis);
        p.kind = spec.shape == DiskShape::Sdf ? BR_PRIM_SDF_DISK : BR_PRIM_THIN_DISK;
        p.center = vec3(mass.position);
        p.radius = static_cast<float>(spec.outer);
        if (spec.shape == DiskShape::Sdf)
          BENDRAY_CHECK(spec.thickness > 0, "an sdf disk thickness the loader would refuse");
        const DiskMatter matter = diskMatter(scene_, spacetime_, o);
        p.diskMass = matter.massIndex;
        p.orbit = static_cast<float>(matter.orbit);
        p.diskInner = static_cast<float>(matter.innerRadius);
        p.fluxPeak = static_cast<float>(matter.fluxPeak);
        p.diskM = static_cast<float>(matter.mass);
        p.diskSpin = static_cast<float>(matter.fluxSpin());
        break;
      }
      case ObjectKind::Mesh:
      case ObjectKind::Instances: continue;
    }
    p.axis = vec3(frame.e3);
    p.innerRadius = spec.type == ObjectKind::Disk ? static_cast<float>(spec.inner) : 0.0f;
    p.e1 = vec3(frame.e1);
    const bool sdf = spec.type == ObjectKind::Disk && spec.shape == DiskShape::Sdf;
    p.halfThickness = sdf ? static_cast<float>(0.5 * spec.thickness) : 0.0f;
    p.e2 = vec3(frame.e2);
    out_.primitives.push_back(p);
  }
  // The geometry's box: the analytic objects' (render/scene_bounds.h, as the CPU and the
  // profile have it) and the mesh placements'.
  GeometryBounds geometry = analyticBounds(scene_);
  if (const std::optional<Bounds3f> meshes = packMeshes()) {
    geometry.finite.extend(dvec3(meshes->lower));
    geometry.finite.extend(dvec3(meshes->upper));
  }
  const Bounds3d& finite = geometry.finite;

  // Influence regions.
  out_.influenceRadii =
      bendray::influenceRadii(terms, influenceInput(scene_, terms, camera_.pixelAngle(), geometry));

  // Masses.
  Bounds3d world = finite;
  for (std::size_t i = 0; i < terms.size(); ++i) {
    const MassTerm& m = terms[i];
    GpuMass g{};
    splitHiLo(m.center, g.centerHi, g.centerLo);
    splitHiLo(m.mass, g.massHi, g.massLo);
    splitHiLo(m.a, g.spinHi, g.spinLo);
    splitHiLo(m.captureRadius, g.captureHi, g.captureLo);
    splitHiLo(dvec4(m.frame.e1, 0), g.frameHi[0], g.frameLo[0]);
    splitHiLo(dvec4(m.frame.e2, 0), g.frameHi[1], g.frameLo[1]);
    splitHiLo(dvec4(m.frame.e3, 0), g.frameHi[2], g.frameLo[2]);
    const double rPlus = spacetime_.isNewtonian()
                             ? 2.0 * std::abs(m.mass)
                             : (m.captureRadius > 0 ? horizonRadius(m.mass, m.a / m.mass) : 0.0);
    g.bodyRadius = static_cast<float>(m.bodyRadius);
    g.influenceRadius = static_cast<float>(out_.influenceRadii[i]);
    g.horizonRadius = static_cast<float>(rPlus);
    g.object = m.object;
    out_.masses.push_back(g);
    world.extend(m.center - out_.influenceRadii[i]);
    world.extend(m.center + out_.influenceRadii[i]);
  }

  for (const Material& m : scene_.materials) {
    GpuMaterial g{};
    g.color = vec3(m.color);
    g.emission = static_cast<float>(m.emission);
    g.type = m.type == MaterialKind::Diffuse      ? BR_MAT_DIFFUSE
             : m.type == MaterialKind::Mirror     ? BR_MAT_MIRROR
             : m.type == MaterialKind::PageThorne ? BR_MAT_PAGE_THORNE
             : m.type == MaterialKind::Blackbody  ? BR_MAT_BLACKBODY
                                                  : BR_MAT_EMISSIVE;
    g.temperature = static_cast<float>(m.temperature);
    g.peakTemperature = static_cast<float>(m.peakTemperature);
    out_.materials.push_back(g);
  }
  if (out_.materials.empty()) out_.materials.push_back(GpuMaterial{});
  for (const Light& l : scene_.lights) {
    GpuLight g{};
    g.position = vec3(l.position);
    g.intensity = vec3(l.intensity);
    out_.lights.push_back(g);
  }

  // Camera: the tetrad on the CPU (observer.cpp), as covariant basis vectors.
  const Tetrad& t = camera_.tetrad();
  const dmat4& g = t.metric;
  const dvec4 cov[4] = {g * (-t.u), g * t.right, g * t.up, g * t.forward};
  const dvec4 con[4] = {t.u, t.right, t.up, t.forward};
  for (int c = 0; c < 4; ++c) {
    splitHiLo(cov[c], out_.params.covariantHi[c], out_.params.covariantLo[c]);
    splitHiLo(con[c], out_.params.contravariantHi[c], out_.params.contravariantLo[c]);
  }
  splitHiLo(t.position, out_.params.cameraHi, out_.params.cameraLo);
  const double tanHalf = std::tan(0.5 * scene_.camera.fov * kPi / 180.0);
  out_.params.width = static_cast<float>(scene_.render.width);
  out_.params.height = static_cast<float>(scene_.render.height);
  out_.params.tanHalfFov = static_cast<float>(tanHalf);
  out_.params.aspect =
      static_cast<float>(static_cast<double>(scene_.render.width) / scene_.render.height);
  if (world.empty()) world = {dvec3(-1.0), dvec3(1.0)};
  const dvec3 worldCenter = 0.5 * (world.lower + world.upper);
  out_.params.worldCenter = vec3(worldCenter);
  out_.params.worldRadius =
      static_cast<float>(0.5 * glm::length(world.upper - world.lower) * 1.0001);
  out_.params.step = static_cast<float>(scene_.integrator.step);
  out_.params.uniformStep = static_cast<float>(scene_.vulkan.uniformStep);
  out_.params.constraintLimit = 1e-2f;
  out_.params.skyFootprint = static_cast<float>(0.5 * camera_.pixelAngle());
  out_.params.planeExtent = static_cast<float>(shared::kPlaneExtent);
  out_.params.sdfTolerance = static_cast<float>(shared::kSdfTolerance);
  // Inside regions: dopri5 at the scene's tolerance (no tighter than the precision
  // follows) when the scene asks for dopri5, fixed rk4 steps for every fixed-step method.
  // The segment tolerance is the CPU renderer's (cpu_renderer.cpp), a quarter of it when
  // derived from the pixel footprint: the kernel intersects the chord itself where the CPU
  // refines the hit on the curve, so its chords must stay closer to the curve (with the
  // CPU's value, 0.7 % of the pixels of the 1000-bunny scene changed fate at silhouettes).
  const double tolerance =
      scene_.integrator.method == IntegratorKind::Dopri5
          ? std::max(scene_.integrator.tolerance, gpuToleranceFloor(scene_.vulkan.precision))
          : 0.0;
  double segment = scene_.integrator.segmentTolerance;
  if (segment <= 0) segment = 0.25 * footprintSegmentTolerance(scene_, spacetime_, camera_);
  out_.params.tolerance = static_cast<float>(tolerance);
  out_.params.segmentTolerance = static_cast<float>(segment);
  out_.params.hasGeometry = !finite.empty() || geometry.planes ? 1 : 0;
  out_.params.unboundedGeometry = geometry.planes ? 1 : 0;
  out_.params.geometryLower = finite.empty() ? vec3(0.0f) : vec3(finite.lower);
  out_.params.geometryUpper = finite.empty() ? vec3(0.0f) : vec3(finite.upper);
  out_.params.model = model_ == ModelKind::Flat        ? BR_MODEL_FLAT
                      : model_ == ModelKind::Newtonian ? BR_MODEL_NEWTONIAN
                                                       : BR_MODEL_KERR_SCHILD;
  out_.params.mode = scene_.vulkan.mode == VulkanMode::Uniform ? BR_MODE_UNIFORM : BR_MODE_ADAPTIVE;
  out_.params.massCount = static_cast<int>(out_.masses.size());
  out_.params.primitiveCount = static_cast<int>(out_.primitives.size());
  out_.params.materialCount = static_cast<int>(out_.materials.size());
  out_.params.lightCount = static_cast<int>(out_.lights.size());
  out_.params.instanceCount = static_cast<int>(out_.instances.size());
  out_.params.maxSteps = scene_.integrator.maxSteps;
  out_.params.loopProbe = 2;
  out_.params.maxBounces = scene_.render.maxBounces;
  out_.params.samples = scene_.render.samples;
  out_.params.seedLo =
      static_cast<int>(static_cast<std::uint32_t>(scene_.render.seed & 0xffffffffu));
  out_.params.seedHi = static_cast<int>(static_cast<std::uint32_t>(scene_.render.seed >> 32));
  packBackground();
}

std::optional<Bounds3f> GpuSceneBuilder::packMeshes() {
  out_.params.tlasRoot = 0;
  std::vector<GpuTriangle> normalRecords;
  struct Placement {
    GpuInstance instance;
    Bounds3f box;
  };
  std::vector<Placement> placements;
  for (std::size_t o = 0; o < scene_.objects.size(); ++o) {
    const ObjectSpec& spec = scene_.objects[o];
    if (spec.type != ObjectKind::Mesh && spec.type != ObjectKind::Instances) continue;
    if (spec.type == ObjectKind::Instances && spec.instances.empty()) continue;
    const bool plain = spec.type == ObjectKind::Mesh;
    if (plain)
      BENDRAY_CHECK(std::isfinite(glm::determinant(spec.transform)) &&
                        glm::determinant(dmat3(spec.transform)) != 0,
                    "a mesh transform the loader would refuse");
    for (const dmat4& m : spec.instances)
      BENDRAY_CHECK(std::isfinite(glm::determinant(m)) && glm::determinant(dmat3(m)) != 0,
                    "an instance matrix the loader would refuse");
    const TriangleMesh mesh = loadObjectMesh(spec);
    // Plain meshes in world space (the transform baked in, as the CPU does); instanced
    // meshes once, in object space.
    const dmat4 toSpace = plain ? spec.transform : dmat4(1.0);
    const dmat3 normalMatrix = glm::transpose(glm::inverse(dmat3(toSpace)));
    std::vector<vec3> positions(mesh.positions.size());
    for (std::size_t v = 0; v < positions.size(); ++v)
      positions[v] = vec3(dvec3(toSpace * dvec4(dvec3(mesh.positions[v]), 1.0)));
    const bool normals = mesh.normals.size() == mesh.positions.size();
    std::vector<Bounds3f> boxes(mesh.triangles.size());
    std::vector<GpuTriangle> tris(mesh.triangles.size()),
        triNormals(normals ? mesh.triangles.size() : 0);
    for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
      const glm::uvec3 tri = mesh.triangles[k];
      const vec3 a = positions[tri.x], b = positions[tri.y], c = positions[tri.z];
      boxes[k].lower = glm::min(a, glm::min(b, c));
      boxes[k].upper = glm::max(a, glm::max(b, c));
      GpuTriangle& g = tris[k];
      g.v0 = a, g.v1 = b, g.v2 = c;
      g.normalRecord = -1;
      if (normals) {
        vec3* out[3] = {&triNormals[k].v0, &triNormals[k].v1, &triNormals[k].v2};
        for (int corner = 0; corner < 3; ++corner) {
          const dvec3 n = normalMatrix * dvec3(mesh.normals[tri[corner]]);
          const double len = glm::length(n);
          *out[corner] = len > 0 ? vec3(n / len) : vec3(0.0f);
        }
      }
    }
    std::vector<int> order;
    const int offset = static_cast<int>(out_.triangles.size());
    const BvhRoot root = buildBvh(boxes, offset, out_.nodes, order);
    for (int k : order) {
      out_.triangles.push_back(tris[static_cast<std::size_t>(k)]);
      if (!normals) continue;
      // The normal record's index among normal records for now; offset past the vertex
      // records once every mesh is in (below).
      out_.triangles.back().normalRecord = static_cast<int>(normalRecords.size());
      normalRecords.push_back(triNormals[static_cast<std::size_t>(k)]);
    }

    const std::vector<dmat4> matrices = plain ? std::vector<dmat4>{dmat4(1.0)} : spec.instances;
    for (const dmat4& m : matrices) {
      Placement p{};
      p.instance.worldToObject = mat4(glm::inverse(m));
      p.instance.normalToWorld = mat4(dmat4(glm::transpose(glm::inverse(dmat3(m)))));
      p.instance.blasRoot = root.ref;
      p.instance.object = static_cast<int>(o);
      p.instance.material = spec.material;
      p.instance.identity = plain ? 1 : 0;
      p.box = placementBounds(root.box, m);
      placements.push_back(p);
    }
  }
  // Normal records after all vertex records, so traversal reads the vertices alone.
  const int vertexRecords = static_cast<int>(out_.triangles.size());
  for (GpuTriangle& t : out_.triangles)
    if (t.normalRecord >= 0) t.normalRecord += vertexRecords;
  out_.triangles.insert(out_.triangles.end(), normalRecords.begin(), normalRecords.end());
  if (placements.empty()) return std::nullopt;
  std::vector<Bounds3f> boxes;
  for (const Placement& p : placements) boxes.push_back(p.box);
  std::vector<int> order;
  const BvhRoot tlas = buildBvh(boxes, 0, out_.nodes, order);
  out_.params.tlasRoot = tlas.ref;
  for (int k : order) out_.instances.push_back(placements[static_cast<std::size_t>(k)].instance);
  return tlas.box;
}

void GpuSceneBuilder::packBackground() {
  const BackgroundSettings& b = scene_.background;
  out_.params.skyWidth = 1;
  out_.params.skyHeight = 1;
  out_.sky.assign(1, vec4(0.0f));
  out_.skyImage.assign(1, vec4(0.0f));
  out_.params.skyIntensity = static_cast<float>(b.intensity);
  const SkyLight light = skyLight(b);
  out_.params.skyDoppler = light.mode;
  out_.params.skyRestColor = vec3(light.rest);
  out_.params.skyTemperature = static_cast<float>(light.kelvin);
  switch (b.type) {
    case BackgroundKind::Color:
      out_.params.backgroundKind = BR_BACKGROUND_COLOR;
      out_.params.backgroundColor = vec3(b.color * b.intensity);
      return;
    case BackgroundKind::Checker:
      BENDRAY_CHECK(b.checkerSize > 0, "a checker size the loader would refuse");
      out_.params.backgroundKind = BR_BACKGROUND_CHECKER;
      out_.params.backgroundColor = vec3(b.color * b.intensity);
      out_.params.checkerSize = static_cast<float>(b.checkerSize);
      out_.params.checkerColor2 = vec3(b.color2 * b.intensity);
      return;
    case BackgroundKind::Stars: {
      // The CPU's star field (star_field.h), uploaded: kCellCount + 1 cell starts, then
      // two texels per star (direction; tint x flux). The kernel sums the same kernels.
      BENDRAY_CHECK(b.starDensity >= 0 && std::isfinite(b.starDensity),
                    "a star density the loader would refuse");
      const StarField field(b.starDensity, 1.0);
      out_.params.backgroundKind = BR_BACKGROUND_STARS;
      out_.params.skyWidth = StarField::kCellsPerFaceEdge;
      out_.params.skyHeight = static_cast<int>(field.stars().size());
      out_.sky.clear();
      for (int start : field.cellStart())
        out_.sky.push_back(vec4(static_cast<float>(start), 0, 0, 0));
      for (const Star& star : field.stars()) {
        out_.sky.push_back(vec4(vec3(star.direction), 0.0f));
        out_.sky.push_back(vec4(vec3(star.tint * star.flux), 0.0f));
      }
      return;
    }
    case BackgroundKind::Image: break;
  }
  out_.params.backgroundKind = BR_BACKGROUND_IMAGE;
  ImagePixels spec;
  if (const std::string why = imageModule().readPixels(b.path, spec); !why.empty())
    throw InputError(scene_.file.string(), 0, "background.path",
                     fmt::format("'{}': {}", b.path.string(), why));
  // checkVulkanCapabilities refused any other shape before the scene was packed.
  BENDRAY_CHECK(spec.width == 2 * spec.height, "a sky image that is not equirectangular");
  const int channels = spec.channels;
  const std::vector<float>& pixels = spec.pixels;
  const bool srgb = !spec.floatingPoint;
  out_.skyImage.assign(static_cast<std::size_t>(spec.width) * spec.height, vec4(0.0f));
  for (std::size_t k = 0; k < out_.skyImage.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      const float v = pixels[k * channels + (channels >= 3 ? c : 0)];
      out_.skyImage[k][c] = srgb ? srgbDecode(v) : v;
    }
  out_.params.skyWidth = spec.width;
  out_.params.skyHeight = spec.height;
  // environment_map.cpp: look up the map at the world direction turned by -rotation.
  const double theta = b.rotation * kPi / 180.0;
  const double c = std::cos(theta), s = std::sin(theta);
  out_.params.worldToSky = mat4(glm::mat3(dmat3(dvec3(c, 0, s), dvec3(0, 1, 0), dvec3(-s, 0, c))));
}

}  // namespace

// The tightest dopri5 tolerance each precision can follow (docs/vulkan.md): below it the
// error estimate and the accumulated position are swamped by rounding.
double gpuToleranceFloor(VulkanPrecision precision) {
  return precision == VulkanPrecision::Fp64 ? 1e-12 : 1e-6;
}

GpuScene buildGpuScene(const Scene& scene, ModelKind model, const Spacetime& spacetime,
                       const Camera& camera) {
  return GpuSceneBuilder(scene, model, spacetime, camera).build();
}

GpuScene buildGpuScene(const RenderSetup& setup) {
  return buildGpuScene(setup.scene, setup.model, *setup.spacetime, *setup.camera);
}

std::vector<std::int32_t> kernelSpecialization(const gpu::GpuParams& params) {
  std::vector<std::int32_t> constants(BR_SPEC_COUNT);
  constants[BR_SPEC_MODEL] = params.model;
  constants[BR_SPEC_MODE] = params.mode;
  constants[BR_SPEC_ADAPTIVE] = gpu::dopriInsideRegions(params.tolerance, params.mode) ? 1 : 0;
  constants[BR_SPEC_MASS_COUNT] = params.massCount;
  constants[BR_SPEC_BACKGROUND] = params.backgroundKind;
  return constants;
}

}  // namespace bendray
