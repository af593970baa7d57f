// Writing and reading films. .exr holds every AOV as named float channels; .png/.jpg
// hold the tone-mapped colour only. A file is written completely or not at all (written
// to a temporary name beside the target, then renamed).
#pragma once

#include "image/film.h"

#include <filesystem>

namespace bendray {

struct ToneMapSettings {
  double exposure = 0;  // stops
};

// Throws InputError for an unsupported extension, RuntimeError when writing fails.
void writeFilm(const Film& film, const std::filesystem::path& file, const ToneMapSettings& tone = {});

// Reads an .exr written by writeFilm (channels by name). Missing channels are an
// InputError naming the file and the channel, except the hit.* channels (optional, for
// files written before they existed): without them the planes are 0 and
// Film::hasHitPoints is false. writeFilm leaves them out of such a film too.
Film readFilm(const std::filesystem::path& file);

// Linear radiance to display sRGB in [0, 1] (exposure, then a filmic curve, then the
// sRGB transfer function).
dvec3 toneMap(const dvec3& linear, const ToneMapSettings& tone = {});

}  // namespace bendray
