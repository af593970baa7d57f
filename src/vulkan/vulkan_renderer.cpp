#include "vulkan/vulkan_renderer.h"

#include "core/error.h"
#include "core/progress.h"
#include "image/star_field.h"
#include "render/influence.h"
#include "render/render_setup.h"
#include "render/scene_bounds.h"
#include "scene/mesh.h"
#include "spacetime/orbits.h"
#include "vulkan/bvh_builder.h"
#include "vulkan/capabilities.h"

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <shared/primitives.h>
#include <shared/sky.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>

#include "render_fp32.spv.h"
#include "render_fp32_clock.spv.h"
#include "render_fp64.spv.h"
#include "render_fp64_clock.spv.h"

namespace bendray {

using namespace gpu;

namespace {

// x = hi + lo (gpu_scene.h).
void split(double x, float& hi, float& lo) {
  hi = static_cast<float>(x);
  lo = static_cast<float>(x - static_cast<double>(hi));
}
void split(const dvec4& v, vec4& hi, vec4& lo) {
  for (int i = 0; i < 4; ++i) split(v[i], hi[i], lo[i]);
}
vec4 toVec4(const dvec3& v, double w) { return vec4(vec3(v), static_cast<float>(w)); }

// sRGB decoding (IEC 61966-2-1:1999): kernels/shared/sky.h.
using shared::srgbDecode;

// What each binding's buffer holds, for out-of-memory messages (vk::Buffer).
std::string bufferPurpose(int binding) {
  if (binding >= BR_BINDING_NODES_1 && binding < BR_BINDING_TRIANGLES_1)
    return fmt::format("the BVH node buffer (chunk {})", binding - BR_BINDING_NODES_1 + 1);
  if (binding >= BR_BINDING_TRIANGLES_1 && binding <= BR_BINDING_COUNT)
    return fmt::format("the triangle buffer (chunk {})", binding - BR_BINDING_TRIANGLES_1 + 1);
  static const char* const kNames[] = {"the scene parameters", "the mass buffer",     "the primitive buffer",
                                       "the material buffer",  "the light buffer",    "the BVH node buffer",
                                       "the triangle buffer",  "the instance buffer", "the star buffer",
                                       "the pixel buffer"};
  return binding >= 0 && binding <= BR_BINDING_PIXELS ? kNames[binding] : "a storage buffer";
}

}  // namespace

// The tightest dopri5 tolerance each precision can follow (docs/vulkan.md): below it the
// error estimate and the accumulated position are swamped by rounding.
double gpuToleranceFloor(VulkanPrecision precision) { return precision == VulkanPrecision::Fp64 ? 1e-12 : 1e-6; }

VulkanRenderer::VulkanRenderer(const Scene& scene, const VulkanOptions& options)
    : VulkanRenderer(makeRenderSetup(scene), options) {}

VulkanRenderer::VulkanRenderer(RenderSetup setup, const VulkanOptions& options)
    : scene_(std::move(setup.scene)),
      options_(options),
      model_(setup.model),
      spacetime_(std::move(setup.spacetime)),
      camera_(std::move(setup.camera)) {
  checkVulkanCapabilities(scene_);
  prepareScene();
  vk::ContextOptions co;
  co.device = options_.device >= 0 ? options_.device : scene_.vulkan.device;
  co.validation = options_.validation;
  co.needFloat64 = scene_.vulkan.precision == VulkanPrecision::Fp64;
  co.wantClock = options_.clock;
  co.forceStaging = options_.forceStaging;
  context_ = std::make_unique<vk::Context>(co);
  prepareBuffers();
}

VulkanRenderer::~VulkanRenderer() {
  kernel_.reset();
  buffers_.clear();
  skyTexture_.reset();
  context_.reset();
}

void VulkanRenderer::prepareScene() {
  const auto& terms = spacetime_->masses();

  // Analytic primitives (EmbreeScene::addAnalytic semantics and checks).
  const std::string file = scene_.file.string();
  Bounds3d finite;
  bool planes = false;
  for (std::size_t o = 0; o < scene_.objects.size(); ++o) {
    const ObjectSpec& spec = scene_.objects[o];
    GpuPrimitive p{};
    p.object = static_cast<int>(o);
    p.material = spec.material;
    Frame frame;
    switch (spec.type) {
      case ObjectKind::Sphere:
        if (!(spec.radius > 0)) throw InputError(file, spec.line, "objects.radius", "a sphere radius must be > 0");
        p.kind = BR_PRIM_SPHERE;
        p.centerRadius = toVec4(spec.center, spec.radius);
        finite.extend(spec.center - spec.radius);
        finite.extend(spec.center + spec.radius);
        break;
      case ObjectKind::Plane: {
        const double length = glm::length(spec.normal);
        if (!(length > 0)) throw InputError(file, spec.line, "objects.normal", "a plane normal must not be zero");
        p.kind = BR_PRIM_PLANE;
        frame = Frame::fromAxis(spec.normal / length);
        p.centerRadius = toVec4(spec.point, 0);
        planes = true;
        break;
      }
      case ObjectKind::Disk: {
        if (spec.around < 0 || spec.around >= static_cast<int>(scene_.spacetime.masses.size()))
          throw InputError(file, spec.line, "objects.around",
                           fmt::format("a disk lies around mass {}, but the scene has {} masses", spec.around,
                                       scene_.spacetime.masses.size()));
        if (!(spec.outer > spec.inner) || spec.inner < 0)
          throw InputError(file, spec.line, "objects.outer", "a disk needs 0 <= inner < outer");
        const MassSpec& mass = scene_.spacetime.masses[static_cast<std::size_t>(spec.around)];
        frame = Frame::fromAxis(mass.axis);
        p.kind = spec.shape == DiskShape::Sdf ? BR_PRIM_SDF_DISK : BR_PRIM_THIN_DISK;
        p.centerRadius = toVec4(mass.position, spec.outer);
        if (spec.shape == DiskShape::Sdf) {
          if (!(spec.thickness > 0))
            throw InputError(file, spec.line, "objects.thickness", "an sdf disk needs a thickness > 0");
        }
        finite.extend(mass.position - spec.outer);
        finite.extend(mass.position + spec.outer);
        break;
      }
      case ObjectKind::Mesh:
      case ObjectKind::Instances: continue;
    }
    p.axisInner = toVec4(frame.e3, spec.type == ObjectKind::Disk ? spec.inner : 0.0);
    p.e1Thickness = toVec4(frame.e1, spec.type == ObjectKind::Disk && spec.shape == DiskShape::Sdf ? 0.5 * spec.thickness : 0.0);
    p.e2 = toVec4(frame.e2, 0);
    primitives_.push_back(p);
  }
  if (const std::optional<Bounds3f> meshes = prepareMeshes()) {
    finite.extend(dvec3(meshes->lower));
    finite.extend(dvec3(meshes->upper));
  }

  // Influence regions.
  radii_ = bendray::influenceRadii(terms, influenceInput(scene_, terms, camera_->pixelAngle(), {finite, planes}));

  // Masses.
  Bounds3d world = finite;
  for (std::size_t i = 0; i < terms.size(); ++i) {
    const MassTerm& m = terms[i];
    GpuMass g{};
    split(dvec4(m.center, m.mass), g.centerHi, g.centerLo);
    split(m.a, g.spin.x, g.spin.y);
    split(m.captureRadius, g.spin.z, g.spin.w);
    split(dvec4(m.frame.e1, 0), g.frameHi[0], g.frameLo[0]);
    split(dvec4(m.frame.e2, 0), g.frameHi[1], g.frameLo[1]);
    split(dvec4(m.frame.e3, 0), g.frameHi[2], g.frameLo[2]);
    const double rPlus = spacetime_->isNewtonian() ? 2.0 * std::abs(m.mass)
                                                   : (m.captureRadius > 0 ? horizonRadius(m.mass, m.a / m.mass) : 0.0);
    g.radii = vec4(static_cast<float>(m.captureRadius), static_cast<float>(m.bodyRadius), static_cast<float>(radii_[i]),
                   static_cast<float>(rPlus));
    g.object = m.object;
    masses_.push_back(g);
    world.extend(m.center - radii_[i]);
    world.extend(m.center + radii_[i]);
  }

  for (const Material& m : scene_.materials) {
    GpuMaterial g{};
    g.color = toVec4(m.color, m.emission);
    g.type = m.type == MaterialKind::Diffuse ? BR_MAT_DIFFUSE : m.type == MaterialKind::Mirror ? BR_MAT_MIRROR : BR_MAT_EMISSIVE;
    materials_.push_back(g);
  }
  if (materials_.empty()) materials_.push_back(GpuMaterial{});
  for (const Light& l : scene_.lights) lights_.push_back({toVec4(l.position, 1), toVec4(l.intensity, 0)});

  // Camera: the tetrad on the CPU (observer.cpp), as covariant basis vectors.
  const Tetrad& t = camera_->tetrad();
  const dmat4& g = t.metric;
  const dvec4 cov[4] = {g * (-t.u), g * t.right, g * t.up, g * t.forward};
  const dvec4 con[4] = {t.u, t.right, t.up, t.forward};
  for (int c = 0; c < 4; ++c) {
    split(cov[c], params_.covariantHi[c], params_.covariantLo[c]);
    split(con[c], params_.contravariantHi[c], params_.contravariantLo[c]);
  }
  split(t.position, params_.cameraHi, params_.cameraLo);
  const double tanHalf = std::tan(0.5 * scene_.camera.fov * kPi / 180.0);
  params_.image = vec4(static_cast<float>(scene_.render.width), static_cast<float>(scene_.render.height),
                       static_cast<float>(tanHalf),
                       static_cast<float>(static_cast<double>(scene_.render.width) / scene_.render.height));
  if (world.empty()) world = {dvec3(-1.0), dvec3(1.0)};
  const dvec3 worldCenter = 0.5 * (world.lower + world.upper);
  params_.world = toVec4(worldCenter, 0.5 * glm::length(world.upper - world.lower) * 1.0001);
  params_.limits = vec4(static_cast<float>(scene_.integrator.step), static_cast<float>(scene_.vulkan.uniformStep), 1e-2f, 0);
  params_.footprint = vec4(static_cast<float>(0.5 * camera_->pixelAngle()), static_cast<float>(camera_->pixelAngle()),
                           static_cast<float>(shared::kPlaneExtent), static_cast<float>(shared::kSdfTolerance));
  // Inside regions: dopri5 at the scene's tolerance (no tighter than the precision
  // follows) when the scene asks for dopri5, fixed rk4 steps for every fixed-step method.
  // The segment tolerance is the CPU renderer's (cpu_renderer.cpp), a quarter of it when
  // derived from the pixel footprint: the kernel intersects the chord itself where the CPU
  // refines the hit on the curve, so its chords must stay closer to the curve (with the
  // CPU's value, 0.7 % of the pixels of the 1000-bunny scene changed fate at silhouettes).
  const double tolerance = scene_.integrator.method == IntegratorKind::Dopri5
                               ? std::max(scene_.integrator.tolerance, gpuToleranceFloor(scene_.vulkan.precision))
                               : 0.0;
  double segment = scene_.integrator.segmentTolerance;
  if (segment <= 0) segment = 0.25 * footprintSegmentTolerance(scene_, *spacetime_, *camera_);
  params_.control = vec4(static_cast<float>(tolerance), static_cast<float>(segment), 0, 0);
  const bool anyGeometry = !finite.empty() || planes;
  params_.geometryLower = finite.empty() ? vec4(0, 0, 0, anyGeometry ? 1 : 0) : toVec4(finite.lower, 1);
  params_.geometryUpper = finite.empty() ? vec4(0, 0, 0, planes ? 1 : 0) : toVec4(finite.upper, planes ? 1 : 0);
  params_.model = model_ == ModelKind::Flat ? BR_MODEL_FLAT
                  : model_ == ModelKind::Newtonian ? BR_MODEL_NEWTONIAN
                                                   : BR_MODEL_KERR_SCHILD;
  params_.mode = scene_.vulkan.mode == VulkanMode::Uniform ? BR_MODE_UNIFORM : BR_MODE_ADAPTIVE;
  params_.massCount = static_cast<int>(masses_.size());
  params_.primitiveCount = static_cast<int>(primitives_.size());
  params_.materialCount = static_cast<int>(materials_.size());
  params_.lightCount = static_cast<int>(lights_.size());
  params_.instanceCount = static_cast<int>(instances_.size());
  params_.maxSteps = scene_.integrator.maxSteps;
  params_.loopProbe = 2;
  params_.maxBounces = scene_.render.maxBounces;
  params_.samples = scene_.render.samples;
  params_.seedLo = static_cast<int>(static_cast<std::uint32_t>(scene_.render.seed & 0xffffffffu));
  params_.seedHi = static_cast<int>(static_cast<std::uint32_t>(scene_.render.seed >> 32));
  prepareBackground();
}

std::optional<Bounds3f> VulkanRenderer::prepareMeshes() {
  params_.tlasRoot = 0;
  std::vector<GpuTriangle> normalRecords;
  struct Placement {
    GpuInstance instance;
    Bounds3f box;
  };
  std::vector<Placement> placements;
  const std::string file = scene_.file.string();
  for (std::size_t o = 0; o < scene_.objects.size(); ++o) {
    const ObjectSpec& spec = scene_.objects[o];
    if (spec.type != ObjectKind::Mesh && spec.type != ObjectKind::Instances) continue;
    if (spec.type == ObjectKind::Instances && spec.instances.empty()) continue;
    const bool plain = spec.type == ObjectKind::Mesh;
    if (plain && (!(std::abs(glm::determinant(dmat3(spec.transform))) > 0) || !std::isfinite(glm::determinant(spec.transform))))
      throw InputError(file, spec.line, "objects.transform", "the mesh transform is singular or not finite");
    for (const dmat4& m : spec.instances)
      if (!(std::abs(glm::determinant(dmat3(m))) > 0) || !std::isfinite(glm::determinant(m)))
        throw InputError(file, spec.line, "objects.instances", "an instance matrix is singular or not finite");
    const TriangleMesh mesh = loadObjectMesh(spec);
    // Plain meshes in world space (the transform baked in, as the CPU does); instanced
    // meshes once, in object space.
    const dmat4 toSpace = plain ? spec.transform : dmat4(1.0);
    const dmat3 normalMatrix = glm::transpose(glm::inverse(dmat3(toSpace)));
    std::vector<vec3> positions(mesh.positions.size());
    for (std::size_t v = 0; v < positions.size(); ++v) positions[v] = vec3(dvec3(toSpace * dvec4(dvec3(mesh.positions[v]), 1.0)));
    const bool normals = mesh.normals.size() == mesh.positions.size();
    std::vector<Bounds3f> boxes(mesh.triangles.size());
    std::vector<GpuTriangle> tris(mesh.triangles.size()), triNormals(normals ? mesh.triangles.size() : 0);
    for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
      const glm::uvec3 tri = mesh.triangles[k];
      const vec3 a = positions[tri.x], b = positions[tri.y], c = positions[tri.z];
      boxes[k].lower = glm::min(a, glm::min(b, c));
      boxes[k].upper = glm::max(a, glm::max(b, c));
      GpuTriangle& g = tris[k];
      g.v0 = vec4(a, std::bit_cast<float>(-1)), g.v1 = vec4(b, 0), g.v2 = vec4(c, 0);
      if (normals) {
        vec4* out[3] = {&triNormals[k].v0, &triNormals[k].v1, &triNormals[k].v2};
        for (int corner = 0; corner < 3; ++corner) {
          const dvec3 n = normalMatrix * dvec3(mesh.normals[tri[corner]]);
          const double len = glm::length(n);
          *out[corner] = vec4(len > 0 ? vec3(n / len) : vec3(0.0f), 0.0f);
        }
      }
    }
    std::vector<int> order;
    const int offset = static_cast<int>(triangles_.size());
    const BvhRoot root = buildBvh(boxes, offset, nodes_, order);
    for (int k : order) {
      triangles_.push_back(tris[static_cast<std::size_t>(k)]);
      if (!normals) continue;
      // The normal record's index among normal records for now; offset past the vertex
      // records once every mesh is in (below).
      triangles_.back().v0.w = std::bit_cast<float>(static_cast<int>(normalRecords.size()));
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
  const int vertexRecords = static_cast<int>(triangles_.size());
  for (GpuTriangle& t : triangles_)
    if (const int n = std::bit_cast<int>(t.v0.w); n >= 0) t.v0.w = std::bit_cast<float>(vertexRecords + n);
  triangles_.insert(triangles_.end(), normalRecords.begin(), normalRecords.end());
  if (placements.empty()) return std::nullopt;
  std::vector<Bounds3f> boxes;
  for (const Placement& p : placements) boxes.push_back(p.box);
  std::vector<int> order;
  const BvhRoot tlas = buildBvh(boxes, 0, nodes_, order);
  params_.tlasRoot = tlas.ref;
  for (int k : order) instances_.push_back(placements[static_cast<std::size_t>(k)].instance);
  return tlas.box;
}

void VulkanRenderer::prepareBackground() {
  const BackgroundSettings& b = scene_.background;
  params_.skyWidth = 1;
  params_.skyHeight = 1;
  sky_.assign(1, vec4(0.0f));
  skyImage_.assign(1, vec4(0.0f));
  params_.background1.w = static_cast<float>(b.intensity);
  switch (b.type) {
    case BackgroundKind::Color:
      params_.backgroundKind = BR_BACKGROUND_COLOR;
      params_.background0 = toVec4(b.color * b.intensity, 0);
      return;
    case BackgroundKind::Checker:
      if (!(b.checkerSize > 0)) throw InputError(scene_.file.string(), 0, "background.size", "must be > 0 (degrees)");
      params_.backgroundKind = BR_BACKGROUND_CHECKER;
      params_.background0 = toVec4(b.color * b.intensity, b.checkerSize);
      params_.background1 = toVec4(b.color2 * b.intensity, b.intensity);
      return;
    case BackgroundKind::Stars: {
      // The CPU's star field (star_field.h), uploaded: kCellCount + 1 cell starts, then
      // two texels per star (direction; tint x flux). The kernel sums the same kernels.
      if (!(b.starDensity >= 0) || !std::isfinite(b.starDensity))
        throw InputError(scene_.file.string(), 0, "background.density", "must be finite and >= 0");
      const StarField field(b.starDensity, 1.0);
      params_.backgroundKind = BR_BACKGROUND_STARS;
      params_.background0 = vec4(0.0f);
      params_.skyWidth = StarField::kCellsPerFaceEdge;
      params_.skyHeight = static_cast<int>(field.stars().size());
      sky_.clear();
      for (int start : field.cellStart()) sky_.push_back(vec4(static_cast<float>(start), 0, 0, 0));
      for (const Star& star : field.stars()) {
        sky_.push_back(toVec4(star.direction, 0));
        sky_.push_back(toVec4(star.tint * star.flux, 0));
      }
      return;
    }
    case BackgroundKind::Image: break;
  }
  params_.backgroundKind = BR_BACKGROUND_IMAGE;
  auto in = OIIO::ImageInput::open(b.path.string());
  if (!in)
    throw InputError(scene_.file.string(), 0, "background.path",
                     fmt::format("'{}': cannot read the image ({})", b.path.string(), OIIO::geterror()));
  const OIIO::ImageSpec spec = in->spec();
  if (spec.width != 2 * spec.height)
    throw RuntimeError(fmt::format("the Vulkan backend reads equirectangular skies only (width = 2 x height); '{}' is "
                                   "{} x {}: use --backend cpu",
                                   b.path.string(), spec.width, spec.height));
  const int channels = spec.nchannels;
  std::vector<float> pixels(static_cast<std::size_t>(spec.width) * spec.height * channels);
  if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, pixels.data()))
    throw RuntimeError(fmt::format("cannot read the pixels of '{}': {}", b.path.string(), in->geterror()));
  const bool srgb = !spec.format.is_floating_point();
  skyImage_.assign(static_cast<std::size_t>(spec.width) * spec.height, vec4(0.0f));
  for (std::size_t k = 0; k < skyImage_.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      const float v = pixels[k * channels + (channels >= 3 ? c : 0)];
      skyImage_[k][c] = srgb ? srgbDecode(v) : v;
    }
  params_.skyWidth = spec.width;
  params_.skyHeight = spec.height;
  // environment_map.cpp: look up the map at the world direction turned by -rotation.
  const double theta = b.rotation * kPi / 180.0;
  const double c = std::cos(theta), s = std::sin(theta);
  params_.worldToSky = mat4(glm::mat3(dmat3(dvec3(c, 0, s), dvec3(0, 1, 0), dvec3(-s, 0, c))));
}

