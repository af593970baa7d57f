// Colour of thermal light, both renderers: the CIE 1931 2-degree standard observer's
// colour-matching functions, the tristimulus values of a Planck spectrum summed over
// them, and CIE XYZ to linear sRGB / Rec. 709 (docs/physics.md "Light from matter").
// In `freal` (compat.h): double in C++, float in the kernels.
#ifndef BENDRAY_SHARED_CIE_H
#define BENDRAY_SHARED_CIE_H

#include "shared/compat.h"

BR_NAMESPACE_BEGIN

// The CIE 1931 2-degree colour-matching functions x, y, z at 5 nm from 380 nm to 780 nm
// (CIE 015:2004 "Colorimetry", 3rd ed., Table T.4; the CIE 1931 standard observer).
BR_CONST int kCieSamples = 81;
BR_CONST freal kCieFirstNm = FR(380.0);
BR_CONST freal kCieStepNm = FR(5.0);
// One row a wavelength (x, y, z), so that a kernel reads a row with one index.
#ifdef __cplusplus
struct CieRow {
  double x, y, z;
};
#define BR_CIE_ROW(x, y, z) \
  CieRow { x, y, z }
#else
#define CieRow vec3
#define BR_CIE_ROW(x, y, z) vec3(x, y, z)
#endif
BR_TABLE_BEGIN(CieRow, kCie1931, 81)
BR_CIE_ROW(0.001368, 0.000039, 0.006450),      // 380 nm
    BR_CIE_ROW(0.002236, 0.000064, 0.010550),  // 385 nm
    BR_CIE_ROW(0.004243, 0.000120, 0.020050),  // 390 nm
    BR_CIE_ROW(0.007650, 0.000217, 0.036210),  // 395 nm
    BR_CIE_ROW(0.014310, 0.000396, 0.067850),  // 400 nm
    BR_CIE_ROW(0.023190, 0.000640, 0.110200),  // 405 nm
    BR_CIE_ROW(0.043510, 0.001210, 0.207400),  // 410 nm
    BR_CIE_ROW(0.077630, 0.002180, 0.371300),  // 415 nm
    BR_CIE_ROW(0.134380, 0.004000, 0.645600),  // 420 nm
    BR_CIE_ROW(0.214770, 0.007300, 1.039050),  // 425 nm
    BR_CIE_ROW(0.283900, 0.011600, 1.385600),  // 430 nm
    BR_CIE_ROW(0.328500, 0.016840, 1.622960),  // 435 nm
    BR_CIE_ROW(0.348280, 0.023000, 1.747060),  // 440 nm
    BR_CIE_ROW(0.348060, 0.029800, 1.782600),  // 445 nm
    BR_CIE_ROW(0.336200, 0.038000, 1.772110),  // 450 nm
    BR_CIE_ROW(0.318700, 0.048000, 1.744100),  // 455 nm
    BR_CIE_ROW(0.290800, 0.060000, 1.669200),  // 460 nm
    BR_CIE_ROW(0.251100, 0.073900, 1.528100),  // 465 nm
    BR_CIE_ROW(0.195360, 0.090980, 1.287640),  // 470 nm
    BR_CIE_ROW(0.142100, 0.112600, 1.041900),  // 475 nm
    BR_CIE_ROW(0.095640, 0.139020, 0.812950),  // 480 nm
    BR_CIE_ROW(0.058010, 0.169300, 0.616200),  // 485 nm
    BR_CIE_ROW(0.032010, 0.208020, 0.465180),  // 490 nm
    BR_CIE_ROW(0.014700, 0.258600, 0.353300),  // 495 nm
    BR_CIE_ROW(0.004900, 0.323000, 0.272000),  // 500 nm
    BR_CIE_ROW(0.002400, 0.407300, 0.212300),  // 505 nm
    BR_CIE_ROW(0.009300, 0.503000, 0.158200),  // 510 nm
    BR_CIE_ROW(0.029100, 0.608200, 0.111700),  // 515 nm
    BR_CIE_ROW(0.063270, 0.710000, 0.078250),  // 520 nm
    BR_CIE_ROW(0.109600, 0.793200, 0.057250),  // 525 nm
    BR_CIE_ROW(0.165500, 0.862000, 0.042160),  // 530 nm
    BR_CIE_ROW(0.225750, 0.914850, 0.029840),  // 535 nm
    BR_CIE_ROW(0.290400, 0.954000, 0.020300),  // 540 nm
    BR_CIE_ROW(0.359700, 0.980300, 0.013400),  // 545 nm
    BR_CIE_ROW(0.433450, 0.994950, 0.008750),  // 550 nm
    BR_CIE_ROW(0.512050, 1.000000, 0.005750),  // 555 nm
    BR_CIE_ROW(0.594500, 0.995000, 0.003900),  // 560 nm
    BR_CIE_ROW(0.678400, 0.978600, 0.002750),  // 565 nm
    BR_CIE_ROW(0.762100, 0.952000, 0.002100),  // 570 nm
    BR_CIE_ROW(0.842500, 0.915400, 0.001800),  // 575 nm
    BR_CIE_ROW(0.916300, 0.870000, 0.001650),  // 580 nm
    BR_CIE_ROW(0.978600, 0.816300, 0.001400),  // 585 nm
    BR_CIE_ROW(1.026300, 0.757000, 0.001100),  // 590 nm
    BR_CIE_ROW(1.056700, 0.694900, 0.001000),  // 595 nm
    BR_CIE_ROW(1.062200, 0.631000, 0.000800),  // 600 nm
    BR_CIE_ROW(1.045600, 0.566800, 0.000600),  // 605 nm
    BR_CIE_ROW(1.002600, 0.503000, 0.000340),  // 610 nm
    BR_CIE_ROW(0.938400, 0.441200, 0.000240),  // 615 nm
    BR_CIE_ROW(0.854450, 0.381000, 0.000190),  // 620 nm
    BR_CIE_ROW(0.751400, 0.321000, 0.000100),  // 625 nm
    BR_CIE_ROW(0.642400, 0.265000, 0.000050),  // 630 nm
    BR_CIE_ROW(0.541900, 0.217000, 0.000030),  // 635 nm
    BR_CIE_ROW(0.447900, 0.175000, 0.000020),  // 640 nm
    BR_CIE_ROW(0.360800, 0.138200, 0.000010),  // 645 nm
    BR_CIE_ROW(0.283500, 0.107000, 0.000000),  // 650 nm
    BR_CIE_ROW(0.218700, 0.081600, 0.000000),  // 655 nm
    BR_CIE_ROW(0.164900, 0.061000, 0.000000),  // 660 nm
    BR_CIE_ROW(0.121200, 0.044580, 0.000000),  // 665 nm
    BR_CIE_ROW(0.087400, 0.032000, 0.000000),  // 670 nm
    BR_CIE_ROW(0.063600, 0.023200, 0.000000),  // 675 nm
    BR_CIE_ROW(0.046770, 0.017000, 0.000000),  // 680 nm
    BR_CIE_ROW(0.032900, 0.011920, 0.000000),  // 685 nm
    BR_CIE_ROW(0.022700, 0.008210, 0.000000),  // 690 nm
    BR_CIE_ROW(0.015840, 0.005723, 0.000000),  // 695 nm
    BR_CIE_ROW(0.011359, 0.004102, 0.000000),  // 700 nm
    BR_CIE_ROW(0.008111, 0.002929, 0.000000),  // 705 nm
    BR_CIE_ROW(0.005790, 0.002091, 0.000000),  // 710 nm
    BR_CIE_ROW(0.004109, 0.001484, 0.000000),  // 715 nm
    BR_CIE_ROW(0.002899, 0.001047, 0.000000),  // 720 nm
    BR_CIE_ROW(0.002049, 0.000740, 0.000000),  // 725 nm
    BR_CIE_ROW(0.001440, 0.000520, 0.000000),  // 730 nm
    BR_CIE_ROW(0.001000, 0.000361, 0.000000),  // 735 nm
    BR_CIE_ROW(0.000690, 0.000249, 0.000000),  // 740 nm
    BR_CIE_ROW(0.000476, 0.000172, 0.000000),  // 745 nm
    BR_CIE_ROW(0.000332, 0.000120, 0.000000),  // 750 nm
    BR_CIE_ROW(0.000235, 0.000085, 0.000000),  // 755 nm
    BR_CIE_ROW(0.000166, 0.000060, 0.000000),  // 760 nm
    BR_CIE_ROW(0.000117, 0.000042, 0.000000),  // 765 nm
    BR_CIE_ROW(0.000083, 0.000030, 0.000000),  // 770 nm
    BR_CIE_ROW(0.000059, 0.000021, 0.000000),  // 775 nm
    BR_CIE_ROW(0.000042, 0.000015, 0.000000)   // 780 nm
    BR_TABLE_END

    // Planck's spectral radiance B_lambda(T) up to its constant factor 2 h c^2:
    // lambda^-5 / (exp(c2 / (lambda T)) - 1), lambda in micrometres, T in kelvin, with the
    // second radiation constant c2 = h c / k = 14387.77 um K (CODATA 2018).
    BR_INLINE freal planckShape(freal lambdaUm, freal kelvin) {
  const freal l2 = lambdaUm * lambdaUm;
  return FR(1.0) / (l2 * l2 * lambdaUm * (exp(FR(14387.77) / (lambdaUm * kelvin)) - FR(1.0)));
}

