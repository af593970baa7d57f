// The set-up both renderers share, written once: the model choice of `spacetime.model =
// "auto"` (spacetime/model_choice.h), the spacetime built from the masses, the camera
// and its tetrad, and the segment tolerance derived from the pixel footprint. The CPU
// reference (cpu/) and the Vulkan renderer (vulkan/) each start from a RenderSetup, so the
// two cannot disagree on what they render.
#pragma once

#include "geodesic/camera.h"
#include "scene/scene.h"
#include "spacetime/spacetime.h"

#include <memory>

namespace bendray {

struct RenderSetup {
  Scene scene;  // with the auto choice applied
  ModelKind model = ModelKind::Flat;
  std::unique_ptr<Spacetime> spacetime;
  std::unique_ptr<Camera> camera;
};

// Applies the auto choice (applyAutoChoice with the integrator chosen too), resolves the
// model and builds the spacetime (no masses for the flat model) and the camera at the
// scene's resolution. Throws InputError / RuntimeError as those do (a camera inside a
// horizon).
RenderSetup makeRenderSetup(const Scene& scene);

// The segment tolerance derived from the pixel footprint when the scene leaves
// integrator.segment_tolerance at 0: the accuracy target's share of the footprint at the
// distance of the nearest mass from the camera (or of look_at without masses).
double footprintSegmentTolerance(const Scene& scene, const Spacetime& spacetime,
                                 const Camera& camera);

}  // namespace bendray
