// How a pixel becomes display colour, written once for the host and the kernels: the tone
// transform of .png/.jpg output (image_io.h toneMap), the viewer's fate colours and
// steps heat map (docs/viewer.md, "The HUD"), and the fate a pixel record carries
// (GpuPixel::fate, which the kernel may have marked with BR_FATE_LOOP_CAP). The viewer's
// display pass (kernels/display.comp) evaluates them on the device; the host evaluates
// them for files and for the tests that hold the two to each other.
#ifndef BENDRAY_SHARED_DISPLAY_H
#define BENDRAY_SHARED_DISPLAY_H

#include "compat.h"
#include "fate.h"

// Tone curves (ToneCurve in src/scene/scene.h, in its order).
#define BR_TONE_ACES 0
#define BR_TONE_REINHARD 1
#define BR_TONE_CLAMP 2

// What the viewer shows (Overlay in src/viewer/display.h, in its order).
#define BR_OVERLAY_COLOUR 0
#define BR_OVERLAY_FATES 1
#define BR_OVERLAY_STEPS 2

// The display pass's statistics buffer (uint words): the pixels of each fate, the most
// steps of a pixel (the bits of a non-negative float, which order as the floats do), then
// one float sum of the steps for each workgroup.
#define BR_DISPLAY_STATS_FATES 0
#define BR_DISPLAY_STATS_MOST_STEPS BR_FATE_COUNT
#define BR_DISPLAY_STATS_SUMS (BR_FATE_COUNT + 1)
// The display kernel's bindings (a descriptor set of its own) and work: a workgroup of
// BR_DISPLAY_LOCAL_SIZE invocations converts BR_DISPLAY_GROUP_PIXELS consecutive pixels
// (row-major), invocation l the pixels l, l + BR_DISPLAY_LOCAL_SIZE, ... of them, so that
// neighbouring invocations read neighbouring records and the workgroup's reduction (its
// barriers, its shared atomics) comes once per 4,096 pixels.
// The pixel records come in BR_CHUNKS buffers as the render kernel writes them
// (gpu_scene.h): chunk 0 at BR_DISPLAY_BINDING_PIXELS, chunk c at
// BR_DISPLAY_BINDING_PIXELS_1 + c - 1.
#define BR_DISPLAY_BINDING_PIXELS 0
#define BR_DISPLAY_BINDING_BGRA 1
#define BR_DISPLAY_BINDING_STATS 2
#define BR_DISPLAY_BINDING_PIXELS_1 3
#define BR_DISPLAY_LOCAL_SIZE 256
#define BR_DISPLAY_GROUP_PIXELS 4096

BR_NAMESPACE_BEGIN

// The display pass's push constants. Stage 0 counts (fates, most steps, the steps' sums)
// and writes the colour and fates overlays; stage 1 writes the steps heat map, which
// needs stage 0's most steps.
struct GpuDisplayPush {
  int pixels;   // width x height
  int overlay;  // BR_OVERLAY_*
  int stage;
  float colourScale;    // samples the colour is averaged over / samples traced so far
  int pixelChunkShift;  // log2 of the records per chunk (GpuPush::pixelChunkShift)
};

// sRGB transfer function (IEC 61966-2-1:1999, the encoding of linear values): linear
// light in [0, 1] to the non-linear sRGB value in [0, 1].
BR_INLINE freal srgbEncode(freal linear) {
  if (linear <= FR(0.0031308)) return FR(12.92) * linear;
  return FR(1.055) * pow(linear, FR(1.0) / FR(2.4)) - FR(0.055);
}

// Filmic curve: Narkowicz, "ACES Filmic Tone Mapping Curve" (blog post, January 2016), a
// rational fit to the ACES reference rendering and output transforms. Maps [0, inf) to
// [0, ~1); clamped to [0, 1].
BR_INLINE freal acesFilmic(freal x) {
  // Past saturation (the limit a/c > 1 is clamped); avoids inf / inf.
  if (x > FR(1e6)) return FR(1.0);
  const freal a = FR(2.51), b = FR(0.03), c = FR(2.43), d = FR(0.59), e = FR(0.14);
  return clamp((x * (a * x + b)) / (x * (c * x + d) + e), FR(0.0), FR(1.0));
}