// CIE XYZ of a Planck spectrum at temperature T: the sum of B_lambda(T) times the
// colour-matching functions over the table (CIE 015:2004, section 7.1), up to the
// constant factor of planckShape. `referenceY` receives the luminance Y of a Planck
// spectrum at `referenceKelvin`, summed in the same loop (the kernels keep the loop
// rolled: one copy of its body, not 81).
BR_INLINE fvec3 blackbodyXyz(freal kelvin, freal referenceKelvin, BR_OUT(freal) referenceY) {
  fvec3 xyz = fvec3(FR(0.0));
  freal y = FR(0.0);
  BR_DONT_UNROLL
  for (int i = 0; i < kCieSamples; ++i) {
    const freal lambdaUm = (kCieFirstNm + kCieStepNm * freal(i)) * FR(1e-3);
    const fvec3 cmf = fvec3(kCie1931[i].x, kCie1931[i].y, kCie1931[i].z);
    xyz += planckShape(lambdaUm, kelvin) * cmf;
    y += planckShape(lambdaUm, referenceKelvin) * cmf.y;
  }
  referenceY = y * kCieStepNm;
  return xyz * kCieStepNm;
}
BR_INLINE fvec3 blackbodyXyz(freal kelvin) {
  freal y = FR(0.0);
  return blackbodyXyz(kelvin, kelvin, y);
}

