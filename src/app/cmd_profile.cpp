// bendray profile SCENE [--backend cpu|vulkan] -o DIR [--set section.key=value ...]
//                 [--width N] [--height N] [--threads N] [--device N] [--quiet]
#include "analysis/profile.h"
#include "analysis/python_tools.h"
#include "analysis/text_files.h"
#include "app/commands.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "image/image_io.h"
#include "loader/scene_loader.h"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>

namespace bendray {

namespace {
struct ProfileArgs {
  std::string scene, output, backend = "cpu";
  std::vector<std::string> sets;
  int width = 0, height = 0, threads = 0, device = -1;
  bool quiet = false;
} args;

int run() {
  std::vector<std::string> overrides = args.sets;
  if (args.width > 0) overrides.push_back(fmt::format("render.width={}", args.width));
  if (args.height > 0) overrides.push_back(fmt::format("render.height={}", args.height));
  const Scene scene = loadScene(args.scene, overrides);
  const std::filesystem::path dir(args.output);
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error)
    throw RuntimeError(fmt::format("cannot create '{}': {}", dir.string(), error.message()));

  ProfileOptions options;
  options.backend = args.backend;
  options.render.threads = args.threads;
  options.render.quiet = args.quiet;
  options.vulkan.device = args.device;
  const ProfileResult p = profileScene(scene, options);
  writeFilm(p.film, dir / "render.exr");
  writeFilm(p.film, dir / "render.png");
  writePng(stepsPanel(p.film, "INTEGRATION STEPS PER PIXEL"), dir / "steps_heatmap.png");
  if (!p.regions.outsidePerPixel.empty() && !p.regions.radii.empty())
    writePng(stepsPanel(p.regions.outsidePerPixel, p.film.width(), p.film.height(),
                        "STEPS OUTSIDE INFLUENCE REGIONS"),
             dir / "steps_outside_regions.png");
  if (p.gpuTime.clocked)
    writePng(stepsPanel(p.gpuTime.pixelCycles, p.film.width(), p.film.height(),
                        "GPU CLOCK CYCLES PER PIXEL", "SUBGROUP CLOCK CYCLES"),
             dir / "gpu_cycles_heatmap.png");
  writeFileAtomic(dir / "profile.json", toJson(p).dump(2) + "\n");

  if (p.vulkanStats.loopCapPixels > 0)
    std::fprintf(stderr, "bendray: warning: %s\n", loopCapWarning(p.vulkanStats).c_str());
  if (p.vulkanStats.invalidFatePixels > 0)
    std::fprintf(stderr, "bendray: warning: %s\n", invalidFateWarning(p.vulkanStats).c_str());
  std::string why;
  if (runPythonTool("plot_profile.py", {dir.string()}, &why) != 0)
    std::fprintf(stderr, "bendray: warning: no profile charts (%s); profile.json is complete\n",
                 why.c_str());

  if (!args.quiet) {
    const bool vulkan = p.backend == "vulkan";
    std::fprintf(stderr, "%dx%d, %s, %lld steps (%.1f per pixel, p99 %.0f, max %.0f)\n",
                 p.film.width(), p.film.height(),
                 vulkan
                     ? fmt::format("vulkan {} on {}, GPU {:.3f} ms ({:.3f} s wall)", p.vulkanMode,
                                   p.vulkanStats.device, p.vulkanStats.gpuMs, p.vulkanStats.seconds)
                           .c_str()
                     : fmt::format("cpu {:.3f} s", p.stats.seconds).c_str(),
                 static_cast<long long>(vulkan ? p.vulkanStats.steps : p.stats.steps), p.steps.mean,
                 p.steps.p99, p.steps.max);
    std::fprintf(stderr, "fates: escaped %lld, captured %lld, hit %lld, budget %lld, failed %lld\n",
                 static_cast<long long>(p.fates[0]), static_cast<long long>(p.fates[1]),
                 static_cast<long long>(p.fates[2]), static_cast<long long>(p.fates[3]),
                 static_cast<long long>(p.fates[4]));
    const RegionSteps& r = p.regions;
    if (r.measured)
      std::fprintf(stderr, "primary-ray steps inside the influence regions %lld, outside %lld\n",
                   static_cast<long long>(r.inside), static_cast<long long>(r.outside));
    else
      std::fprintf(stderr,
                   "primary-ray steps inside/outside the influence regions: not measured (%s)\n",
                   r.note.c_str());
    if (vulkan) {
      std::fprintf(
          stderr, "scene queries: %lld primary (%lld straight), %lld of shadow and mirror rays\n",
          static_cast<long long>(r.primaryQueries), static_cast<long long>(r.straightQueries),
          static_cast<long long>(r.secondaryQueries));
      const GpuTimeSplit& g = p.gpuTime;
      std::fprintf(stderr, "GPU time: %.3f ms, of which primary rays %.3f ms\n", g.gpuMs,
                   g.primaryGpuMs);
      if (g.clocked && g.cyclesTotal > 0)
        std::fprintf(
            stderr,
            "GPU clock: integration %.0f%%, scene queries %.0f%%, other %.0f%% of the invocations' cycles "
            "(timed kernel %.3f ms); step lanes %.0f%% busy\n",
            100 * g.integrationFraction(), 100 * g.intersectionFraction(), 100 * g.otherFraction(),
            g.clockedGpuMs, 100 * p.vulkanStats.laneOccupancy);
      else
        std::fprintf(stderr, "GPU integration / intersection split: not measured (%s)\n",
                     g.clockNote.c_str());
    } else {
      std::fprintf(
          stderr,
          "time: integration %.3f s, intersection %.3f s, shading and secondary rays %.3f s\n",
          p.cpuTime.integrationSeconds, p.cpuTime.intersectionSeconds, p.cpuTime.otherSeconds);
    }
    std::fprintf(stderr, "slowest %zu pixels:", p.slowest.size());
    for (std::size_t c = 0; c < causeNames().size(); ++c)
      std::fprintf(stderr, " %s %lld%s", causeNames()[c], static_cast<long long>(p.causeCounts[c]),
                   c + 1 < causeNames().size() ? "," : "\n");
  }
  std::printf("%s\n", (dir / "profile.json").string().c_str());
  return kExitSuccess;
}
}  // namespace

CommandSpec registerProfile(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "profile", "Render and profile step counts, slow pixels and the time split");
  sub->add_option("scene", args.scene, "Scene file (TOML)")->required();
  sub->add_option("-o,--output", args.output, "Output folder")->required();
  sub->add_option("--backend", args.backend, "cpu (reference) or vulkan")
      ->check(CLI::IsMember({"cpu", "vulkan"}));
  sub->add_option("--set", args.sets, "Override a scene key: section.key=value (repeatable)");
  sub->add_option("--width", args.width, "Override render.width")->check(CLI::PositiveNumber);
  sub->add_option("--height", args.height, "Override render.height")->check(CLI::PositiveNumber);
  sub->add_option("--threads", args.threads, "Worker threads (0: all cores)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--device", args.device, "Vulkan device index (bendray info lists them)")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("-q,--quiet", args.quiet, "No progress bar or summary");
  return {sub, &run};
}

}  // namespace bendray
