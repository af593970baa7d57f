// bendray render SCENE [-o OUT.exr|.png] [--backend cpu|vulkan] [--width N] [--height N]
//                [--set section.key=value ...] [--threads N] [--quiet] [--device N] [--stats]
//                [--frames N] [--explain] [--strict] [--tile I/N] [--path FILE [--frames a:b]]
//                [--skip-complete] [--exposure auto|STOPS] [--tonemap aces|reinhard|clamp]
// Exit status: 0, 1 (a runtime failure; with --strict also a written image with any pixel
// out of step budget, failed or cut short by the device), 2 (bad input).
#include "analysis/pieces.h"
#include "app/camera_path_file.h"
#include "app/commands.h"
#include "core/error.h"
#include "core/progress.h"
#include "cpu/cpu_renderer.h"
#include "image/image_io.h"
#include "loader/scene_loader.h"
#include "spacetime/model_choice.h"
#include "vulkan/vulkan_renderer.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>

namespace bendray {

namespace {
struct RenderArgs {
  std::string scene;
  std::string output;
  std::string backend = "cpu";
  int width = 0, height = 0, threads = 0;
  std::vector<std::string> sets;
  bool quiet = false;
  int device = -1;
  bool stats = false;
  bool explain = false;
  std::string frames;  // N repeats (Vulkan), or a:b with --path
  std::string tile;    // I/N
  std::string path;    // camera path file
  bool skipComplete = false;
  bool strict = false;
  std::string exposure;  // "auto" or stops: overrides display.exposure
  std::string tonemap;   // overrides display.tonemap
} args;

// What the EXR's radiance is (docs/conventions.md "Units"); a renderer that knows better
// (physical emission) sets the key itself.
constexpr const char* kRadianceUnitKey = "bendray:radiance_unit";
constexpr const char* kRadianceUnit =
    "linear radiance in the scene's emission units (material color x emission), before exposure "
    "and tone map";

// The PNG/JPG display transform: the scene's [display], then --exposure and --tonemap.
ToneMapSettings displayTransform(const Scene& scene) {
  ToneMapSettings t = toneMapSettings(scene.display);
  if (args.exposure == "auto") {
    t.autoExposure = true;
    t.exposure = 0;
  } else if (!args.exposure.empty()) {
    std::size_t used = 0;
    double stops = 0;
    try {
      stops = std::stod(args.exposure, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != args.exposure.size() || !std::isfinite(stops))
      throw InputError(
          "", 0, "--exposure",
          fmt::format("expected \"auto\" or a number of stops, found '{}'", args.exposure));
    t.autoExposure = false;
    t.exposure = stops;
  }
  if (args.tonemap == "aces") t.curve = ToneCurve::Aces;
  else if (args.tonemap == "reinhard") t.curve = ToneCurve::Reinhard;
  else if (args.tonemap == "clamp") t.curve = ToneCurve::Clamp;
  return t;
}

// --strict: the image is written either way; its exit status says whether every pixel's
// ray ended as it should (escaped, captured or hit).
int strictStatus(const std::filesystem::path& out,
                 const std::array<std::int64_t, kFateCount>& fates, std::int64_t cutShort) {
  const std::int64_t budget = fates[static_cast<int>(Fate::BudgetExhausted)];
  const std::int64_t failed = fates[static_cast<int>(Fate::NumericalFailure)];
  if (!args.strict || budget + failed + cutShort == 0) return kExitSuccess;
  std::fprintf(
      stderr,
      "bendray: error: --strict: %s has %lld pixels out of step budget, %lld failed and %lld cut short "
      "by the device\n",
      out.string().c_str(), static_cast<long long>(budget), static_cast<long long>(failed),
      static_cast<long long>(cutShort));
  return kExitRuntimeFailure;
}

// --frames N without --path: the number of Vulkan repeats.
int repeatCount() {
  if (args.frames.empty()) return 1;
  int n = 0;
  std::size_t used = 0;
  try {
    n = std::stoi(args.frames, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != args.frames.size() || n < 1)
    throw InputError(
        "", 0, "--frames",
        fmt::format("expected a positive number of repeats, found '{}' (a:b ranges need --path)",
                    args.frames));
  return n;
}

// --explain: the auto choice and its reasoning (docs/accuracy.md), and for the CPU
// backend the cost measured on a grid of probe rays.
void explain(const Scene& scene, const CpuRenderer* renderer) {
  std::string text = explainChoice(chooseAuto(scene));
  if (renderer) {
    constexpr int kProbeColumns = 8, kProbeRows = 5;
    const int w = scene.render.width, h = scene.render.height;
    long long total = 0;
    int worst = 0, budget = 0;
    for (int r = 0; r < kProbeRows; ++r)
      for (int q = 0; q < kProbeColumns; ++q) {
        const TraceResult t =
            renderer->tracePixel((q + 0.5) * w / kProbeColumns, (r + 0.5) * h / kProbeRows, false);
        total += t.steps;
        worst = std::max(worst, t.steps);
        if (t.fate == Fate::BudgetExhausted) ++budget;
      }
    const int n = kProbeColumns * kProbeRows;
    text += fmt::format(
        "probe rays ({}x{} grid): {:.1f} steps per ray (max {}, {} out of budget), ~{:.3g} steps for "
        "the {}x{} frame\n",
        kProbeColumns, kProbeRows, static_cast<double>(total) / n, worst, budget,
        static_cast<double>(total) / n * w * h * scene.render.samples, w, h);
  }
  std::fputs(text.c_str(), stdout);
  std::fflush(stdout);
}

int runVulkan(const Scene& scene, const std::filesystem::path& out,
              const std::map<std::string, std::string>& metadata, int repeats) {
  VulkanOptions vo;
  vo.device = args.device;
  VulkanRenderer renderer(scene, vo);
  VulkanStats stats;
  Film film = renderer.render(&stats);
  // --frames N: the same resident scene rendered N times; the GPU time reported is the
  // median frame (benchmarks: docs/benchmarks.md), the image is the last frame's.
  std::vector<double> frameMs{stats.gpuMs};
  for (int k = 1; k < repeats; ++k) {
    film = renderer.render(&stats);
    frameMs.push_back(stats.gpuMs);
  }
  std::sort(frameMs.begin(), frameMs.end());
  stats.gpuMs = frameMs[frameMs.size() / 2];
  for (const auto& [key, value] : metadata) film.metadata[key] = value;
  film.metadata.emplace(kRadianceUnitKey, kRadianceUnit);
  const ToneMapSettings tone = displayTransform(scene);
  recordToneMap(tone, film.metadata);
  writeFilm(film, out, tone);
  if (stats.loopCapPixels > 0)
    std::fprintf(stderr, "bendray: warning: %s\n", loopCapWarning(stats).c_str());
  if (stats.invalidFatePixels > 0)
    std::fprintf(stderr, "bendray: warning: %s\n", invalidFateWarning(stats).c_str());
  if (args.stats || !args.quiet) {
    std::fprintf(
        stderr,
        "%s: %dx%d, %s, vulkan %s (%s) on %s, GPU %.3f ms in %d dispatches (%.2f s wall), %lld steps (%lld rejected), "
        "%lld scene queries, step lanes %.0f%% busy (subgroups of %d); fates: escaped %lld, captured %lld, "
        "hit %lld, budget %lld, failed %lld\n",
        out.string().c_str(), scene.render.width, scene.render.height, toString(renderer.model()),
        scene.vulkan.mode == VulkanMode::Uniform ? "uniform" : "adaptive",
        scene.vulkan.mode == VulkanMode::Uniform ? "fixed rk4"
        : stats.tolerance > 0 ? fmt::format("dopri5 {:g}", stats.tolerance).c_str()
                              : "fixed rk4",
        stats.device.c_str(), stats.gpuMs, stats.tiles, stats.seconds,
        static_cast<long long>(stats.steps), static_cast<long long>(stats.rejected),
        static_cast<long long>(stats.queries), 100 * stats.laneOccupancy, stats.subgroupSize,
        static_cast<long long>(stats.fates[0]), static_cast<long long>(stats.fates[1]),
        static_cast<long long>(stats.fates[2]), static_cast<long long>(stats.fates[3]),
        static_cast<long long>(stats.fates[4]));
    if (frameMs.size() > 1)
      std::fprintf(stderr, "%zu frames: GPU median %.3f ms, min %.3f ms, max %.3f ms\n",
                   frameMs.size(), stats.gpuMs, frameMs.front(), frameMs.back());
    std::fprintf(stderr, "pixels read back in %.3f ms (%s)\n", stats.readbackMs,
                 stats.readbackStaged ? "copied from device memory" : "mapped");
    if (!renderer.kernelStatistics().empty()) {
      std::string line;
      for (const auto& [name, value] : renderer.kernelStatistics())
        line += fmt::format("{}{} {}", line.empty() ? "" : ", ", name, value);
      std::fprintf(stderr, "kernel, as the driver compiled it: %s\n", line.c_str());
    }
  }
  std::printf("%s\n", out.string().c_str());
  return strictStatus(out, stats.fates, stats.loopCapPixels);
}

void checkOutputExtension(const std::filesystem::path& out) {
  std::string ext = out.extension().string();
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (ext != ".exr" && ext != ".png" && ext != ".jpg" && ext != ".jpeg")
    throw InputError(
        "", 0, "-o",
        fmt::format("unsupported output '{}': expected .exr, .png or .jpg", out.string()));
}

// One CPU render of `scene` (rows [rowBegin, rowEnd) when a tile) written to `out`.
int runCpu(const Scene& scene, const std::filesystem::path& out,
           const std::map<std::string, std::string>& metadata, const TileIndex* tile) {
  CpuRenderer renderer(scene);
  if (args.explain) explain(scene, &renderer);
  RenderOptions opt;
  opt.threads = args.threads;
  opt.quiet = args.quiet;
  RowBand rows{0, scene.render.height};
  if (tile) {
    rows = tileRows(tile->index, tile->count, scene.render.height);
    if (rows.end == rows.begin)
      throw InputError(
          "", 0, "--tile",
          fmt::format("tile {}/{} of a frame {} rows high has no rows (at most {} tiles)",
                      tile->index, tile->count, scene.render.height, scene.render.height));
    opt.rowBegin = rows.begin;
    opt.rowEnd = rows.end;
  }
  RenderStats stats;
  Film film = renderer.render(opt, &stats);
  for (const auto& [key, value] : metadata) film.metadata[key] = value;
  if (tile) markTile(film, *tile, rows, scene.render.width, scene.render.height);
  film.metadata.emplace(kRadianceUnitKey, kRadianceUnit);
  const ToneMapSettings tone = displayTransform(scene);
  recordToneMap(tone, film.metadata);
  writeFilm(film, out, tone);
  if (!args.quiet) {
    std::fprintf(
        stderr,
        "%s: %dx%d%s, %s, %.2f s, %lld steps, %lld segment queries; fates: escaped %lld, captured %lld, "
        "hit %lld, budget %lld, failed %lld\n",
        out.string().c_str(), scene.render.width, scene.render.height,
        tile ? fmt::format(" rows {}..{} (tile {}/{})", rows.begin, rows.end - 1, tile->index,
                           tile->count)
                   .c_str()
             : "",
        toString(renderer.model()), stats.seconds, static_cast<long long>(stats.steps),
        static_cast<long long>(stats.segmentQueries), static_cast<long long>(stats.fates[0]),
        static_cast<long long>(stats.fates[1]), static_cast<long long>(stats.fates[2]),
        static_cast<long long>(stats.fates[3]), static_cast<long long>(stats.fates[4]));
  }
  std::printf("%s\n", out.string().c_str());
  return strictStatus(out, stats.fates, 0);
}

bool isExr(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return ext == ".exr";
}

// --path FILE: the frames of a camera path, one file each.
int runPath(const std::vector<std::string>& overrides) {
  if (!args.tile.empty())
    throw InputError("", 0, "--tile", "--tile renders one frame; it does not combine with --path");
  const Scene scene = loadScene(args.scene, overrides);
  const CameraPath path = loadCameraPath(args.path, scene.camera);
  const int count = path.frameCount();
  const IndexRange range = args.frames.empty()
                               ? IndexRange{0, count - 1}
                               : parseIndexRange(args.frames, count - 1, "--frames");
  const std::string pattern = framePattern(
      args.output.empty() ? std::filesystem::path(args.scene).stem().string() + "-frames"
                          : args.output);
  checkOutputExtension(frameFile(pattern, 0));
  const std::string hash = sceneHash(scene, overrides, path.text);
  int worst = kExitSuccess;  // --strict: 1 if any frame has pixels that did not finish
  for (int f = range.first; f <= range.last; ++f) {
    if (interruptFlag()) throw RuntimeError("interrupted");
    const std::filesystem::path file = frameFile(pattern, f);
    if (!file.parent_path().empty()) {
      std::error_code error;
      std::filesystem::create_directories(file.parent_path(), error);
      if (error)
        throw RuntimeError(
            fmt::format("cannot create '{}': {}", file.parent_path().string(), error.message()));
    }
    if (args.skipComplete && isExr(file) && pieceComplete(file, hash, "", std::to_string(f))) {
      if (!args.quiet) std::fprintf(stderr, "%s: complete, skipped\n", file.string().c_str());
      std::printf("%s\n", file.string().c_str());
      continue;
    }
    Scene frame = scene;
    frame.camera = path.at(path.frameTime(f));
    frame.camera.observer = scene.camera.observer;  // the scene's observer at every frame
    const std::map<std::string, std::string> metadata = {
        {kSceneHashKey, hash},
        {kFrameKey, std::to_string(f)},
        {kFrameTimeKey, fmt::format("{:.17g}", path.frameTime(f))}};
    const int status = args.backend == "vulkan" ? runVulkan(frame, file, metadata, 1)
                                                : runCpu(frame, file, metadata, nullptr);
    worst = std::max(worst, status);
  }
  return worst;
}

int run() {
  displayTransform(Scene{});  // a bad --exposure is refused before anything renders
  std::vector<std::string> overrides = args.sets;
  if (args.width > 0) overrides.push_back(fmt::format("render.width={}", args.width));
  if (args.height > 0) overrides.push_back(fmt::format("render.height={}", args.height));
  if (!args.path.empty()) return runPath(overrides);
  std::filesystem::path out =
      args.output.empty()
          ? std::filesystem::path(std::filesystem::path(args.scene).stem().string() + ".exr")
          : std::filesystem::path(args.output);
  checkOutputExtension(out);
  std::optional<TileIndex> tile;
  if (!args.tile.empty()) {
    tile = parseTile(args.tile, "--tile");
    if (!isExr(out))
      throw InputError(
          "", 0, "-o",
          fmt::format("a tile is written as .exr (it carries its window), not '{}'", out.string()));
    if (args.backend != "cpu")
      throw InputError(
          "", 0, "--tile",
          "tiles are rendered by the CPU backend (the Vulkan renderer gives a whole frame in milliseconds; "
          "split an animation by --frames instead)");
  }
  const int repeats = repeatCount();
  const Scene scene = loadScene(args.scene, overrides);
  const std::string hash = sceneHash(scene, overrides);
  if (args.skipComplete && isExr(out) && pieceComplete(out, hash, tile ? args.tile : "")) {
    if (!args.quiet) std::fprintf(stderr, "%s: complete, skipped\n", out.string().c_str());
    std::printf("%s\n", out.string().c_str());
    return kExitSuccess;
  }
  const std::map<std::string, std::string> metadata = {{kSceneHashKey, hash}};
  if (args.backend == "vulkan") {
    if (args.explain) explain(scene, nullptr);
    return runVulkan(scene, out, metadata, repeats);
  }
  if (repeats > 1)
    throw InputError(
        "", 0, "--frames",
        "--frames repeats Vulkan frames; the CPU backend renders once (use --backend vulkan)");
  return runCpu(scene, out, metadata, tile ? &*tile : nullptr);
}
}  // namespace

CommandSpec registerRender(CLI::App& app) {
  CLI::App* sub = app.add_subcommand("render", "Render a scene to an image");
  sub->add_option("scene", args.scene, "Scene file (TOML)")->required();
  sub->add_option("-o,--output", args.output,
                  "Output image: .exr (all AOVs) or .png/.jpg (colour)");
  sub->add_option("--backend", args.backend, "cpu (reference) or vulkan")
      ->check(CLI::IsMember({"cpu", "vulkan"}));
  sub->add_option("--width", args.width, "Override render.width")->check(CLI::PositiveNumber);
  sub->add_option("--height", args.height, "Override render.height")->check(CLI::PositiveNumber);
  sub->add_option("--set", args.sets, "Override a scene key: section.key=value (repeatable)");
  sub->add_option("--threads", args.threads, "Worker threads (0: all cores)")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("-q,--quiet", args.quiet, "No progress bar or summary");
  sub->add_option("--device", args.device, "Vulkan device index (bendray info lists them)")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--explain", args.explain,
                "Print the spacetime.model = \"auto\" choices and their reasoning");
  sub->add_flag("--stats", args.stats,
                "Print the Vulkan GPU time and counters (even with --quiet)");
  sub->add_option(
      "--frames", args.frames,
      "With --path: frames a:b of the path (both included, from 0); else (Vulkan) render the frame N times "
      "and report the median GPU time");
  sub->add_option("--tile", args.tile,
                  "Render tile I of N row bands (I from 0) into an .exr piece (bendray merge)");
  sub->add_option("--path", args.path,
                  "Camera path (TOML [[keyframes]]): render its frames, -o DIR or a %04d pattern");
  sub->add_flag(
      "--skip-complete", args.skipComplete,
      "Skip an .exr piece (tile, frame, render) that already exists from the same scene and build");
  sub->add_flag(
      "--strict", args.strict,
      "Exit with status 1 if any pixel ran out of step budget, failed or was cut short by the device "
      "(the image is still written)");
  sub->add_option("--exposure", args.exposure,
                  "PNG/JPG exposure: auto (log-average luminance to display.key) or stops "
                  "(overrides display.exposure)");
  sub->add_option("--tonemap", args.tonemap, "PNG/JPG tone curve (overrides display.tonemap)")
      ->check(CLI::IsMember({"aces", "reinhard", "clamp"}));
  sub->footer(
      "Exit status: 0 written; 1 runtime failure, or with --strict a written image with such pixels; "
      "2 bad input (scene file, line and key named), nothing written.");
  return {sub, &run};
}

}  // namespace bendray