int gpuChunkShift(std::size_t count, std::size_t elementBytes, std::uint64_t limitBytes) {
  constexpr int kWhole = 30;
  if (count * elementBytes <= limitBytes || count <= 1) return kWhole;
  int shift = 0;
  while (shift < kWhole && (static_cast<std::uint64_t>(elementBytes) << (shift + 1)) <= limitBytes) ++shift;
  while (shift < kWhole && (std::size_t{1} << shift) * BR_CHUNKS < count) ++shift;
  return shift;
}

void VulkanRenderer::prepareBuffers() {
  buffers_.resize(BR_BINDING_COUNT + 1);
  // Scene data in device-local memory (staged where the host cannot map it), the pixels
  // written there and read back (vk::Placement).
  auto make = [&](int binding, const void* data, std::size_t bytes) {
    const vk::Placement where = binding == BR_BINDING_PIXELS ? vk::Placement::Readback : vk::Placement::Upload;
    buffers_[static_cast<std::size_t>(binding)] =
        std::make_unique<vk::Buffer>(*context_, bytes, bufferPurpose(binding), where);
    buffers_[static_cast<std::size_t>(binding)]->upload(data, bytes);
  };
  auto vecBytes = [](const auto& v) { return v.size() * sizeof(v[0]); };
  std::uint64_t limit = std::min(context_->maxStorageBufferRange(), context_->maxAllocationBytes());
  if (options_.chunkBytes > 0) limit = std::min<std::uint64_t>(limit, options_.chunkBytes);
  params_.nodeChunkShift = gpuChunkShift(nodes_.size(), sizeof(GpuBvhNode), limit);
  params_.triangleChunkShift = gpuChunkShift(triangles_.size(), sizeof(GpuTriangle), limit);
  // The buffers of a split array (chunk 0 always, even empty), their count returned; the
  // kernel binds chunks past the array's end to chunk 0's buffer.
  auto makeChunks = [&](int first, int rest, const auto& v, int shift) {
    const std::size_t per = std::size_t{1} << shift;
    int made = 0;
    for (std::size_t begin = 0; made == 0 || (made < BR_CHUNKS && begin < v.size()); begin += per, ++made) {
      const std::size_t end = std::min(v.size(), begin + per);
      make(made == 0 ? first : rest + made - 1, v.data() + begin, (end - begin) * sizeof(v[0]));
    }
    return made;
  };
  make(BR_BINDING_PARAMS, &params_, sizeof(params_));
  make(BR_BINDING_MASSES, masses_.data(), vecBytes(masses_));
  make(BR_BINDING_PRIMITIVES, primitives_.data(), vecBytes(primitives_));
  make(BR_BINDING_MATERIALS, materials_.data(), vecBytes(materials_));
  make(BR_BINDING_LIGHTS, lights_.data(), vecBytes(lights_));
  nodeChunks_ = makeChunks(BR_BINDING_NODES, BR_BINDING_NODES_1, nodes_, params_.nodeChunkShift);
  triangleChunks_ = makeChunks(BR_BINDING_TRIANGLES, BR_BINDING_TRIANGLES_1, triangles_, params_.triangleChunkShift);
  // On the device now and not read again: a large mesh's flattened BVH and triangles
  // would otherwise stay in host memory for the renderer's life.
  std::vector<GpuBvhNode>().swap(nodes_);
  std::vector<GpuTriangle>().swap(triangles_);
  make(BR_BINDING_INSTANCES, instances_.data(), vecBytes(instances_));
  make(BR_BINDING_SKY, sky_.data(), vecBytes(sky_));
  const std::size_t pixels = static_cast<std::size_t>(scene_.render.width) * scene_.render.height;
  make(BR_BINDING_PIXELS, nullptr, pixels * sizeof(GpuPixel));
  const bool imageSky = params_.backgroundKind == BR_BACKGROUND_IMAGE;
  skyTexture_ = std::make_unique<vk::Image>(*context_, imageSky ? params_.skyWidth : 1, imageSky ? params_.skyHeight : 1,
                                            &skyImage_[0][0], "the sky image");
  std::vector<vec4>().swap(skyImage_);  // on the device now: the host copy is not read again

  const bool fp64 = scene_.vulkan.precision == VulkanPrecision::Fp64;
  std::vector<std::uint32_t> bindings;
  for (std::uint32_t b = BR_BINDING_PARAMS; b <= BR_BINDING_PIXELS; ++b) bindings.push_back(b);
  for (std::uint32_t b = BR_BINDING_NODES_1; b <= BR_BINDING_COUNT; ++b) bindings.push_back(b);
  clocked_ = options_.clock && context_->shaderClock();
  const auto makeKernel = [&](const std::uint32_t* code, std::size_t bytes) {
    kernel_ = std::make_unique<vk::ComputeKernel>(*context_, code, bytes, bindings,
                                                  static_cast<std::uint32_t>(sizeof(GpuPush)),
                                                  std::vector<std::uint32_t>{BR_BINDING_SKY_IMAGE});
  };
  if (fp64 && clocked_)
    makeKernel(kRenderFp64ClockSpv, sizeof(kRenderFp64ClockSpv));
  else if (fp64)
    makeKernel(kRenderFp64Spv, sizeof(kRenderFp64Spv));
  else if (clocked_)
    makeKernel(kRenderFp32ClockSpv, sizeof(kRenderFp32ClockSpv));
  else
    makeKernel(kRenderFp32Spv, sizeof(kRenderFp32Spv));
  for (std::uint32_t b : bindings) {
    // An unused chunk binding (only chunks have no buffer of their own) takes chunk 0's.
    const std::uint32_t chunk0 = b < BR_BINDING_TRIANGLES_1 ? BR_BINDING_NODES : BR_BINDING_TRIANGLES;
    kernel_->bind(b, buffers_[b] ? *buffers_[b] : *buffers_[chunk0]);
  }
  kernel_->bind(BR_BINDING_SKY_IMAGE, *skyTexture_);
}

