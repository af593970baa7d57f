// Reading camera path files (docs/scale.md "Camera paths"; the path itself and its
// interpolation: scene/camera_path.h).
#pragma once

#include "scene/camera_path.h"

#include <filesystem>

namespace bendray {

// Reads and checks a path file; keys a keyframe leaves out (up, fov) come from
// `defaults` (the scene's camera). Errors are InputErrors naming the file, line and key
// ("keyframes.2.time").
CameraPath loadCameraPath(const std::filesystem::path& file, const CameraSettings& defaults);

}  // namespace bendray
