// The adaptive Vulkan compute renderer (docs/vulkan.md): the same scenes, camera,
// physics, fates and film as the CPU reference renderer, on any Vulkan 1.2 device.
#pragma once

#include "geodesic/camera.h"
#include "image/film.h"
#include "render/render_setup.h"
#include "scene/scene.h"
#include "spacetime/spacetime.h"
#include "vulkan/compute_kernel.h"
#include "vulkan/gpu_scene_builder.h"

#include <shared/gpu_scene.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace bendray {

struct VulkanOptions {
  int device = -1;          // >= 0 overrides vulkan.device
  bool validation = false;  // Khronos validation layer and a counting debug messenger
  // Frames dispatch in bands of whole rows, one submission each, so no dispatch runs long
  // enough to trip a driver watchdog: the first band has about firstBandPixels pixels,
  // each next one as many rows as the last band's GPU time per row says fit in
  // dispatchMs (growing at most bandGrowth times per band). Later frames of the same
  // renderer start from the slowest rows of the frame before, so a frame that fits in
  // dispatchMs is one dispatch.
  int firstBandPixels = 65536;
  double dispatchMs = 100.0;
  int bandGrowth = 16;
  // The timed kernel (docs/vulkan.md, "Where the time goes"): subgroup clock cycles per
  // pixel of the invocation, its scene queries and its integration steps, where the
  // device has VK_KHR_shader_clock (VulkanStats::clocked says whether it ran).
  bool clock = false;
  // The largest BVH-node or triangle chunk buffer in bytes (0: the device's
  // maxStorageBufferRange and maxMemoryAllocationSize); smaller values test the split.
  std::uint64_t chunkBytes = 0;
  // Tests: scene and pixel buffers go through staging copies, as on a discrete GPU whose
  // device-local memory the host cannot map, even where it can (lavapipe).
  bool forceStaging = false;
  // Samples a pixel gets from one dispatch; a band of rows takes ceil(render.samples /
  // samplesPerDispatch) first dispatches (each with its resuming ones). 0: all at once.
  int samplesPerDispatch = 0;
  // Rays that resume (docs/vulkan.md, "Rays that resume"): the passes of the walk (a
  // step, an attempt or a straight stretch) an invocation makes in one dispatch before
  // its ray is suspended and resumed by a later dispatch of the rays still alive. > 0:
  // that many; < 0: no bound (every ray runs to its end in one invocation, the
  // megakernel); 0: the environment's BENDRAY_VK_PASSES if set, else kCpuPassBudget on a
  // CPU device (lavapipe, whose loop cap ends an invocation's loops after 65535 passes
  // of any loop in all) and kGpuPassBudget on a GPU.
  int passesPerDispatch = 0;
  // Tests: at most this many ray-state slots (0: as many as the device's buffer limit
  // allows); a band never has more pixels than slots.
  int rayCapacity = 0;
  // The scene's fixed switches (model, mode, integrator, mass count, background) as
  // specialization constants of the kernel (docs/vulkan.md, "Specialization"); false: the
  // kernel reads them from the parameters (tests hold the two to the same image). The fp64
  // kernel on a CPU device (lavapipe) reads them from the parameters either way.
  bool specialize = true;
  // Extensions beyond the compute ones (vk::ContextOptions): the viewer's window surface
  // and swapchain on the renderer's own device and queue family.
  std::vector<std::string> instanceExtensions, deviceExtensions;
};

// Walk passes per dispatch by default (VulkanOptions::passesPerDispatch): on lavapipe a
// pass costs at most a few hundred passes of the kernel's inner loops (BVH traversal of
// up to 8 chords, the sums over the masses), so 32 stay far below its 65535.
inline constexpr int kCpuPassBudget = 32;
inline constexpr int kGpuPassBudget = 1024;

// log2 of the elements per chunk buffer (gpu_scene.h, BR_CHUNKS) for `count` elements of
// `elementBytes` each: 30 (all in chunk 0) when they fit `limitBytes`, else the largest
// power of two of elements that fits, grown past the limit (vk::Buffer then warns) only
// where BR_CHUNKS chunks would not hold them all.
int gpuChunkShift(std::size_t count, std::size_t elementBytes, std::uint64_t limitBytes);