std::string loopCapWarning(const VulkanStats& stats) {
  if (stats.loopCapPixels <= 0) return "";
  std::int64_t pixels = 0;
  for (std::int64_t n : stats.fates) pixels += n;
  return fmt::format(
      "{} of {} pixels were cut short by {}, which ends a shader invocation's loops after 65535 passes in all: "
      "their rays end as budget exhausted whatever integrator.max_steps, and their shading may be wrong; render "
      "this scene with --backend cpu, on a GPU, or with fewer steps a ray (docs/vulkan.md, \"Lavapipe's loop cap\")",
      stats.loopCapPixels, pixels, stats.device);
}

// The lanes of a subgroup run in lock-step, so a subgroup integrates as long as its
// longest ray. Invocations map to subgroups in local-index order (x + BR_LOCAL_SIZE * y
// within a workgroup); lanes past the image edge count as idle.
double laneOccupancy(const Film& film, const std::vector<std::pair<int, int>>& bands, int subgroup) {
  constexpr int L = BR_LOCAL_SIZE * BR_LOCAL_SIZE;
  BENDRAY_CHECK(subgroup > 0, "a subgroup has lanes");
  const int w = film.width();
  double work = 0, slots = 0;
  for (const auto& [y0, rows] : bands)
    for (int gy = 0; gy < rows; gy += BR_LOCAL_SIZE)
      for (int gx = 0; gx < w; gx += BR_LOCAL_SIZE)
        for (int k = 0; k < L; k += subgroup) {
          const int lanes = std::min(subgroup, L - k);
          double sum = 0, most = 0;
          for (int idx = k; idx < k + lanes; ++idx) {
            const int x = gx + idx % BR_LOCAL_SIZE, y = gy + idx / BR_LOCAL_SIZE;
            if (x >= w || y >= rows) continue;
            const double steps = film.at(Aov::Steps, x, y0 + y);
            sum += steps;
            most = std::max(most, steps);
          }
          work += sum;
          slots += most * lanes;
        }
  return slots > 0 ? work / slots : 1.0;
}

