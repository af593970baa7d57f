// The sky's formulas both renderers evaluate: the checkerboard's square wave and its
// box-filtered mean (src/image/background.cpp CheckerBackground), the star spot's width
// (src/image/star_field.cpp), and sRGB decoding of 8-bit sky images
// (src/image/environment_map.cpp, and the Vulkan renderer's sky upload). In `sreal`
// (compat.h): double in C++, float in the render kernel.
#ifndef BENDRAY_SHARED_SKY_H
#define BENDRAY_SHARED_SKY_H

#include "shared/compat.h"

BR_NAMESPACE_BEGIN

// q(x) = floor(x / size) mod 2, the square wave of squares `size` wide.
BR_INLINE sreal squareWave(sreal x, sreal size) {
  const sreal index = floor(x / size);
  return index - SR(2.0) * floor(index / SR(2.0));
}
// The integral of q from 0 to x: whole periods of 2 size contribute `size` each, plus the
// part of the last period past its first half.
BR_INLINE sreal squareWaveIntegral(sreal x, sreal size) {
  const sreal period = SR(2.0) * size;
  const sreal periods = floor(x / period);
  return periods * size + max(SR(0.0), x - periods * period - size);
}
// The mean of q over [x - h, x + h]: exact (not rounded) inside one square, else the
// difference of the integral over the interval's length.
BR_INLINE sreal meanSquareWave(sreal x, sreal h, sreal size) {
  if (floor((x - h) / size) == floor((x + h) / size)) return squareWave(x, size);
  return (squareWaveIntegral(x + h, size) - squareWaveIntegral(x - h, size)) / (SR(2.0) * h);
}

// Angular width (radians, 0.02 degrees) of a star's von Mises-Fisher spot before the
// footprint is added, and where the kernel exp(-kappa (1 - cos theta)) is cut off
// (fallen to e^-kStarCutoff).
BR_CONST sreal kStarAngularSigma = SR(0.02) * SR(3.14159265358979323846) / SR(180.0);
BR_CONST sreal kStarCutoff = SR(10.0);

// sRGB decoding (IEC 61966-2-1:1999): a non-linear value in [0, 1] to linear light, in
// float (8-bit texels).
BR_INLINE float srgbDecode(float encoded) {
  if (encoded <= 0.04045f) return encoded / 12.92f;
  return pow((encoded + 0.055f) / 1.055f, 2.4f);
}

BR_NAMESPACE_END

#endif  // BENDRAY_SHARED_SKY_H