// The tone curve on one linear channel value (>= 0) after exposure: ACES filmic, Reinhard
// x / (1 + x) (Reinhard, Stark, Shirley & Ferwerda 2002, eq. 3) or clamp to [0, 1].
BR_INLINE freal toneCurveValue(freal x, int curve) {
  if (curve == BR_TONE_ACES) return acesFilmic(x);
  if (curve == BR_TONE_REINHARD) return x > FR(1e30) ? FR(1.0) : x / (FR(1.0) + x);
  return min(x, FR(1.0));
}

// One channel of linear radiance to display sRGB in [0, 1]: times `scale` (2^exposure),
// the curve, the sRGB transfer function. NaN and negative radiance (a failed ray, a
// ringing filter) display as black.
BR_INLINE freal displayChannel(freal linear, freal scale, int curve) {
  freal v = linear * scale;
  if (!(v > FR(0.0))) v = FR(0.0);
  return clamp(srgbEncode(toneCurveValue(v, curve)), FR(0.0), FR(1.0));
}

// A display value in [0, 1] as an 8-bit code (rounded to nearest).
BR_INLINE uint displayByte(freal v) {
  return uint(floor(clamp(v, FR(0.0), FR(1.0)) * FR(255.0) + FR(0.5)));
}

// The fate colours of the fates overlay, sRGB bytes 0xRRGGBB by fate: escaped sky blue,
// captured black, hit green, budget exhausted orange, numerical failure magenta.
BR_INLINE uint fateColourRgb(int fate) {
  if (fate == BR_FATE_ESCAPED) return 0x4682DCu;           // 70, 130, 220
  if (fate == BR_FATE_CAPTURED) return 0x000000u;          // 0, 0, 0
  if (fate == BR_FATE_HIT) return 0x3CC850u;               // 60, 200, 80
  if (fate == BR_FATE_BUDGET_EXHAUSTED) return 0xFAA014u;  // 250, 160, 20
  return 0xF000DCu;                                        // 240, 0, 220
}

// The steps heat map's position of a pixel with `steps` steps in a frame whose most is
// `most`: logarithmic, 0 for none, 1 for the most (at least 1 step).
// A NaN count is 0.
BR_INLINE freal heatPosition(freal steps, freal most) {
  const freal s = steps > FR(0.0) ? steps : FR(0.0);
  const freal m = most > FR(1.0) ? most : FR(1.0);
  return log(FR(1.0) + s) / log(FR(1.0) + m);
}

// A perceptually ordered ramp for the heat map: black, purple, red, yellow, white at
// t = 0, 1/4, 1/2, 3/4, 1 (linear between them, NaN as 0); display values in [0, 1].
BR_INLINE fvec3 heatStop(int k) {
  if (k == 0) return fvec3(FR(0.0), FR(0.0), FR(0.0));
  if (k == 1) return fvec3(FR(0.35), FR(0.05), FR(0.55));
  if (k == 2) return fvec3(FR(0.85), FR(0.15), FR(0.15));
  if (k == 3) return fvec3(FR(1.0), FR(0.8), FR(0.1));
  return fvec3(FR(1.0), FR(1.0), FR(1.0));
}

BR_INLINE fvec3 heatColour(freal t) {
  if (!(t > FR(0.0))) t = FR(0.0);  // NaN too, before the integer conversion
  t = min(t, FR(1.0)) * FR(4.0);
  const int k = min(int(t), 3);
  const freal f = t - freal(k);
  return heatStop(k) * (FR(1.0) - f) + heatStop(k + 1) * f;
}

// The fate (BR_FATE_*) of a pixel record's fate value, and in `flags` what was unusual
// about it: 1 the kernel marked it with BR_FATE_LOOP_CAP (the device ended the ray's loops
// early), 2 it was out of range (NaN, not whole, not a fate), reported as a numerical
// failure.
BR_INLINE int recordedFate(freal raw, BR_OUT(int) flags) {
  flags = 0;
  freal value = raw;
  if (value >= freal(BR_FATE_LOOP_CAP) && value < freal(BR_FATE_LOOP_CAP + BR_FATE_COUNT)) {
    flags = 1;
    value -= freal(BR_FATE_LOOP_CAP);
  }
  // Comparisons first: a NaN or a huge value must not reach the integer conversion.
  if (!(value >= FR(0.0) && value < freal(BR_FATE_COUNT)) || value != floor(value)) {
    flags = 2;
    return BR_FATE_NUMERICAL_FAILURE;
  }
  return int(value);
}

BR_NAMESPACE_END

#endif  // BENDRAY_SHARED_DISPLAY_H
