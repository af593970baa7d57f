// bendray trace SCENE (--pixel I,J | --ray X,Y,Z,DX,DY,DZ) [--json] [--points]
// One ray with the scene's spacetime, integrator and geometry: the "CPU testing ground
// to get the math right" of the seed paper.
#include "app/commands.h"
#include "core/error.h"
#include "cpu/cpu_renderer.h"
#include "loader/scene_loader.h"
#include "spacetime/observer.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdio>

namespace bendray {

namespace {
struct TraceArgs {
  std::string scene;
  std::string pixel, ray;
  std::vector<std::string> sets;
  bool json = false, points = false;
} args;

nlohmann::json vec(const dvec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }

int run() {
  if (args.pixel.empty() == args.ray.empty())
    throw InputError("", 0, "--pixel/--ray",
                     "give exactly one of --pixel I,J or --ray X,Y,Z,DX,DY,DZ");
  const Scene scene = loadScene(args.scene, args.sets);
  CpuRenderer renderer(scene);
  TraceResult r;
  GeodesicState start;
  if (!args.pixel.empty()) {
    const std::vector<double> ij = parseNumberList(args.pixel, 2, "--pixel");
    if (ij[0] < 0 || ij[1] < 0 || ij[0] >= scene.render.width || ij[1] >= scene.render.height)
      throw InputError("", 0, "--pixel",
                       fmt::format("pixel ({}, {}) is outside the {}x{} image", ij[0], ij[1],
                                   scene.render.width, scene.render.height));
    const double px = std::floor(ij[0]) + 0.5, py = std::floor(ij[1]) + 0.5;
    start = renderer.camera().ray(px, py);
    r = renderer.tracePixel(px, py, args.points);
  } else {
    const std::vector<double> v = parseNumberList(args.ray, 6, "--ray");
    const dvec3 pos(v[0], v[1], v[2]), dir(v[3], v[4], v[5]);
    if (glm::length(dir) == 0)
      throw InputError("", 0, "--ray", "the direction (DX,DY,DZ) must not be zero");
    try {
      start = rayFromPoint(renderer.spacetime(), pos, dir);
    } catch (const RuntimeError& e) {
      throw InputError("", 0, "--ray", e.what());
    }
    r = renderer.traceFrom(pos, dir, args.points);
  }
  const Spacetime& st = renderer.spacetime();
  nlohmann::json j;
  j["fate"] = toString(r.fate);
  j["fate_code"] = static_cast<int>(r.fate);
  j["steps"] = r.steps;
  j["rejected_steps"] = r.rejectedSteps;
  j["segment_queries"] = r.segmentQueries;
  j["model"] = toString(renderer.model());
  j["integrator"] = toString(scene.integrator.method);
  j["escape_direction"] =
      r.fate == Fate::Escaped ? vec(r.escapeDirection) : nlohmann::json(nullptr);
  if (r.hasHit) {
    j["hit"] = {
        {"object", r.hit.object}, {"point", vec(r.hit.point)}, {"normal", vec(r.hit.normal)}};
    if (r.hit.object >= 0 && r.hit.object < static_cast<int>(scene.objects.size()))
      j["hit"]["name"] = scene.objects[static_cast<std::size_t>(r.hit.object)].name;
  } else {
    j["hit"] = nullptr;
  }
  if (r.fate == Fate::Captured) j["captured_by"] = r.capturedBy;
  if (!r.reason.empty()) j["reason"] = r.reason;
  j["constraint_max"] = r.constraintMax;
  j["E"] = photonEnergy(start);
  j["Lz"] = photonAngularMomentum(st, start, st.masses().empty() ? -1 : 0);
  if (st.masses().size() == 1 && st.kind() == ModelKind::Kerr) j["Q"] = carterConstant(st, start);
  j["final_position"] =
      r.hasHit ? vec(r.hit.point) : vec(dvec3(r.state.x.y, r.state.x.z, r.state.x.w));
  j["path_length"] = r.pathLength;
  if (args.points) {
    nlohmann::json pts = nlohmann::json::array();
    for (const GeodesicState& s : r.path) pts.push_back(vec(dvec3(s.x.y, s.x.z, s.x.w)));
    j["points"] = pts;
  }
  if (args.json) {
    std::printf("%s\n", j.dump(2).c_str());
    return kExitSuccess;
  }
  std::printf("fate            %s\n", toString(r.fate));
  if (!r.reason.empty()) std::printf("reason          %s\n", r.reason.c_str());
  std::printf("model           %s, %s\n", toString(renderer.model()),
              toString(scene.integrator.method));
  std::printf("steps           %d accepted, %d rejected, %d segment queries\n", r.steps,
              r.rejectedSteps, r.segmentQueries);
  if (r.fate == Fate::Escaped)
    std::printf("escape          (%.9f, %.9f, %.9f)\n", r.escapeDirection.x, r.escapeDirection.y,
                r.escapeDirection.z);
  if (r.hasHit)
    std::printf("hit             object %d at (%.6f, %.6f, %.6f)\n", r.hit.object, r.hit.point.x,
                r.hit.point.y, r.hit.point.z);
  if (r.fate == Fate::Captured) std::printf("captured by     mass %d\n", r.capturedBy);
  std::printf("constraint max  %.3e\n", r.constraintMax);
  std::printf("E               %.12g\n", j["E"].get<double>());
  std::printf("Lz              %.12g\n", j["Lz"].get<double>());
  if (j.contains("Q")) std::printf("Q               %.12g\n", j["Q"].get<double>());
  std::printf("path length     %.6g\n", r.pathLength);
  if (args.points)
    for (const GeodesicState& s : r.path) std::printf("  %.9g %.9g %.9g\n", s.x.y, s.x.z, s.x.w);
  return kExitSuccess;
}
}  // namespace

CommandSpec registerTrace(CLI::App& app) {
  CLI::App* sub =
      app.add_subcommand("trace", "Trace one ray and report its fate, steps and invariants");
  sub->add_option("scene", args.scene, "Scene file (TOML)")->required();
  sub->add_option("--pixel", args.pixel, "Pixel I,J (column from the left, row from the top)");
  sub->add_option("--ray", args.ray,
                  "Start X,Y,Z and world direction DX,DY,DZ (static observer's frame)");
  sub->add_option("--set", args.sets, "Override a scene key: section.key=value (repeatable)");
  sub->add_flag("--json", args.json, "Machine-readable output");
  sub->add_flag("--points", args.points, "Also list the position after every step");
  return {sub, &run};
}

}  // namespace bendray
