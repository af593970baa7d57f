// Skies (environment_map.h): the image is opened and filtered by the image module
// (image_module.h, OpenImageIO's TextureSystem); the rotation and intensity are applied
// here.
#include "image/environment_map.h"

#include <cmath>

namespace bendray {

EnvironmentMap::EnvironmentMap(const std::filesystem::path& image, double intensity,
                               double rotationDegrees, const std::filesystem::path& sceneFile)
    : lookup_(imageModule().openEnvironment(image, sceneFile)), intensity_(intensity) {
  // The map direction of a world direction: the sky is turned by +rotation about +y,
  // so look up the map at the world direction turned by -rotation. Columns of a GLM
  // matrix are the images of the basis vectors.
  const double theta = rotationDegrees * kPi / 180.0;
  const double c = std::cos(theta), s = std::sin(theta);
  worldToMap_ = dmat3(dvec3(c, 0, s), dvec3(0, 1, 0), dvec3(-s, 0, c));
}

EnvironmentMap::~EnvironmentMap() = default;

dvec3 EnvironmentMap::radiance(const dvec3& direction, double footprint) const {
  return lookup_->radiance(glm::normalize(worldToMap_ * direction), footprint) * intensity_;
}

}  // namespace bendray