struct VulkanStats {
  std::string device;
  double gpuMs = 0;       // sum of the tiles' timestamp intervals
  double seconds = 0;     // wall clock of render()
  double readbackMs = 0;  // wall clock of copying the pixels to host memory (0 where it maps them)
  bool readbackStaged = false;   // the pixels were copied from device-local memory
  int tiles = 0;                 // dispatches (bands of rows, times the sample chunks, and resumes)
  int resumes = 0;               // of which resumed the rays still alive
  int passBudget = 0;            // walk passes per dispatch (0: no bound)
  std::int64_t resumedRays = 0;  // rays resumed, summed over the resuming dispatches
  int samplesPerDispatch = 1;    // samples each dispatch gave a pixel (the last one may give fewer)
  double tolerance = 0;          // dopri5 tolerance inside regions, 0: fixed rk4 steps
  std::int64_t steps = 0;        // primary-ray integration steps
  std::int64_t stepsInside =
      0;  // of which start inside an influence region (all, in adaptive mode)
  std::int64_t rejected =
      0;  // primary rays' step attempts rejected (dopri5 error test, sagitta test)
  std::vector<float> pixelStepsOutside;  // per pixel, row-major: primary steps outside every region
  std::int64_t queries = 0;              // scene queries of all rays
  // Pixels whose invocation the device cut short: lavapipe ends all loops of a group of
  // SIMD lanes after 65535 passes in all (docs/vulkan.md, "Lavapipe's loop cap"). Their
  // rays may end as budget exhausted and their shading may be wrong; 0 on GPUs.
  std::int64_t loopCapPixels = 0;
  // Pixels whose fate from the kernel was out of range (decodeGpuFate); counted as failed.
  std::int64_t invalidFatePixels = 0;
  int subgroupSize = 1;      // lanes that run in lock-step
  double laneOccupancy = 1;  // primary steps / (subgroup lanes x the subgroup's most steps)
  // The timed kernel's subgroup clock cycles, summed over pixels: whole invocations, scene
  // queries, integration steps (dopri5 / rk4 stages and the right-hand side). Zero unless
  // clocked.
  bool clocked = false;
  double cyclesTotal = 0, cyclesQueries = 0, cyclesSteps = 0;
  std::vector<float> pixelCycles;  // per pixel, row-major: the invocation's cycles
  std::array<std::int64_t, kFateCount> fates{};
  std::vector<double> influenceRadii;
  int validationErrors = 0, validationWarnings = 0;
};

// The step loop's lane occupancy of a frame dispatched in `bands` (first row, rows) of
// BR_LOCAL_SIZE x BR_LOCAL_SIZE workgroups on a device with `subgroup` lanes per subgroup:
// the primary steps taken over the lanes x longest-ray steps each subgroup runs for
// (docs/vulkan.md, "Where the time goes"). 1 when no subgroup steps.
double laneOccupancy(const Film& film, const std::vector<std::pair<int, int>>& bands, int subgroup);

// What to tell the user of a frame with stats.loopCapPixels > 0 (one sentence, no
// trailing newline); "" when there are none.
std::string loopCapWarning(const VulkanStats& stats);

// A pixel's fate as the kernel wrote it (GpuPixel::fate): a Fate, plus BR_FATE_LOOP_CAP
// where the device cut the invocation short. Any other value (not an integer, out of
// range, NaN: a kernel bug or a corrupted buffer) is no fate at all: it is reported as
// outOfRange and the pixel counted as a numerical failure, never passed off as a valid
// fate.
struct GpuFate {
  Fate fate = Fate::NumericalFailure;
  bool loopCap = false;
  bool outOfRange = false;
};
GpuFate decodeGpuFate(float raw);

// What to tell the user of a frame with stats.invalidFatePixels > 0; "" when none.
std::string invalidFateWarning(const VulkanStats& stats);

class VulkanRenderer {
 public:
  // Builds the spacetime and camera (on the CPU), the Vulkan context and kernel, and
  // uploads the scene. Throws RuntimeError without a suitable device.
  VulkanRenderer(const Scene& scene, const VulkanOptions& options = {});
  ~VulkanRenderer();
  VulkanRenderer(const VulkanRenderer&) = delete;
  VulkanRenderer& operator=(const VulkanRenderer&) = delete;

  Film render(VulkanStats* stats = nullptr);

  // Frame after frame without rebuilding the scene (the viewer, docs/viewer.md): the
  // scene stays on the device as the constructor uploaded it (its influence regions and
  // mesh BVHs included); setView points the camera somewhere else at any resolution (the
  // pixel buffer grows to fit), dispatchView traces samples into the pixel buffer and
  // viewPixels reads it back. `samples` is the count the colour is averaged over (the
  // scene's render.samples for a frame in one go, more to accumulate jittered samples
  // over several dispatches; 1: pixel centres). Throws RuntimeError for a camera inside a
  // horizon, leaving the view as it was.
  void setView(const CameraSettings& camera, int width, int height, int samples);
  // Traces samples [sampleBegin, sampleEnd) of the view's rows [firstRow, firstRow + rows)
  // (rows < 0: to the last) in one dispatch (sampleBegin 0 starts the pixels afresh, later
  // ranges add to them); the GPU time in ms.
  double dispatchView(int sampleBegin, int sampleEnd, int firstRow = 0, int rows = -1);
  // The view's pixels as the kernel wrote them, row-major, viewWidth() x viewHeight().
  const gpu::GpuPixel* viewPixels();
  int viewWidth() const { return static_cast<int>(gpu_.params.width); }
  int viewHeight() const { return static_cast<int>(gpu_.params.height); }
  // The view's pixels as a film (the AOVs render() writes), for screenshots; the colour
  // times `colourScale` (while jittered samples accumulate: samples averaged over / traced).
  Film viewFilm(double colourScale = 1);
  const Scene& scene() const { return scene_; }

