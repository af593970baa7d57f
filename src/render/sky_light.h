// The sky's light as both renderers shift it (docs/physics.md "Light from matter"):
// background.doppler as the mode of shared::skyDopplerShift (kernels/shared/cie.h), the
// sky's temperature and the colour of a blackbody at it, computed once a frame.
#pragma once

#include "core/math.h"
#include "scene/scene.h"
#include "shared/cie.h"

namespace bendray {

struct SkyLight {
  int mode = shared::kSkyDopplerNone;
  double kelvin = 0;  // blackbody: the sky's temperature
  dvec3 rest{1.0};    // blackbody: shared::blackbodyColor(kelvin, kelvin)
};

inline SkyLight skyLight(const BackgroundSettings& b) {
  SkyLight s;
  s.kelvin = b.temperature;
  switch (b.doppler) {
    case SkyDoppler::None: s.mode = shared::kSkyDopplerNone; break;
    case SkyDoppler::Bolometric: s.mode = shared::kSkyDopplerBolometric; break;
    case SkyDoppler::Blackbody:
      s.mode = shared::kSkyDopplerBlackbody;
      s.rest = shared::blackbodyColor(b.temperature, b.temperature);
      break;
  }
  return s;
}

}  // namespace bendray
