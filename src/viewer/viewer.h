// `bendray view` (docs/viewer.md): the scene rendered continuously by the adaptive Vulkan
// renderer into a window (presenter.h), flown through with the mouse and keys (flight.h),
// at a resolution that holds the target frame time while moving (resolution.h), reloaded
// when its file is saved, compared on request with the CPU reference (cpu_reference.h);
// or, headless, the same loop over a camera path's frames with the frame times
// summarised at the end (frame_stats.h).
#pragma once

#include "scene/camera_path.h"
#include "scene/scene.h"

#include <filesystem>
#include <string>
#include <vector>

namespace bendray {

struct ViewerOptions {
  std::filesystem::path scene;
  std::vector<std::string> overrides;  // --set section.key=value
  bool headless = false;
  CameraPath flight;                // the headless flight (app/camera_path_file.h reads it)
  int width = 0, height = 0;        // the window's (headless: the frames') size; 0: the scene's
  double targetMs = 1000.0 / 60.0;  // frame time to hold while moving; 0: full resolution always
  int accumulate = 16;              // jittered samples a still view accumulates
  bool validation = false;          // Khronos validation layer; its messages end the run with 1
  int device = -1;
  int startOrbit = -1;  // orbit around this mass from the start (-1: free flight)
  bool hud = true;      // the Dear ImGui HUD (H hides and shows it)
  // Comparing the view with the CPU reference (V; docs/viewer.md, "Comparing with the
  // CPU"): the compared view's height (its width keeps the frame's aspect); headless,
  // every compareEvery-th frame of the flight from frame 0 (0: none).
  int compareHeight = 90;
  int compareEvery = 0;
};

// Runs the viewer; the exit status (0 closed or interrupted, 1 a runtime failure or a
// validation message). Bad input throws InputError.
int runViewer(const ViewerOptions& options);

// The [camera] TOML of a view (the "copy camera" key).
std::string cameraToml(const CameraSettings& camera);

}  // namespace bendray