  // Buffers the BVH nodes, the triangles and the pixel records were split into (1 where
  // they fit the device's maxStorageBufferRange; at most BR_CHUNKS).
  int nodeChunks() const { return nodeChunks_; }
  int triangleChunks() const { return triangleChunks_; }
  int pixelChunks() const { return static_cast<int>(pixelBuffers_.size()); }
  // Pixel record k lives in chunk k >> pixelChunkShift() (GpuPush::pixelChunkShift); the
  // chunk's buffer, chunk 0's for c >= pixelChunks() (for kernels that read the pixels:
  // vulkan/display_pass.h).
  int pixelChunkShift() const { return pixelChunkShift_; }
  vk::Buffer& pixelChunk(int c) {
    return *pixelBuffers_.at(c < pixelChunks() ? static_cast<std::size_t>(c) : 0);
  }
  // The driver compiler's statistics of the render kernel (registers, ...; empty where the
  // device does not report them: vk::ComputeKernel::statistics).
  const std::vector<std::pair<std::string, std::string>>& kernelStatistics() const {
    return kernel_->statistics();
  }

  // The scene's buffer at binding BR_BINDING_* (gpu_scene.h), for kernels beside the
  // render kernel that read the scene (vulkan/kernel_probe.h); the pixels are pixelChunk.
  vk::Buffer& sceneBuffer(int binding) { return *buffers_.at(binding); }
  VulkanPrecision precision() const { return scene_.vulkan.precision; }

  const vk::Context& context() const { return *context_; }
  vk::Context& context() { return *context_; }
  const Spacetime& spacetime() const { return *spacetime_; }
  const Camera& camera() const { return *camera_; }
  const std::vector<double>& influenceRadii() const { return gpu_.influenceRadii; }
  ModelKind model() const { return model_; }

 private:
  // One band's samples [s0, s1), its rays resumed until none is alive (render, dispatchView).
  double traceBand(int y, int rows, int s0, int s1, VulkanStats& st);
  VulkanRenderer(RenderSetup setup, const VulkanOptions& options);
  void prepareBuffers();
  // The largest buffer a chunk may be (the device's limits, VulkanOptions::chunkBytes).
  std::uint64_t chunkLimit() const;
  // The pixel records of `pixels` pixels in chunks, where the present ones hold fewer;
  // true where it made them (then bindPixelBuffers binds them to the kernel).
  bool makePixelBuffers(std::size_t pixels);
  void bindPixelBuffers();
  // Every chunk's records copied to host memory (where they are not mapped); the ms taken.
  double downloadPixels();

  Scene scene_;
  VulkanOptions options_;
  bool clocked_ = false;  // the timed kernel runs
  double msPerRow_ = 0;   // GPU time per row of the previous frame's slowest band (0: none yet)
  int nodeChunks_ = 0, triangleChunks_ = 0;  // buffers the BVH nodes and triangles were split into
  ModelKind model_;
  std::unique_ptr<Spacetime> spacetime_;
  std::unique_ptr<Camera> camera_;
  // The packed scene (buildGpuScene); its nodes, triangles and sky image are freed once
  // they are on the device (prepareBuffers).
  GpuScene gpu_;

  std::unique_ptr<vk::Context> context_;
  std::unique_ptr<vk::ComputeKernel> kernel_;
  std::vector<std::unique_ptr<vk::Buffer>> buffers_;       // indexed by binding; not the pixels
  std::vector<std::unique_ptr<vk::Buffer>> pixelBuffers_;  // the pixel records' chunks
  int pixelChunkShift_ = 0;                                // GpuPush::pixelChunkShift
  std::vector<gpu::GpuPixel> joinedPixels_;  // viewPixels' copy where there are several chunks
  int rayCapacity_ = 0;  // slots of the ray-state and live-list buffers (a band's pixels at most)
  int passBudget_ = 0;   // GpuPush::passBudget (0: no bound)
  std::unique_ptr<vk::Image> skyTexture_;  // BR_BINDING_SKY_IMAGE
};

}  // namespace bendray
