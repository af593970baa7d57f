// bendray profile SCENE [--backend cpu] -o DIR [--set section.key=value ...] [--width N]
//                 [--height N] [--threads N] [--quiet]
#include "analysis/profile.h"
#include "analysis/python_tools.h"
#include "analysis/text_files.h"
#include "app/commands.h"
#include "core/error.h"
#include "image/image_io.h"
#include "scene/scene_loader.h"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>

namespace bendray {

namespace {
struct ProfileArgs {
  std::string scene, output, backend = "cpu";
  std::vector<std::string> sets;
  int width = 0, height = 0, threads = 0;
  bool quiet = false;
} args;

int run() {
  if (args.backend != "cpu") throw RuntimeError(fmt::format("--backend {} is not yet supported by profile", args.backend));
  std::vector<std::string> overrides = args.sets;
  if (args.width > 0) overrides.push_back(fmt::format("render.width={}", args.width));
  if (args.height > 0) overrides.push_back(fmt::format("render.height={}", args.height));
  const Scene scene = loadScene(args.scene, overrides);
  const std::filesystem::path dir(args.output);
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw RuntimeError(fmt::format("cannot create '{}': {}", dir.string(), error.message()));

  RenderOptions options;
  options.threads = args.threads;
  options.quiet = args.quiet;
  const ProfileResult p = profileScene(scene, options);
  writeFilm(p.film, dir / "render.exr");
  writeFilm(p.film, dir / "render.png");
  writePng(stepsPanel(p.film, "INTEGRATION STEPS PER PIXEL"), dir / "steps_heatmap.png");
  writeTextAtomic(dir / "profile.json", toJson(p).dump(2) + "\n");

  std::string why;
  if (runPythonTool("plot_profile.py", {dir.string()}, &why) != 0)
    std::fprintf(stderr, "bendray: warning: no profile charts (%s); profile.json is complete\n", why.c_str());

  if (!args.quiet) {
    std::fprintf(stderr, "%dx%d, %.3f s, %lld steps (%.1f per pixel, p99 %.0f, max %.0f)\n", p.film.width(),
                 p.film.height(), p.stats.seconds, static_cast<long long>(p.stats.steps), p.steps.mean, p.steps.p99,
                 p.steps.max);
    std::fprintf(stderr, "time: integration %.3f s, intersection %.3f s (raw difference %.3f s)\n",
                 p.stats.seconds - p.intersectionSecondsScaled, p.intersectionSecondsScaled, p.intersectionSecondsRaw);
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
  CLI::App* sub = app.add_subcommand("profile", "Render and profile step counts, slow pixels and the time split");
  sub->add_option("scene", args.scene, "Scene file (TOML)")->required();
  sub->add_option("-o,--output", args.output, "Output folder")->required();
  sub->add_option("--backend", args.backend, "cpu (vulkan: not yet supported)")->check(CLI::IsMember({"cpu", "vulkan"}));
  sub->add_option("--set", args.sets, "Override a scene key: section.key=value (repeatable)");
  sub->add_option("--width", args.width, "Override render.width")->check(CLI::PositiveNumber);
  sub->add_option("--height", args.height, "Override render.height")->check(CLI::PositiveNumber);
  sub->add_option("--threads", args.threads, "Worker threads (0: all cores)")->check(CLI::NonNegativeNumber);
  sub->add_flag("-q,--quiet", args.quiet, "No progress bar or summary");
  return {sub, &run};
}

}  // namespace bendray
