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
BR_TABLE_BEGIN(freal, kCie1931, 243)
FR(0.001368), FR(0.000039), FR(0.006450),      // 380 nm
    FR(0.002236), FR(0.000064), FR(0.010550),  // 385 nm
    FR(0.004243), FR(0.000120), FR(0.020050),  // 390 nm
    FR(0.007650), FR(0.000217), FR(0.036210),  // 395 nm
    FR(0.014310), FR(0.000396), FR(0.067850),  // 400 nm
    FR(0.023190), FR(0.000640), FR(0.110200),  // 405 nm
    FR(0.043510), FR(0.001210), FR(0.207400),  // 410 nm
    FR(0.077630), FR(0.002180), FR(0.371300),  // 415 nm
    FR(0.134380), FR(0.004000), FR(0.645600),  // 420 nm
    FR(0.214770), FR(0.007300), FR(1.039050),  // 425 nm
    FR(0.283900), FR(0.011600), FR(1.385600),  // 430 nm
    FR(0.328500), FR(0.016840), FR(1.622960),  // 435 nm
    FR(0.348280), FR(0.023000), FR(1.747060),  // 440 nm
    FR(0.348060), FR(0.029800), FR(1.782600),  // 445 nm
    FR(0.336200), FR(0.038000), FR(1.772110),  // 450 nm
    FR(0.318700), FR(0.048000), FR(1.744100),  // 455 nm
    FR(0.290800), FR(0.060000), FR(1.669200),  // 460 nm
    FR(0.251100), FR(0.073900), FR(1.528100),  // 465 nm
    FR(0.195360), FR(0.090980), FR(1.287640),  // 470 nm
    FR(0.142100), FR(0.112600), FR(1.041900),  // 475 nm
    FR(0.095640), FR(0.139020), FR(0.812950),  // 480 nm
    FR(0.058010), FR(0.169300), FR(0.616200),  // 485 nm
    FR(0.032010), FR(0.208020), FR(0.465180),  // 490 nm
    FR(0.014700), FR(0.258600), FR(0.353300),  // 495 nm
    FR(0.004900), FR(0.323000), FR(0.272000),  // 500 nm
    FR(0.002400), FR(0.407300), FR(0.212300),  // 505 nm
    FR(0.009300), FR(0.503000), FR(0.158200),  // 510 nm
    FR(0.029100), FR(0.608200), FR(0.111700),  // 515 nm
    FR(0.063270), FR(0.710000), FR(0.078250),  // 520 nm
    FR(0.109600), FR(0.793200), FR(0.057250),  // 525 nm
    FR(0.165500), FR(0.862000), FR(0.042160),  // 530 nm
    FR(0.225750), FR(0.914850), FR(0.029840),  // 535 nm
    FR(0.290400), FR(0.954000), FR(0.020300),  // 540 nm
    FR(0.359700), FR(0.980300), FR(0.013400),  // 545 nm
    FR(0.433450), FR(0.994950), FR(0.008750),  // 550 nm
    FR(0.512050), FR(1.000000), FR(0.005750),  // 555 nm
    FR(0.594500), FR(0.995000), FR(0.003900),  // 560 nm
    FR(0.678400), FR(0.978600), FR(0.002750),  // 565 nm
    FR(0.762100), FR(0.952000), FR(0.002100),  // 570 nm
    FR(0.842500), FR(0.915400), FR(0.001800),  // 575 nm
    FR(0.916300), FR(0.870000), FR(0.001650),  // 580 nm
    FR(0.978600), FR(0.816300), FR(0.001400),  // 585 nm
    FR(1.026300), FR(0.757000), FR(0.001100),  // 590 nm
    FR(1.056700), FR(0.694900), FR(0.001000),  // 595 nm
    FR(1.062200), FR(0.631000), FR(0.000800),  // 600 nm
    FR(1.045600), FR(0.566800), FR(0.000600),  // 605 nm
    FR(1.002600), FR(0.503000), FR(0.000340),  // 610 nm
    FR(0.938400), FR(0.441200), FR(0.000240),  // 615 nm
    FR(0.854450), FR(0.381000), FR(0.000190),  // 620 nm
    FR(0.751400), FR(0.321000), FR(0.000100),  // 625 nm
    FR(0.642400), FR(0.265000), FR(0.000050),  // 630 nm
    FR(0.541900), FR(0.217000), FR(0.000030),  // 635 nm
    FR(0.447900), FR(0.175000), FR(0.000020),  // 640 nm
    FR(0.360800), FR(0.138200), FR(0.000010),  // 645 nm
    FR(0.283500), FR(0.107000), FR(0.000000),  // 650 nm
    FR(0.218700), FR(0.081600), FR(0.000000),  // 655 nm
    FR(0.164900), FR(0.061000), FR(0.000000),  // 660 nm
    FR(0.121200), FR(0.044580), FR(0.000000),  // 665 nm
    FR(0.087400), FR(0.032000), FR(0.000000),  // 670 nm
    FR(0.063600), FR(0.023200), FR(0.000000),  // 675 nm
    FR(0.046770), FR(0.017000), FR(0.000000),  // 680 nm
    FR(0.032900), FR(0.011920), FR(0.000000),  // 685 nm
    FR(0.022700), FR(0.008210), FR(0.000000),  // 690 nm
    FR(0.015840), FR(0.005723), FR(0.000000),  // 695 nm
    FR(0.011359), FR(0.004102), FR(0.000000),  // 700 nm
    FR(0.008111), FR(0.002929), FR(0.000000),  // 705 nm
    FR(0.005790), FR(0.002091), FR(0.000000),  // 710 nm
    FR(0.004109), FR(0.001484), FR(0.000000),  // 715 nm
    FR(0.002899), FR(0.001047), FR(0.000000),  // 720 nm
    FR(0.002049), FR(0.000740), FR(0.000000),  // 725 nm
    FR(0.001440), FR(0.000520), FR(0.000000),  // 730 nm
    FR(0.001000), FR(0.000361), FR(0.000000),  // 735 nm
    FR(0.000690), FR(0.000249), FR(0.000000),  // 740 nm
    FR(0.000476), FR(0.000172), FR(0.000000),  // 745 nm
    FR(0.000332), FR(0.000120), FR(0.000000),  // 750 nm
    FR(0.000235), FR(0.000085), FR(0.000000),  // 755 nm
    FR(0.000166), FR(0.000060), FR(0.000000),  // 760 nm
    FR(0.000117), FR(0.000042), FR(0.000000),  // 765 nm
    FR(0.000083), FR(0.000030), FR(0.000000),  // 770 nm
    FR(0.000059), FR(0.000021), FR(0.000000),  // 775 nm
    FR(0.000042), FR(0.000015),
    FR(0.000000)  // 780 nm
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
    const fvec3 cmf = fvec3(kCie1931[3 * i], kCie1931[3 * i + 1], kCie1931[3 * i + 2]);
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

BR_NAMESPACE_END

#endif  // BENDRAY_SHARED_CIE_H