// CIE XYZ to linear sRGB / Rec. 709 primaries, D65 white (IEC 61966-2-1:1999, eq. 8).
BR_INLINE fvec3 xyzToLinearSrgb(BR_IN(fvec3) c) {
  return fvec3(FR(3.2406) * c.x - FR(1.5372) * c.y - FR(0.4986) * c.z,
               FR(-0.9689) * c.x + FR(1.8758) * c.y + FR(0.0415) * c.z,
               FR(0.0557) * c.x - FR(0.2040) * c.y + FR(1.0570) * c.z);
}

// The linear sRGB colour of a blackbody at `kelvin`, relative to the luminance Y of a
// blackbody at `referenceKelvin` (so a blackbody at its reference temperature has Y = 1).
BR_INLINE fvec3 blackbodyColor(freal kelvin, freal referenceKelvin) {
  freal referenceY = FR(0.0);
  const fvec3 xyz = blackbodyXyz(kelvin, referenceKelvin, referenceY);
  return xyzToLinearSrgb(xyz / referenceY);
}

// How the sky's light is shifted for the camera (background.doppler, docs/physics.md
// "Light from matter"): the sky is emitted by static observers at infinity and reaches
// the camera with redshift g.
BR_CONST int kSkyDopplerNone = 0;        // the sky's colour as given, whatever g
BR_CONST int kSkyDopplerBolometric = 1;  // every channel a bolometric intensity: times g^4
BR_CONST int kSkyDopplerBlackbody = 2;   // light of a blackbody at a temperature T

// The sky's radiance `sky` (its colour at g = 1) seen with redshift g. Bolometric
// intensity scales with g^4 (I_nu / nu^3 is invariant, Misner, Thorne & Wheeler 1973,
// section 22.6). A blackbody of temperature T seen through g is a blackbody of g T, so
// each channel is multiplied by the ratio of the linear sRGB colours of Planck spectra at
// g T and at T (blackbodyColor, both relative to T's luminance): exact for a sky whose
// colour is that blackbody's, a per-channel tint of the same luminance change otherwise.
// `rest` is blackbodyColor(kelvin, kelvin), computed once a frame.
BR_INLINE fvec3 skyDopplerShift(BR_IN(fvec3) sky, freal g, int mode, freal kelvin,
                                BR_IN(fvec3) rest) {
  if (mode == kSkyDopplerBolometric) return sky * ((g * g) * (g * g));
  if (mode != kSkyDopplerBlackbody) return sky;
  return sky * blackbodyColor(g * kelvin, kelvin) / rest;
}

BR_NAMESPACE_END

#endif  // BENDRAY_SHARED_CIE_H