Film VulkanRenderer::render(VulkanStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  const int w = scene_.render.width, h = scene_.render.height;
  VulkanStats st;
  st.device = context_->info().name;
  st.tolerance = params_.control.x;
  const auto groups = [](int n) { return static_cast<std::uint32_t>((n + BR_LOCAL_SIZE - 1) / BR_LOCAL_SIZE); };
  // Bands are whole rows of workgroups (a multiple of BR_LOCAL_SIZE rows) except the last,
  // so no workgroup straddles a band edge with idle lanes.
  const auto wholeGroups = [](int r) { return std::max((r + BR_LOCAL_SIZE - 1) / BR_LOCAL_SIZE, 1) * BR_LOCAL_SIZE; };
  const auto fitting = [&](double msPerRow) {
    return static_cast<int>(std::clamp(std::floor(options_.dispatchMs / std::max(msPerRow, 1e-6)), 1.0, static_cast<double>(h)));
  };
  int rows = msPerRow_ > 0 ? wholeGroups(fitting(msPerRow_)) : wholeGroups((std::max(options_.firstBandPixels, 1) + w - 1) / w);
  const int samples = scene_.render.samples;
  const int perDispatch = options_.samplesPerDispatch > 0 ? std::min(options_.samplesPerDispatch, samples)
                          : context_->info().type == "CPU" ? 1
                                                           : samples;
  st.samplesPerDispatch = perDispatch;
  double slowest = 0;
  std::vector<std::pair<int, int>> bands;  // first row, rows
  for (int y = 0; y < h;) {
    rows = std::min(rows, h - y);
    // The band's samples, perDispatch at a time; its rows are sized by its slowest
    // dispatch.
    double ms = 0;
    for (int s = 0; s < samples; s += perDispatch) {
      if (interruptFlag()) throw RuntimeError("interrupted");
      GpuPush push{0, y, w, rows, s, std::min(samples, s + perDispatch)};
      const double dispatchMs = kernel_->dispatch(groups(w), groups(rows), &push);
      st.gpuMs += dispatchMs;
      ++st.tiles;
      ms = std::max(ms, dispatchMs);
    }
    bands.emplace_back(y, rows);
    y += rows;
    const double msPerRow = ms / rows;
    slowest = std::max(slowest, msPerRow);
    rows = wholeGroups(std::min(fitting(msPerRow), rows * std::max(options_.bandGrowth, 1)));
  }
  msPerRow_ = slowest;
  const auto readStart = std::chrono::steady_clock::now();
  buffers_[BR_BINDING_PIXELS]->download();
  st.readbackMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - readStart).count();
  st.readbackStaged = buffers_[BR_BINDING_PIXELS]->staged();
  const auto* out = static_cast<const GpuPixel*>(buffers_[BR_BINDING_PIXELS]->data());
  Film film(w, h);
  const std::size_t pixels = static_cast<std::size_t>(w) * h;
  st.clocked = clocked_;
  st.pixelStepsOutside.resize(pixels);
  if (clocked_) st.pixelCycles.resize(pixels);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * w + i;
      const GpuPixel& g = out[k];
      PixelResult p;
      p.color = dvec3(vec3(g.color));
      p.alpha = g.color.w;
      int raw = static_cast<int>(g.fate);
      if (raw >= BR_FATE_LOOP_CAP) {
        raw -= BR_FATE_LOOP_CAP;
        ++st.loopCapPixels;
      }
      const int fate = std::clamp(raw, 0, kFateCount - 1);
      p.fate = static_cast<Fate>(fate);
      p.id = static_cast<int>(g.id);
      p.steps = g.steps;
      p.escape = dvec3(vec3(g.escape));
      p.constraint = g.escape.w;
      p.hit = dvec3(vec3(g.hit));
      film.set(i, j, p);
      ++st.fates[static_cast<std::size_t>(fate)];
      st.steps += static_cast<std::int64_t>(g.steps);
      st.stepsInside += static_cast<std::int64_t>(g.hit.w);
      st.rejected += static_cast<std::int64_t>(g.cycles.w);
      st.queries += static_cast<std::int64_t>(g.queries);
      st.pixelStepsOutside[k] = g.steps - g.hit.w;
      if (clocked_) {
        st.cyclesTotal += g.cycles.x;
        st.cyclesQueries += g.cycles.y;
        st.cyclesSteps += g.cycles.z;
        st.pixelCycles[k] = g.cycles.x;
      }
    }
  st.subgroupSize = static_cast<int>(context_->subgroupSize());
  st.laneOccupancy = laneOccupancy(film, bands, st.subgroupSize);
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  st.influenceRadii = radii_;
  st.validationErrors = context_->validationErrors();
  st.validationWarnings = context_->validationWarnings();
  film.metadata["bendray:backend"] = "vulkan";
  film.metadata["bendray:device"] = st.device;
  film.metadata["bendray:model"] = toString(model_);
  film.metadata["bendray:vulkan_mode"] = scene_.vulkan.mode == VulkanMode::Uniform ? "uniform" : "adaptive";
  film.metadata["bendray:vulkan_precision"] = scene_.vulkan.precision == VulkanPrecision::Fp64 ? "fp64" : "fp32";
  film.metadata["bendray:gpu_ms"] = fmt::format("{:.3f}", st.gpuMs);
  film.metadata["bendray:lane_occupancy"] = fmt::format("{:.4f}", st.laneOccupancy);
  film.metadata["bendray:seconds"] = fmt::format("{:.6f}", st.seconds);
  film.metadata["bendray:steps"] = std::to_string(st.steps);
  film.metadata["bendray:segment_queries"] = std::to_string(st.queries);
  film.metadata["bendray:loop_cap_pixels"] = std::to_string(st.loopCapPixels);
  film.metadata["bendray:version"] = BENDRAY_VERSION;
  film.metadata["bendray:pixel_angle"] = fmt::format("{:.17g}", camera_->pixelAngle());
  film.metadata["bendray:camera_position"] = fmt::format("{:.17g},{:.17g},{:.17g}", scene_.camera.position.x,
                                                         scene_.camera.position.y, scene_.camera.position.z);
  if (stats) *stats = st;
  return film;
}

}  // namespace bendray
