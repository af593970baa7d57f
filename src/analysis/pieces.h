// A render split into pieces that run apart (a cluster's job array: docs/scale.md) and
// are merged into exactly what one process writes: row bands of a frame (`render --tile
// I/N`), frames of a camera path (`render --path --frames a:b`), rows of a sweep
// (`sweep --rows a:b`). Every piece carries the hash of what it was rendered from and the
// build's version, so that a merge refuses pieces of another scene or build.
#pragma once

#include "image/film.h"
#include "scene/scene.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace bendray {

// EXR metadata of the pieces (besides the renderer's own bendray:* keys).
inline constexpr const char* kSceneHashKey = "bendray:scene_hash";    // every render
inline constexpr const char* kTileKey = "bendray:tile";               // "I/N", tiles only
inline constexpr const char* kTileWindowKey = "bendray:tile_window";  // "x0,y0,x1,y1", half-open
inline constexpr const char* kFrameSizeKey = "bendray:frame_size";    // "WxH" of the whole frame
inline constexpr const char* kFrameKey = "bendray:frame";             // frame number of a path
inline constexpr const char* kFrameTimeKey = "bendray:frame_time";    // seconds on the path

// The hash of a render's inputs, as 16 hex digits: the scene file's bytes, the overrides
// in the order given, and the bytes of every file the scene reads (meshes, sky image),
// plus `extra` (a camera path's bytes). The version is not part of it (it has its own key).
std::string sceneHash(const Scene& scene, const std::vector<std::string>& overrides,
                      const std::string& extra = "");

// "I/N" with 0 <= I < N; InputError naming `option` otherwise.
struct TileIndex {
  int index = 0, count = 1;
};
TileIndex parseTile(const std::string& text, const std::string& option);

// The rows of tile `index` of `count` row bands of a frame `height` rows high:
// [floor(index*height/count), floor((index+1)*height/count)).
struct RowBand {
  int begin = 0, end = 0;
};
RowBand tileRows(int index, int count, int height);

// An inclusive range "a:b", "a:" (to `last`) or "a"; InputError naming `option` when
// malformed or outside [0, last].
struct IndexRange {
  int first = 0, last = 0;
  int size() const { return last - first + 1; }
};
IndexRange parseIndexRange(const std::string& text, int last, const std::string& option);

// The metadata a tile adds to the film of its band.
void markTile(Film& band, const TileIndex& tile, const RowBand& rows, int frameWidth,
              int frameHeight);

// Whether `file` is a complete piece of this render already (an EXR whose scene hash,
// version and, where given, tile or frame match): a re-run skips it. Files are written
// whole or not at all, so a file that reads is complete.
bool pieceComplete(const std::filesystem::path& file, const std::string& hash,
                   const std::string& tile = "", const std::string& frame = "");

// Joins row bands into the frame one process renders. The metadata is the single render's:
// bendray:steps and bendray:segment_queries are the tiles' sums (equal to one render's),
// bendray:seconds the tiles' sum (render seconds, not wall time), the tile keys are
// dropped, every other key must be equal in all tiles. Throws InputError naming the
// missing tiles, or the piece of another scene, build or frame size, before writing.
// `missingNote(index)` may add where a missing tile's task went (a Slurm log).
Film mergeTiles(const std::vector<std::filesystem::path>& pieces,
                const std::function<std::string(int index)>& missingNote = {});

// Frame file names: a pattern with one printf-style %d / %0Nd, or a folder (then
// FOLDER/frame-%04d.exr). Throws InputError for more than one conversion.
std::string framePattern(const std::string& output);
std::filesystem::path frameFile(const std::string& pattern, int frame);

}  // namespace bendray
