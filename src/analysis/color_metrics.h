// Image-quality metrics on display colour: sRGB <-> CIELAB (D65), the CIEDE2000 colour
// difference, and SSIM on luminance. Pure functions; compare.h applies them to films.
#pragma once

#include "core/math.h"

#include <vector>

namespace bendray {

// Display (non-linear) sRGB in [0, 1] to linear sRGB (IEC 61966-2-1:1999 decoding).
double srgbDecode(double encoded);

// Display sRGB in [0, 1] to CIELAB (L*, a*, b*) relative to the D65 white: the sRGB
// primaries' RGB -> XYZ matrix of IEC 61966-2-1 (4 decimals, as the standard prints it),
// then CIE 15:2004 eq. 8.4-8.6 with the white Xn, Yn, Zn = 0.9505, 1, 1.0890 that the
// matrix gives for RGB (1, 1, 1), so that display white is exactly L* = 100, a* = b* = 0.
dvec3 srgbToLab(const dvec3& srgb);

// CIEDE2000 colour difference (kL = kC = kH = 1) as written out step by step in Sharma,
// Wu & Dalal, "The CIEDE2000 color-difference formula: implementation notes,
// supplementary test data, and mathematical observations", Color Res. Appl. 30 (2005),
// eq. 1-23 (including their notes on the mean hue and the hue difference when one
// chroma is zero).
double deltaE2000(const dvec3& lab1, const dvec3& lab2);

// Luminance plane of a width x height image, row-major.
struct Plane {
  int width = 0, height = 0;
  std::vector<double> values;
  double at(int i, int j) const { return values[static_cast<std::size_t>(j) * width + i]; }
};

// Mean structural similarity (Wang, Bovik, Sheikh & Simoncelli, "Image quality
// assessment: from error visibility to structural similarity", IEEE TIP 13 (2004),
// eq. 13 with the authors' choices: an 11x11 circular-symmetric Gaussian window of
// sigma 1.5 normalized to unit sum, K1 = 0.01, K2 = 0.03, dynamic range L = 1).
// Like the authors' reference implementation the map covers the positions where the
// whole window fits ("valid"); for an image smaller than the window in a direction the
// window is cropped to the image there and renormalized. Returns the mean of the map;
// `map` (optional) receives it per pixel (window centre), NaN where not evaluated.
double ssim(const Plane& x, const Plane& y, std::vector<double>* map = nullptr);

}  // namespace bendray
