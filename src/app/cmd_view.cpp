// bendray view SCENE [--headless --path FILE] [--width W --height H] [--set KEY=VALUE]...
//                    [--target-ms MS] [--accumulate N] [--orbit MASS] [--no-hud] [--validation]
//                    [--device N] [--compare-height H] [--compare-every N]
// The interactive viewer (docs/viewer.md); headless, a camera path's frames with the frame
// times summarised (p50, p99, max) and, with --compare-every, sampled frames compared with
// the CPU reference.
#include "app/camera_path_file.h"
#include "app/commands.h"
#include "core/error.h"
#include "loader/scene_loader.h"
#include "viewer/viewer.h"

namespace bendray {

namespace {

struct ViewArgs {
  std::string scene, path;
  std::vector<std::string> sets;
  bool headless = false, validation = false, noHud = false;
  int width = 0, height = 0, accumulate = 16, device = -1, orbit = -1;
  int compareHeight = 90, compareEvery = 0;
  double targetMs = 1000.0 / 60.0;
};
ViewArgs args;
CLI::Option* targetOption = nullptr;

int run() {
  ViewerOptions o;
  o.scene = args.scene;
  o.overrides = args.sets;
  o.headless = args.headless;
  o.width = args.width;
  o.height = args.height;
  // Headless frames are full size unless --target-ms asks for a frame time to hold.
  o.targetMs = args.headless && targetOption->count() == 0 ? 0 : args.targetMs;
  o.accumulate = args.accumulate;
  o.validation = args.validation;
  o.device = args.device;
  o.startOrbit = args.orbit;
  o.hud = !args.noHud;
  o.compareHeight = args.compareHeight;
  o.compareEvery = args.compareEvery;
  if (o.compareEvery > 0 && !args.headless)
    throw InputError("", 0, "--compare-every",
                     "--compare-every samples the headless flight: add --headless (in the window, "
                     "V compares the view)");
  if (!args.path.empty()) {
    if (!args.headless)
      throw InputError("", 0, "--path", "--path is the headless flight: add --headless");
    o.flight = loadCameraPath(args.path, loadScene(args.scene, args.sets).camera);
  } else if (args.headless) {
    throw InputError("", 0, "--path", "--headless flies a camera path: give --path FILE");
  }
  return runViewer(o);
}

}  // namespace

CommandSpec registerView(CLI::App& app) {
  CLI::App* sub = app.add_subcommand("view", "Fly through a scene in a window (Vulkan)");
  sub->add_option("scene", args.scene, "Scene file (TOML); saving it reloads it")->required();
  sub->add_flag(
      "--headless", args.headless,
      "No window: render the --path flight's frames and print the frame times (p50, p99, max)");
  sub->add_option("--path", args.path, "Camera path (TOML [[keyframes]]) flown with --headless");
  sub->add_option("--width", args.width, "Window (headless: frame) width; default render.width")
      ->check(CLI::PositiveNumber);
  sub->add_option("--height", args.height, "Window (headless: frame) height; default render.height")
      ->check(CLI::PositiveNumber);
  sub->add_option("--set", args.sets, "Override a scene key: section.key=value (repeatable)");
  targetOption =
      sub->add_option(
             "--target-ms", args.targetMs,
             "Frame time to hold while moving by lowering the resolution (0: never lower it; headless: "
             "only when given)")
          ->check(CLI::NonNegativeNumber);
  sub->add_option("--accumulate", args.accumulate, "Jittered samples a still view accumulates")
      ->check(CLI::Range(1, 1024));
  sub->add_option("--orbit", args.orbit, "Start in orbit around this mass (index from 0)")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--no-hud", args.noHud, "No heads-up display (H hides and shows it)");
  sub->add_flag("--validation", args.validation,
                "Khronos validation layer; any message it gives makes the exit status 1");
  sub->add_option("--device", args.device, "Vulkan device index (bendray info lists them)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option(
         "--compare-height", args.compareHeight,
         "Rows of the view compared with the CPU reference (V; headless: --compare-every); "
         "the width keeps the frame's aspect")
      ->check(CLI::Range(1, 4320));
  sub->add_option("--compare-every", args.compareEvery,
                  "Headless: compare every N-th frame (from frame 0) with the CPU reference and "
                  "print the compare numbers")
      ->check(CLI::PositiveNumber);
  sub->footer(
      "Keys: W/A/S/D/Q/E fly, left mouse turns, wheel speed, Tab orbit, 1/2/3 colour/fates/steps, "
      "F fp32/fp64, U adaptive/uniform, M model, I integrator, [ ] accuracy, +/- samples, V compare the "
      "view with the CPU, 4 its difference map, C copy camera, P screenshot, R record a flight, H HUD, "
      "Esc quit.\n"
      "Exit status: 0 closed, Esc or Ctrl-C; 1 runtime failure or a validation message; 2 bad input "
      "(file, line and key named).");
  return {sub, &run};
}

}  // namespace bendray
