// Writing and reading films. .exr holds every AOV as named float channels; .png/.jpg
// hold the tone-mapped colour only. A file is written completely or not at all
// (core/atomic_file.h). EXR and PNG are handled with OpenEXR and libpng; JPEG by the
// image module (image_module.h), loaded on first use.
#pragma once

#include "image/film.h"
#include "scene/scene.h"

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace bendray {

// The display transform of .png/.jpg output: scale = 2^exposure (times key / L_avg with
// autoExposure), then the curve, then the sRGB transfer function.
struct ToneMapSettings {
  double exposure = 0;        // stops
  bool autoExposure = false;  // writeFilm: scale the film's log-average luminance to `key`
  double key = 0.18;
  ToneCurve curve = ToneCurve::Aces;
};

// The display settings of a scene as tone-map settings.
ToneMapSettings toneMapSettings(const DisplaySettings& display);

// The display transform recorded in an EXR's metadata (bendray:display_exposure: "auto" or
// stops, bendray:display_key, bendray:display_tonemap), so that a PNG made later from the
// EXR (bendray merge) is the one the render would have written.
void recordToneMap(const ToneMapSettings& tone, std::map<std::string, std::string>& metadata);
// The recorded transform; keys that are absent or unreadable give the defaults of
// DisplaySettings (automatic exposure, key 0.18, ACES).
ToneMapSettings recordedToneMap(const std::map<std::string, std::string>& metadata);

// Luminance Y = 0.2126 R + 0.7152 G + 0.0722 B (ITU-R BT.709 primaries, the film's).
double luminance(const dvec3& linear);

// The log-average luminance exp(mean log Y) over the pixels whose luminance is finite and
// positive (Reinhard, Stark, Shirley & Ferwerda 2002, "Photographic Tone Reproduction for
// Digital Images", eq. 1, with the black pixels left out rather than offset by delta: a
// black sky would otherwise decide the exposure of what it surrounds); 0 when none is.
double logAverageLuminance(const Film& film);

// The exposure in stops that maps the film's log-average luminance to `key`
// (log2(key / L_avg)); 0 for a film without light.
double autoExposureStops(const Film& film, double key);

// The tone curve alone, on one linear channel value (>= 0) after exposure: ACES filmic
// (Narkowicz 2016), Reinhard x / (1 + x) (Reinhard et al. 2002, eq. 3) or clamp to [0, 1].
double toneCurve(double x, ToneCurve curve);

// Throws InputError for an unsupported extension, RuntimeError when writing fails.
void writeFilm(const Film& film, const std::filesystem::path& file,
               const ToneMapSettings& tone = {});

// 8-bit sRGB RGB pixels (row-major, width x height x 3) to a .png or .jpg, written
// completely or not at all. Throws InputError for another extension, RuntimeError when
// writing fails.
void writeRgb8(int width, int height, const std::vector<std::uint8_t>& rgb,
               const std::filesystem::path& file);

// Reads an .exr written by writeFilm (channels by name). Missing channels are an
// InputError naming the file and the channel, except the hit.* channels (optional, for
// files written before they existed): without them the planes are 0 and
// Film::hasHitPoints is false. writeFilm leaves them out of such a film too.
Film readFilm(const std::filesystem::path& file);

// Linear radiance to display sRGB in [0, 1] (exposure, then the tone curve, then the
// sRGB transfer function). tone.autoExposure is not looked at: writeFilm resolves it.
dvec3 toneMap(const dvec3& linear, const ToneMapSettings& tone = {});

}  // namespace bendray
