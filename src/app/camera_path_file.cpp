#include "app/camera_path_file.h"

#include "core/error.h"
#include "loader/toml_reader.h"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <fstream>
#include <sstream>

namespace bendray {

CameraPath loadCameraPath(const std::filesystem::path& file, const CameraSettings& defaults) {
  CameraPath path;
  path.file = file;
  {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(file.string(), 0, "", "cannot open the camera path file");
    std::ostringstream text;
    text << in.rdbuf();
    path.text = text.str();
  }
  toml::table root;
  try {
    root = toml::parse(path.text, file.string());
  } catch (const toml::parse_error& e) {
    throw InputError(file.string(), static_cast<int>(e.source().begin.line), "",
                     fmt::format("TOML syntax error: {}", e.description()));
  }
  TomlDocument doc(file.string(), {});
  TableReader top(doc, &root, "", 1);
  top.allowOnly({"fps", "interpolation", "keyframes"}, "a camera path");
  path.fps = top.number("fps", 30, Range::open(0, 1e6));
  path.interpolation = top.choice<PathInterpolation>(
      "interpolation", PathInterpolation::CatmullRom,
      {{"catmull-rom", PathInterpolation::CatmullRom}, {"linear", PathInterpolation::Linear}});
  if (!top.has("keyframes"))
    top.fail("keyframes", "missing: a camera path needs at least one [[keyframes]] table");
  for (const TableReader& k : top.tableArray("keyframes")) {
    k.allowOnly({"time", "position", "look_at", "up", "fov"}, "a keyframe");
    for (const char* required : {"time", "position", "look_at"})
      if (!k.has(required))
        doc.failAtLine(k.line(), k.keyName(required),
                       "missing (every keyframe needs time, position and look_at)");
    CameraKeyframe key;
    key.time = k.number("time", 0);
    key.position = k.vector3("position", {});
    key.lookAt = k.vector3("look_at", {});
    key.up = k.vector3("up", defaults.up, Range::any(), true);
    key.fov = k.number("fov", defaults.fov, Range::open(0, 180));
    if (glm::length(key.lookAt - key.position) == 0)
      k.fail("look_at", "equals position: the camera looks nowhere");
    if (glm::length(glm::cross(glm::normalize(key.lookAt - key.position), glm::normalize(key.up))) <
        1e-9)
      k.fail("up", "is parallel to the view direction");
    if (!path.keyframes.empty() && !(key.time > path.keyframes.back().time))
      k.fail("time", fmt::format("expected a time after the keyframe before ({} s), found {} s",
                                 path.keyframes.back().time, key.time));
    path.keyframes.push_back(key);
  }
  if (path.keyframes.empty()) top.fail("keyframes", "expected at least one keyframe");
  return path;
}

}  // namespace bendray
