// Backgrounds: the radiance arriving from an asymptotic escape direction.
#pragma once

#include "core/math.h"
#include "scene/scene.h"

#include <memory>

namespace bendray {

class Background {
 public:
  virtual ~Background() = default;
  // direction: unit world vector, the direction the traced-back ray escapes to.
  // footprint: angular radius (radians) of the ray's pixel there, for filtering.
  virtual dvec3 radiance(const dvec3& direction, double footprint) const = 0;
};

// Throws InputError (naming the scene file and background.path) when an image cannot be
// read.
std::unique_ptr<Background> makeBackground(const BackgroundSettings& settings,
                                           const std::filesystem::path& sceneFile);

}  // namespace bendray
