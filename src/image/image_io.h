// Writing and reading films. .exr holds every AOV as named float channels; .png/.jpg
// hold the tone-mapped colour only. A file is written completely or not at all
// (core/atomic_file.h). EXR and PNG are handled with OpenEXR and libpng; JPEG by the
// image module (image_module.h), loaded on first use.
#pragma once

#include "image/film.h"

#include <cstdint>
#include <filesystem>
#include <vector>

namespace bendray {

struct ToneMapSettings {
  double exposure = 0;  // stops
};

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

// Linear radiance to display sRGB in [0, 1] (exposure, then a filmic curve, then the
// sRGB transfer function).
dvec3 toneMap(const dvec3& linear, const ToneMapSettings& tone = {});

}  // namespace bendray
