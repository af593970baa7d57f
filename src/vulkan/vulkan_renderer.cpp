#include "vulkan/vulkan_renderer.h"

#include "core/error.h"
#include "core/progress.h"
#include "render/render_setup.h"
#include "vulkan/capabilities.h"

#include <fmt/format.h>
#include <shared/display.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "render_fp32.spv.h"
#include "render_fp32_clock.spv.h"
#include "render_fp64.spv.h"
#include "render_fp64_clock.spv.h"

namespace bendray {

using namespace gpu;

namespace {

// What each binding's buffer holds, for out-of-memory messages (vk::Buffer).
std::string bufferPurpose(int binding) {
  if (binding == BR_BINDING_RAY_REALS) return "the ray-state buffer (reals)";
  if (binding == BR_BINDING_RAY_WORDS) return "the ray-state buffer (words)";
  if (binding == BR_BINDING_LIVE) return "the live-ray lists";
  if (binding >= BR_BINDING_NODES_1 && binding < BR_BINDING_TRIANGLES_1)
    return fmt::format("the BVH node buffer (chunk {})", binding - BR_BINDING_NODES_1 + 1);
  if (binding >= BR_BINDING_TRIANGLES_1 && binding < BR_BINDING_PIXELS_1)
    return fmt::format("the triangle buffer (chunk {})", binding - BR_BINDING_TRIANGLES_1 + 1);
  if (binding >= BR_BINDING_PIXELS_1 && binding <= BR_BINDING_LAST_CHUNK)
    return fmt::format("the pixel buffer (chunk {})", binding - BR_BINDING_PIXELS_1 + 1);
  static const char* const kNames[] = {
      "the scene parameters", "the mass buffer",     "the primitive buffer", "the material buffer",
      "the light buffer",     "the BVH node buffer", "the triangle buffer",  "the instance buffer",
      "the star buffer",      "the pixel buffer"};
  return binding >= 0 && binding <= BR_BINDING_PIXELS ? kNames[binding] : "a storage buffer";
}

// The binding of pixel chunk c (gpu_scene.h, BR_CHUNKS).
int pixelChunkBinding(int c) { return c == 0 ? BR_BINDING_PIXELS : BR_BINDING_PIXELS_1 + c - 1; }

}  // namespace

VulkanRenderer::VulkanRenderer(const Scene& scene, const VulkanOptions& options)
    : VulkanRenderer(makeRenderSetup(scene), options) {}

VulkanRenderer::VulkanRenderer(RenderSetup setup, const VulkanOptions& options)
    : scene_(std::move(setup.scene)), options_(options), model_(setup.model),
      spacetime_(std::move(setup.spacetime)), camera_(std::move(setup.camera)) {
  checkVulkanCapabilities(scene_);
  gpu_ = buildGpuScene(scene_, model_, *spacetime_, *camera_);
  vk::ContextOptions co;
  co.device = options_.device >= 0 ? options_.device : scene_.vulkan.device;
  co.validation = options_.validation;
  co.needFloat64 = scene_.vulkan.precision == VulkanPrecision::Fp64;
  co.wantClock = options_.clock;
  co.forceStaging = options_.forceStaging;
  co.instanceExtensions = options_.instanceExtensions;
  co.deviceExtensions = options_.deviceExtensions;
  context_ = std::make_unique<vk::Context>(co);
  prepareBuffers();
}

VulkanRenderer::~VulkanRenderer() {
  kernel_.reset();
  buffers_.clear();
  pixelBuffers_.clear();
  skyTexture_.reset();
  context_.reset();
}

int gpuChunkShift(std::size_t count, std::size_t elementBytes, std::uint64_t limitBytes) {
  constexpr int kWhole = 30;
  if (count * elementBytes <= limitBytes || count <= 1) return kWhole;
  int shift = 0;
  while (shift < kWhole && (static_cast<std::uint64_t>(elementBytes) << (shift + 1)) <= limitBytes)
    ++shift;
  while (shift < kWhole && (std::size_t{1} << shift) * BR_CHUNKS < count) ++shift;
  return shift;
}

// BENDRAY_VK_PASSES: a whole number of walk passes per dispatch, 0 for no bound.
int passBudgetFromEnvironment() {
  const char* text = std::getenv("BENDRAY_VK_PASSES");
  if (!text || !*text) return -1;
  char* end = nullptr;
  const long value = std::strtol(text, &end, 10);
  if (*end != '\0' || value < 0 || value > 1000000000)
    throw InputError("", 0, "BENDRAY_VK_PASSES",
                     fmt::format("'{}' is not a whole number of passes (0: no bound)", text));
  return static_cast<int>(value);
}

void VulkanRenderer::prepareBuffers() {
  buffers_.resize(BR_BINDING_LIVE + 1);
  // Scene data in device-local memory (staged where the host cannot map it; vk::Placement).
  auto make = [&](int binding, const void* data, std::size_t bytes) {
    buffers_[static_cast<std::size_t>(binding)] = std::make_unique<vk::Buffer>(
        *context_, bytes, bufferPurpose(binding), vk::Placement::Upload);
    buffers_[static_cast<std::size_t>(binding)]->upload(data, bytes);
  };
  auto vecBytes = [](const auto& v) { return v.size() * sizeof(v[0]); };
  const std::uint64_t limit = chunkLimit();
  gpu_.params.nodeChunkShift = gpuChunkShift(gpu_.nodes.size(), sizeof(GpuBvhNode), limit);
  gpu_.params.triangleChunkShift = gpuChunkShift(gpu_.triangles.size(), sizeof(GpuTriangle), limit);
  // The buffers of a split array (chunk 0 always, even empty), their count returned; the
  // kernel binds chunks past the array's end to chunk 0's buffer.
  auto makeChunks = [&](int first, int rest, const auto& v, int shift) {
    const std::size_t per = std::size_t{1} << shift;
    int made = 0;
    for (std::size_t begin = 0; made == 0 || (made < BR_CHUNKS && begin < v.size());
         begin += per, ++made) {
      const std::size_t end = std::min(v.size(), begin + per);
      make(made == 0 ? first : rest + made - 1, v.data() + begin, (end - begin) * sizeof(v[0]));
    }
    return made;
  };
  make(BR_BINDING_PARAMS, &gpu_.params, sizeof(gpu_.params));
  make(BR_BINDING_MASSES, gpu_.masses.data(), vecBytes(gpu_.masses));
  make(BR_BINDING_PRIMITIVES, gpu_.primitives.data(), vecBytes(gpu_.primitives));
  make(BR_BINDING_MATERIALS, gpu_.materials.data(), vecBytes(gpu_.materials));
  make(BR_BINDING_LIGHTS, gpu_.lights.data(), vecBytes(gpu_.lights));
  nodeChunks_ =
      makeChunks(BR_BINDING_NODES, BR_BINDING_NODES_1, gpu_.nodes, gpu_.params.nodeChunkShift);
  triangleChunks_ = makeChunks(BR_BINDING_TRIANGLES, BR_BINDING_TRIANGLES_1, gpu_.triangles,
                               gpu_.params.triangleChunkShift);
  // On the device now and not read again: a large mesh's flattened BVH and triangles
  // would otherwise stay in host memory for the renderer's life.
  std::vector<GpuBvhNode>().swap(gpu_.nodes);
  std::vector<GpuTriangle>().swap(gpu_.triangles);
  make(BR_BINDING_INSTANCES, gpu_.instances.data(), vecBytes(gpu_.instances));
  make(BR_BINDING_SKY, gpu_.sky.data(), vecBytes(gpu_.sky));
  const std::size_t pixels = static_cast<std::size_t>(scene_.render.width) * scene_.render.height;
  makePixelBuffers(pixels);
  // The ray-state slots: one per pixel of the largest band, as many as the buffers' limit
  // holds (a real column of each field: BR_RAY_REALS of them), whole rows of workgroups.
  const bool fp64State = scene_.vulkan.precision == VulkanPrecision::Fp64;
  const std::size_t realBytes = fp64State ? sizeof(double) : sizeof(float);
  const int w = scene_.render.width;
  std::size_t slots = std::min<std::size_t>(
      pixels, static_cast<std::size_t>(
                  std::min(context_->maxStorageBufferRange(), context_->maxAllocationBytes()) /
                  (BR_RAY_REALS * std::max(realBytes, sizeof(std::uint32_t)))));
  if (options_.rayCapacity > 0)
    slots = std::min<std::size_t>(slots, static_cast<std::size_t>(options_.rayCapacity));
  std::size_t slotRows = std::max<std::size_t>(slots / static_cast<std::size_t>(w), 1);
  if (slotRows < static_cast<std::size_t>(scene_.render.height))
    slotRows = std::max<std::size_t>(slotRows / BR_LOCAL_SIZE * BR_LOCAL_SIZE, BR_LOCAL_SIZE);
  rayCapacity_ = static_cast<int>(slotRows * static_cast<std::size_t>(w));
  const auto makeDevice = [&](int binding, std::size_t bytes, vk::Placement where) {
    buffers_[static_cast<std::size_t>(binding)] =
        std::make_unique<vk::Buffer>(*context_, bytes, bufferPurpose(binding), where);
  };
  const std::size_t capacity = static_cast<std::size_t>(rayCapacity_);
  makeDevice(BR_BINDING_RAY_REALS, BR_RAY_REALS * realBytes * capacity, vk::Placement::Device);
  makeDevice(BR_BINDING_RAY_WORDS, BR_RAY_WORDS * sizeof(std::uint32_t) * capacity,
             vk::Placement::Device);
  // The live lists' counts are read and zeroed by the host between dispatches.
  makeDevice(BR_BINDING_LIVE, sizeof(GpuLiveHeader) + 2 * sizeof(std::uint32_t) * capacity,
             vk::Placement::Host);
  int budget = options_.passesPerDispatch;
  if (budget == 0) {
    const int fromEnvironment = passBudgetFromEnvironment();
    budget = fromEnvironment >= 0                           ? fromEnvironment
             : context_->info().kind == vk::DeviceKind::Cpu ? kCpuPassBudget
                                                            : kGpuPassBudget;
  }
  passBudget_ = std::max(budget, 0);
  const bool imageSky = gpu_.params.backgroundKind == BR_BACKGROUND_IMAGE;
  skyTexture_ = std::make_unique<vk::Image>(*context_, imageSky ? gpu_.params.skyWidth : 1,
                                            imageSky ? gpu_.params.skyHeight : 1,
                                            &gpu_.skyImage[0][0], "the sky image");
  std::vector<vec4>().swap(gpu_.skyImage);  // on the device now: the host copy is not read again

  const bool fp64 = scene_.vulkan.precision == VulkanPrecision::Fp64;
  std::vector<std::uint32_t> bindings;
  for (std::uint32_t b = BR_BINDING_PARAMS; b <= BR_BINDING_PIXELS; ++b) bindings.push_back(b);
  for (std::uint32_t b = BR_BINDING_NODES_1; b <= BR_BINDING_LAST_CHUNK; ++b) bindings.push_back(b);
  for (std::uint32_t b : {BR_BINDING_RAY_REALS, BR_BINDING_RAY_WORDS, BR_BINDING_LIVE})
    bindings.push_back(b);
  clocked_ = options_.clock && context_->shaderClock();
  // On a CPU device (lavapipe) the fp64 kernel stays generic: LLVM takes minutes to compile
  // each fp64 pipeline there, so one generic pipeline that Mesa's shader cache keeps for
  // every scene costs less than one per combination of switches (docs/vulkan.md,
  // "Specialization").
  const bool specialize =
      options_.specialize && !(fp64 && context_->info().kind == vk::DeviceKind::Cpu);
  const std::vector<std::int32_t> constants =
      specialize ? kernelSpecialization(gpu_.params) : std::vector<std::int32_t>{};
  const auto makeKernel = [&](const std::uint32_t* code, std::size_t bytes) {
    kernel_ = std::make_unique<vk::ComputeKernel>(
        *context_, code, bytes, bindings, static_cast<std::uint32_t>(sizeof(GpuPush)),
        std::vector<std::uint32_t>{BR_BINDING_SKY_IMAGE}, constants);
  };
  if (fp64 && clocked_) makeKernel(kRenderFp64ClockSpv, sizeof(kRenderFp64ClockSpv));
  else if (fp64) makeKernel(kRenderFp64Spv, sizeof(kRenderFp64Spv));
  else if (clocked_) makeKernel(kRenderFp32ClockSpv, sizeof(kRenderFp32ClockSpv));
  else makeKernel(kRenderFp32Spv, sizeof(kRenderFp32Spv));
  for (std::uint32_t b : bindings) {
    if (b == BR_BINDING_PIXELS || (b >= BR_BINDING_PIXELS_1 && b <= BR_BINDING_LAST_CHUNK))
      continue;  // bindPixelBuffers binds them
    // An unused chunk binding (only chunks have no buffer of their own) takes chunk 0's.
    const std::uint32_t chunk0 =
        b < BR_BINDING_TRIANGLES_1 ? BR_BINDING_NODES : BR_BINDING_TRIANGLES;
    kernel_->bind(b, buffers_[b] ? *buffers_[b] : *buffers_[chunk0]);
  }
  bindPixelBuffers();
  kernel_->bind(BR_BINDING_SKY_IMAGE, *skyTexture_);
}

std::uint64_t VulkanRenderer::chunkLimit() const {
  std::uint64_t limit = std::min(context_->maxStorageBufferRange(), context_->maxAllocationBytes());
  if (options_.chunkBytes > 0) limit = std::min<std::uint64_t>(limit, options_.chunkBytes);
  return limit;
}

bool VulkanRenderer::makePixelBuffers(std::size_t pixels) {
  // Written by the kernel and read back (vk::Placement::Readback); kept where they hold
  // `pixels` already. The new chunks are made before the old are freed, so that a failed
  // allocation leaves the old in place.
  std::size_t held = 0;
  for (const auto& b : pixelBuffers_) held += b->size() / sizeof(GpuPixel);
  if (held >= pixels && !pixelBuffers_.empty()) return false;
  const int shift = gpuChunkShift(pixels, sizeof(GpuPixel), chunkLimit());
  const std::size_t per = std::size_t{1} << shift;
  std::vector<std::unique_ptr<vk::Buffer>> made;
  for (std::size_t begin = 0; made.empty() || begin < pixels; begin += per) {
    const int c = static_cast<int>(made.size());
    const std::size_t count = std::max<std::size_t>(std::min(pixels, begin + per) - begin, 1);
    made.push_back(std::make_unique<vk::Buffer>(*context_, count * sizeof(GpuPixel),
                                                bufferPurpose(pixelChunkBinding(c)),
                                                vk::Placement::Readback));
  }
  pixelBuffers_ = std::move(made);
  pixelChunkShift_ = shift;
  return true;
}

void VulkanRenderer::bindPixelBuffers() {
  // The kernel binds chunks past the last to chunk 0's buffer.
  for (int c = 0; c < BR_CHUNKS; ++c)
    kernel_->bind(static_cast<std::uint32_t>(pixelChunkBinding(c)), pixelChunk(c));
}

double VulkanRenderer::downloadPixels() {
  const auto start = std::chrono::steady_clock::now();
  for (auto& b : pixelBuffers_) b->download();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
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

GpuFate decodeGpuFate(float raw) {
  int flags = 0;
  const int fate = shared::recordedFate(raw, flags);
  GpuFate out;
  out.fate = static_cast<Fate>(fate);
  out.loopCap = flags == 1;
  out.outOfRange = flags == 2;
  return out;
}

std::string invalidFateWarning(const VulkanStats& stats) {
  if (stats.invalidFatePixels <= 0) return "";
  std::int64_t pixels = 0;
  for (std::int64_t n : stats.fates) pixels += n;
  return fmt::format(
      "{} of {} pixels came back from {} with no valid fate (a kernel fault); they are counted as "
      "failed (fate 4)",
      stats.invalidFatePixels, pixels, stats.device);
}

// The lanes of a subgroup run in lock-step, so a subgroup integrates as long as its
// longest ray. Invocations map to subgroups in local-index order (x + BR_LOCAL_SIZE * y
// within a workgroup); lanes past the image edge count as idle.
double laneOccupancy(const Film& film, const std::vector<std::pair<int, int>>& bands,
                     int subgroup) {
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

// The samples [s0, s1) of rows [y, y + rows) (rows * width <= rayCapacity_): a first
// dispatch over the band, then dispatches of the rays still alive (their slots on the live
// list the one before wrote) until none is. The GPU milliseconds it took.
double VulkanRenderer::traceBand(int y, int rows, int s0, int s1, VulkanStats& st) {
  const int w = static_cast<int>(gpu_.params.width);
  BENDRAY_CHECK(static_cast<std::int64_t>(rows) * w <= rayCapacity_, "a band fits the slots");
  const auto groups = [](int n) {
    return static_cast<std::uint32_t>((n + BR_LOCAL_SIZE - 1) / BR_LOCAL_SIZE);
  };
  constexpr std::uint32_t kGroupLanes = BR_LOCAL_SIZE * BR_LOCAL_SIZE;
  auto* live = static_cast<GpuLiveHeader*>(buffers_[BR_BINDING_LIVE]->data());
  GpuPush push{0, y, w, rows, s0, s1, passBudget_, 0, 1, rayCapacity_, pixelChunkShift_};
  double ms = 0;
  std::uint32_t alive = 0;
  do {
    if (interruptFlag()) throw RuntimeError("interrupted");
    const int written = 1 - push.liveIn;
    live->liveCount[written] = 0;
    const double dispatchMs =
        push.resume ? kernel_->dispatch((alive + kGroupLanes - 1) / kGroupLanes, 1, &push)
                    : kernel_->dispatch(groups(w), groups(rows), &push);
    st.gpuMs += dispatchMs;
    ms += dispatchMs;
    ++st.tiles;
    alive = live->liveCount[written];
    BENDRAY_CHECK(alive <= static_cast<std::uint32_t>(rayCapacity_),
                  "no more live rays than slots");
    if (alive > 0) {
      ++st.resumes;
      st.resumedRays += alive;
    }
    push.resume = 1;
    push.liveIn = written;
  } while (alive > 0);
  return ms;
}

Film VulkanRenderer::render(VulkanStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  const int w = scene_.render.width, h = scene_.render.height;
  VulkanStats st;
  st.device = context_->info().name;
  st.tolerance = gpu_.params.tolerance;
  // Bands are whole rows of workgroups (a multiple of BR_LOCAL_SIZE rows) except the last,
  // so no workgroup straddles a band edge with idle lanes.
  const auto wholeGroups = [](int r) {
    return std::max((r + BR_LOCAL_SIZE - 1) / BR_LOCAL_SIZE, 1) * BR_LOCAL_SIZE;
  };
  const auto fitting = [&](double msPerRow) {
    return static_cast<int>(std::clamp(std::floor(options_.dispatchMs / std::max(msPerRow, 1e-6)),
                                       1.0, static_cast<double>(h)));
  };
  int rows = msPerRow_ > 0 ? wholeGroups(fitting(msPerRow_))
                           : wholeGroups((std::max(options_.firstBandPixels, 1) + w - 1) / w);
  const int samples = scene_.render.samples;
  const int perDispatch =
      options_.samplesPerDispatch > 0 ? std::min(options_.samplesPerDispatch, samples) : samples;
  st.samplesPerDispatch = perDispatch;
  st.passBudget = passBudget_;
  const int slotRows = rayCapacity_ / w;
  double slowest = 0;
  std::vector<std::pair<int, int>> bands;  // first row, rows
  for (int y = 0; y < h;) {
    rows = std::min({rows, h - y, slotRows});
    // The band's samples, perDispatch at a time, each a first dispatch over the band and
    // then dispatches of the rays still alive (their slots on the live list the one before
    // wrote) until none is; its rows are sized by its slowest chunk of samples.
    double ms = 0;
    for (int s = 0; s < samples; s += perDispatch)
      ms = std::max(ms, traceBand(y, rows, s, std::min(samples, s + perDispatch), st));
    bands.emplace_back(y, rows);
    y += rows;
    const double msPerRow = ms / rows;
    slowest = std::max(slowest, msPerRow);
    rows = wholeGroups(std::min(fitting(msPerRow), rows * std::max(options_.bandGrowth, 1)));
  }
  msPerRow_ = slowest;
  st.readbackMs = downloadPixels();
  st.readbackStaged = pixelBuffers_[0]->staged();
  std::array<const GpuPixel*, BR_CHUNKS> chunks{};
  for (int c = 0; c < BR_CHUNKS; ++c)
    chunks[static_cast<std::size_t>(c)] = static_cast<const GpuPixel*>(pixelChunk(c).data());
  const std::size_t chunkMask = (std::size_t{1} << pixelChunkShift_) - 1;
  Film film(w, h);
  const std::size_t pixels = static_cast<std::size_t>(w) * h;
  st.clocked = clocked_;
  st.pixelStepsOutside.resize(pixels);
  if (clocked_) st.pixelCycles.resize(pixels);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * w + i;
      const GpuPixel& g = chunks[k >> pixelChunkShift_][k & chunkMask];
      PixelResult p;
      p.color = dvec3(g.color);
      p.alpha = g.alpha;
      int raw = static_cast<int>(g.fate);
      if (raw >= BR_FATE_LOOP_CAP) {
        raw -= BR_FATE_LOOP_CAP;
        ++st.loopCapPixels;
      }
      const int fate = std::clamp(raw, 0, kFateCount - 1);
      p.fate = static_cast<Fate>(fate);
      p.id = static_cast<int>(g.id);
      p.steps = g.steps;
      p.escape = dvec3(g.escape);
      p.constraint = g.constraint;
      p.hit = dvec3(g.hit);
      p.redshift = g.redshift;
      p.diskRadius = g.diskRadius;
      film.set(i, j, p);
      ++st.fates[static_cast<std::size_t>(fate)];
      st.steps += static_cast<std::int64_t>(g.steps);
      st.stepsInside += static_cast<std::int64_t>(g.stepsInside);
      st.rejected += static_cast<std::int64_t>(g.rejected);
      st.queries += static_cast<std::int64_t>(g.queries);
      st.pixelStepsOutside[k] = g.steps - g.stepsInside;
      if (clocked_) {
        st.cyclesTotal += g.cycles;
        st.cyclesQueries += g.queryCycles;
        st.cyclesSteps += g.stepCycles;
        st.pixelCycles[k] = g.cycles;
      }
    }
  st.subgroupSize = static_cast<int>(context_->subgroupSize());
  st.laneOccupancy = laneOccupancy(film, bands, st.subgroupSize);
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  st.influenceRadii = gpu_.influenceRadii;
  st.validationErrors = context_->validationErrors();
  st.validationWarnings = context_->validationWarnings();
  film.metadata["bendray:backend"] = "vulkan";
  film.metadata["bendray:device"] = st.device;
  film.metadata["bendray:model"] = toString(model_);
  film.metadata["bendray:vulkan_mode"] =
      scene_.vulkan.mode == VulkanMode::Uniform ? "uniform" : "adaptive";
  film.metadata["bendray:vulkan_precision"] =
      scene_.vulkan.precision == VulkanPrecision::Fp64 ? "fp64" : "fp32";
  film.metadata["bendray:gpu_ms"] = fmt::format("{:.3f}", st.gpuMs);
  film.metadata["bendray:lane_occupancy"] = fmt::format("{:.4f}", st.laneOccupancy);
  film.metadata["bendray:seconds"] = fmt::format("{:.6f}", st.seconds);
  film.metadata["bendray:steps"] = std::to_string(st.steps);
  film.metadata["bendray:segment_queries"] = std::to_string(st.queries);
  film.metadata["bendray:loop_cap_pixels"] = std::to_string(st.loopCapPixels);
  film.metadata["bendray:invalid_fate_pixels"] = std::to_string(st.invalidFatePixels);
  film.metadata["bendray:version"] = BENDRAY_VERSION;
  film.metadata["bendray:pixel_angle"] = fmt::format("{:.17g}", camera_->pixelAngle());
  film.metadata["bendray:camera_position"] =
      fmt::format("{:.17g},{:.17g},{:.17g}", scene_.camera.position.x, scene_.camera.position.y,
                  scene_.camera.position.z);
  if (stats) *stats = st;
  return film;
}

void VulkanRenderer::setView(const CameraSettings& camera, int width, int height, int samples) {
  BENDRAY_CHECK(width > 0 && height > 0 && samples > 0, "a view has pixels and samples");
  // The camera and its tetrad as the constructor's set-up builds them (render_setup.cpp);
  // Camera throws for a position inside a horizon before anything is changed.
  auto next = std::make_unique<Camera>(camera, width, height, *spacetime_);
  // Then the pixel records, grown where they must be: a failed allocation leaves the view
  // as it was too.
  if (makePixelBuffers(static_cast<std::size_t>(width) * height)) bindPixelBuffers();
  const Tetrad& t = next->tetrad();
  const dmat4& g = t.metric;
  const dvec4 cov[4] = {g * (-t.u), g * t.right, g * t.up, g * t.forward};
  const dvec4 con[4] = {t.u, t.right, t.up, t.forward};
  GpuParams& p = gpu_.params;
  for (int c = 0; c < 4; ++c) {
    splitHiLo(cov[c], p.covariantHi[c], p.covariantLo[c]);
    splitHiLo(con[c], p.contravariantHi[c], p.contravariantLo[c]);
  }
  splitHiLo(t.position, p.cameraHi, p.cameraLo);
  p.width = static_cast<float>(width);
  p.height = static_cast<float>(height);
  p.tanHalfFov = static_cast<float>(std::tan(0.5 * camera.fov * kPi / 180.0));
  p.aspect = static_cast<float>(static_cast<double>(width) / height);
  p.skyFootprint = static_cast<float>(0.5 * next->pixelAngle());
  p.samples = samples;
  // The segment tolerance follows the pixel footprint at the new distance, as
  // buildGpuScene derives it (a quarter of the CPU's) when the scene leaves it at 0.
  Scene viewed = scene_;
  viewed.camera = camera;
  viewed.render.width = width;
  viewed.render.height = height;
  if (scene_.integrator.segmentTolerance <= 0)
    p.segmentTolerance =
        static_cast<float>(0.25 * footprintSegmentTolerance(viewed, *spacetime_, *next));
  buffers_[BR_BINDING_PARAMS]->upload(&p, sizeof(p));
  camera_ = std::move(next);
  scene_.camera = camera;
}

double VulkanRenderer::dispatchView(int sampleBegin, int sampleEnd, int firstRow, int rows) {
  const int w = viewWidth(), h = viewHeight();
  firstRow = std::clamp(firstRow, 0, h);
  rows = rows < 0 ? h - firstRow : std::min(rows, h - firstRow);
  if (rows <= 0) return 0;
  // Resumable rays as render's: bands no larger than the ray-state slots (sized for the
  // scene's own resolution), each run until none of its rays is alive.
  const int slotRows = std::max(rayCapacity_ / w, 1);
  VulkanStats st;
  double ms = 0;
  for (int y = firstRow; y < firstRow + rows; y += slotRows)
    ms += traceBand(y, std::min(slotRows, firstRow + rows - y), sampleBegin, sampleEnd, st);
  return ms;
}

const GpuPixel* VulkanRenderer::viewPixels() {
  downloadPixels();
  if (pixelBuffers_.size() == 1) return static_cast<const GpuPixel*>(pixelBuffers_[0]->data());
  // Several chunks: joined in one array, row-major.
  const std::size_t pixels = static_cast<std::size_t>(viewWidth()) * viewHeight();
  joinedPixels_.resize(pixels);
  const std::size_t per = std::size_t{1} << pixelChunkShift_;
  for (std::size_t c = 0, begin = 0; begin < pixels; ++c, begin += per)
    std::memcpy(joinedPixels_.data() + begin, pixelBuffers_[c]->data(),
                std::min(per, pixels - begin) * sizeof(GpuPixel));
  return joinedPixels_.data();
}

Film VulkanRenderer::viewFilm(double colourScale) {
  const int w = viewWidth(), h = viewHeight();
  const GpuPixel* out = viewPixels();
  Film film(w, h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const GpuPixel& g = out[static_cast<std::size_t>(j) * w + i];
      PixelResult px;
      px.color = dvec3(g.color) * colourScale;
      px.alpha = g.alpha;
      px.fate = decodeGpuFate(g.fate).fate;
      px.id = static_cast<int>(g.id);
      px.steps = g.steps;
      px.escape = dvec3(g.escape);
      px.constraint = g.constraint;
      px.hit = dvec3(g.hit);
      film.set(i, j, px);
    }
  film.metadata["bendray:backend"] = "vulkan";
  film.metadata["bendray:device"] = context_->info().name;
  film.metadata["bendray:model"] = toString(model_);
  film.metadata["bendray:version"] = BENDRAY_VERSION;
  film.metadata["bendray:pixel_angle"] = fmt::format("{:.17g}", camera_->pixelAngle());
  film.metadata["bendray:camera_position"] =
      fmt::format("{:.17g},{:.17g},{:.17g}", scene_.camera.position.x, scene_.camera.position.y,
                  scene_.camera.position.z);
  return film;
}

}  // namespace bendray
