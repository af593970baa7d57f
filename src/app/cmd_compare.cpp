// bendray compare REFERENCE.exr TEST.exr [--json] [--heatmap OUT.png] [--pixel-angle RAD]
//                 [--fov DEG] [--camera X,Y,Z]
#include "analysis/compare.h"
#include "app/commands.h"
#include "core/error.h"
#include "image/image_io.h"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>

namespace bendray {

namespace {
struct CompareArgs {
  std::string reference, test, heatmap;
  bool json = false;
  double pixelAngle = 0, fov = 0;
  std::vector<double> camera;
} args;

int run() {
  if (!args.heatmap.empty()) {
    std::string ext = std::filesystem::path(args.heatmap).extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".png")
      throw InputError("", 0, "--heatmap",
                       fmt::format("expected a .png file, found '{}'", args.heatmap));
  }
  const Film reference = readFilm(args.reference);
  const Film test = readFilm(args.test);
  CompareOptions options;
  options.pixelAngle = args.pixelAngle;
  options.fovDegrees = args.fov;
  if (!args.camera.empty()) {
    options.hasCamera = true;
    options.camera = dvec3(args.camera[0], args.camera[1], args.camera[2]);
  }
  options.referenceName = args.reference;
  options.testName = args.test;
  const CompareResult result = compareFilms(reference, test, options);
  if (!args.heatmap.empty()) writePng(compareHeatmap(result), args.heatmap);
  if (args.json) {
    nlohmann::json j = toJson(result);
    j["reference"] = args.reference;
    j["test"] = args.test;
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::fputs(summaryText(result, options).c_str(), stdout);
    if (!args.heatmap.empty()) std::printf("heatmap: %s\n", args.heatmap.c_str());
  }
  return kExitSuccess;
}
}  // namespace

CommandSpec registerCompare(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "compare",
      "Compare a test image with a reference (fates, colour, escape directions, hit points)");
  sub->add_option("reference", args.reference, "Reference .exr (e.g. the CPU render)")->required();
  sub->add_option("test", args.test, "Test .exr")->required();
  sub->add_flag("--json", args.json, "Print the metrics as JSON");
  sub->add_option("--heatmap", args.heatmap,
                  "Write disagreement / colour / escape-error maps to this .png");
  sub->add_option(
         "--pixel-angle", args.pixelAngle,
         "Pixel angle in radians for escape errors (default: the bendray:pixel_angle metadata)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--fov", args.fov,
                  "Vertical field of view in degrees, when the images carry no pixel angle")
      ->check(CLI::Range(0.0, 180.0));
  sub->add_option(
         "--camera", args.camera,
         "Camera position X,Y,Z for hit-point errors (default: the bendray:camera_position metadata)")
      ->expected(3)
      ->delimiter(',');
  return {sub, &run};
}

}  // namespace bendray
