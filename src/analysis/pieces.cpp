#include "analysis/pieces.h"

#include "analysis/text_files.h"
#include "core/error.h"
#include "image/image_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <map>
#include <set>

namespace bendray {

namespace fs = std::filesystem;

namespace {

bool parseInt(const std::string& text, int& out) {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc() && ptr == end;
}

// Hashes a referenced file's name and bytes; a file that cannot be read is hashed by its
// name alone (the scene loader has already said whether it must exist).
std::uint64_t hashFile(const fs::path& file, std::uint64_t hash) {
  hash = fnv1a64(fmt::format("\nfile {}\n", file.filename().string()), hash);
  std::error_code error;
  if (!fs::is_regular_file(file, error)) return fnv1a64("(absent)", hash);
  return fnv1a64(readWholeFile(file), hash);
}

std::vector<int> parseWindow(const std::string& text) {
  std::vector<int> v;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    int x = 0;
    if (!parseInt(text.substr(start, comma - start), x)) return {};
    v.push_back(x);
    start = comma + 1;
  }
  return v;
}

// Keys of a tile's metadata that the merged frame does not carry or carries summed.
bool isTileOnlyKey(const std::string& key) {
  return key == kTileKey || key == kTileWindowKey || key == kFrameSizeKey;
}
bool isSummedKey(const std::string& key) {
  return key == "bendray:steps" || key == "bendray:segment_queries" || key == "bendray:seconds";
}

}  // namespace

std::string sceneHash(const Scene& scene, const std::vector<std::string>& overrides,
                      const std::string& extra) {
  std::uint64_t hash = fnv1a64("bendray scene\n");
  if (!scene.file.empty()) hash = fnv1a64(readWholeFile(scene.file), hash);
  for (const std::string& o : overrides) hash = fnv1a64(fmt::format("\n--set {}", o), hash);
  std::set<fs::path> files;
  for (const ObjectSpec& o : scene.objects)
    if (!o.path.empty()) files.insert(o.path);
  for (const fs::path& f : files) hash = hashFile(f, hash);
  if (scene.background.type == BackgroundKind::Image && !scene.background.path.empty())
    hash = hashFile(scene.background.path, hash);
  if (!extra.empty()) hash = fnv1a64(fmt::format("\nextra {}\n", extra.size()) + extra, hash);
  return fmt::format("{:016x}", hash);
}

TileIndex parseTile(const std::string& text, const std::string& option) {
  const std::size_t slash = text.find('/');
  TileIndex t;
  if (slash == std::string::npos || !parseInt(text.substr(0, slash), t.index) ||
      !parseInt(text.substr(slash + 1), t.count) || t.count < 1 || t.index < 0 ||
      t.index >= t.count)
    throw InputError(
        "", 0, option,
        fmt::format("expected I/N with 0 <= I < N (tile I of N, from 0), found '{}'", text));
  return t;
}

RowBand tileRows(int index, int count, int height) {
  const auto at = [&](int k) {
    return static_cast<int>(static_cast<long long>(k) * height / count);
  };
  return {at(index), at(index + 1)};
}

IndexRange parseIndexRange(const std::string& text, int last, const std::string& option) {
  IndexRange r;
  const std::size_t colon = text.find(':');
  bool ok = false;
  if (colon == std::string::npos) {
    ok = parseInt(text, r.first);
    r.last = r.first;
  } else {
    ok = parseInt(text.substr(0, colon), r.first);
    const std::string tail = text.substr(colon + 1);
    if (tail.empty()) r.last = last;
    else ok = ok && parseInt(tail, r.last);
  }
  if (!ok || r.first < 0 || r.last < r.first)
    throw InputError(
        "", 0, option,
        fmt::format("expected a:b (from a to b, both included, from 0), a: or a; found '{}'",
                    text));
  if (r.last > last)
    throw InputError("", 0, option, fmt::format("'{}' goes past the last one, {}", text, last));
  return r;
}

void markTile(Film& band, const TileIndex& tile, const RowBand& rows, int frameWidth,
              int frameHeight) {
  band.metadata[kTileKey] = fmt::format("{}/{}", tile.index, tile.count);
  band.metadata[kTileWindowKey] = fmt::format("0,{},{},{}", rows.begin, frameWidth, rows.end);
  band.metadata[kFrameSizeKey] = fmt::format("{}x{}", frameWidth, frameHeight);
}

bool pieceComplete(const fs::path& file, const std::string& hash, const std::string& tile,
                   const std::string& frame) {
  std::error_code error;
  if (!fs::is_regular_file(file, error)) return false;
  Film film;
  try {
    film = readFilm(file);
  } catch (const std::exception&) {
    return false;  // unreadable or not a film: not complete
  }
  const auto get = [&](const char* key) {
    const auto it = film.metadata.find(key);
    return it == film.metadata.end() ? std::string() : it->second;
  };
  return get(kSceneHashKey) == hash && get("bendray:version") == BENDRAY_VERSION &&
         (tile.empty() || get(kTileKey) == tile) && (frame.empty() || get(kFrameKey) == frame);
}

Film mergeTiles(const std::vector<fs::path>& pieces,
                const std::function<std::string(int)>& missingNote) {
  if (pieces.empty()) throw InputError("", 0, "", "no pieces to merge");
  struct Piece {
    fs::path file;
    Film film;
    TileIndex tile;
    RowBand rows;
  };
  std::vector<Piece> read;
  std::vector<std::string> unreadable;
  for (const fs::path& file : pieces) {
    std::error_code error;
    if (!fs::is_regular_file(file, error)) {
      unreadable.push_back(fmt::format("{} (no such file)", file.string()));
      continue;
    }
    Piece p;
    p.file = file;
    p.film = readFilm(file);
    const auto& md = p.film.metadata;
    const auto tile = md.find(kTileKey);
    if (tile == md.end())
      throw InputError(file.string(), 0, kTileKey, "not a tile (rendered without --tile)");
    p.tile = parseTile(tile->second, kTileKey);
    read.push_back(std::move(p));
  }
  // Every tile must agree with the first on what was rendered.
  const Piece* first = read.empty() ? nullptr : &read.front();
  if (!first)
    throw InputError("", 0, "",
                     fmt::format("no tile could be read: {}", fmt::join(unreadable, "; ")));
  const auto value = [](const Film& f, const char* key) {
    const auto it = f.metadata.find(key);
    return it == f.metadata.end() ? std::string("(none)") : it->second;
  };
  int width = 0, height = 0;
  if (std::sscanf(value(first->film, kFrameSizeKey).c_str(), "%dx%d", &width, &height) != 2 ||
      width <= 0 || height <= 0)
    throw InputError(first->file.string(), 0, kFrameSizeKey, "missing or malformed frame size");
  const int count = first->tile.count;
  std::map<int, const Piece*> byIndex;
  for (Piece& p : read) {
    for (const char* key : {"bendray:version", kSceneHashKey, kFrameSizeKey})
      if (value(p.film, key) != value(first->film, key))
        throw InputError(
            p.file.string(), 0, key,
            fmt::format("comes from another {}: {} is {} here, {} in {}",
                        std::string(key) == "bendray:version" ? "build" : "scene or resolution",
                        key, value(p.film, key), value(first->film, key), first->file.string()));
    if (p.tile.count != count)
      throw InputError(p.file.string(), 0, kTileKey,
                       fmt::format("is tile {}/{}, but {} is one of {}", p.tile.index, p.tile.count,
                                   first->file.string(), count));
    for (const auto& [key, v] : first->film.metadata)
      if (!isTileOnlyKey(key) && !isSummedKey(key) && value(p.film, key.c_str()) != v)
        throw InputError(p.file.string(), 0, key,
                         fmt::format("differs from {}: '{}' against '{}'", first->file.string(),
                                     value(p.film, key.c_str()), v));
    if (byIndex.count(p.tile.index) && byIndex[p.tile.index]->file != p.file)
      throw InputError(p.file.string(), 0, kTileKey,
                       fmt::format("tile {}/{} is also {}", p.tile.index, count,
                                   byIndex[p.tile.index]->file.string()));
    p.rows = tileRows(p.tile.index, count, height);
    const std::vector<int> window = parseWindow(value(p.film, kTileWindowKey));
    if (window != std::vector<int>{0, p.rows.begin, width, p.rows.end} || p.film.width() != width ||
        p.film.height() != p.rows.end - p.rows.begin)
      throw InputError(p.file.string(), 0, kTileWindowKey,
                       fmt::format("window '{}' ({}x{} pixels) is not rows {}..{} of a {}x{} frame",
                                   value(p.film, kTileWindowKey), p.film.width(), p.film.height(),
                                   p.rows.begin, p.rows.end, width, height));
    byIndex[p.tile.index] = &p;
  }
  std::vector<std::string> missing;
  for (int k = 0; k < count; ++k)
    if (!byIndex.count(k)) {
      std::string line = fmt::format("tile {}/{}", k, count);
      if (missingNote) {
        const std::string note = missingNote(k);
        if (!note.empty()) line += " (" + note + ")";
      }
      missing.push_back(line);
    }
  if (!missing.empty()) {
    std::string text = fmt::format("{} of {} tiles missing, nothing written: {}", missing.size(),
                                   count, fmt::join(missing, "; "));
    if (!unreadable.empty()) text += fmt::format("; not found: {}", fmt::join(unreadable, ", "));
    throw InputError("", 0, "", text);
  }
  if (!unreadable.empty())
    throw InputError("", 0, "", fmt::format("not found: {}", fmt::join(unreadable, ", ")));

  Film frame(width, height);
  frame.hasHitPoints = true;
  long long steps = 0, queries = 0;
  double seconds = 0;
  for (const auto& [k, p] : byIndex) {
    frame.hasHitPoints = frame.hasHitPoints && p->film.hasHitPoints;
    for (int a = 0; a < kAovCount; ++a) {
      const std::vector<float>& src = p->film.plane(static_cast<Aov>(a));
      std::copy(src.begin(), src.end(),
                frame.plane(static_cast<Aov>(a)).begin() +
                    static_cast<std::ptrdiff_t>(p->rows.begin) * width);
    }
    steps += std::stoll(
        value(p->film, "bendray:steps") == "(none)" ? "0" : value(p->film, "bendray:steps"));
    queries += std::stoll(value(p->film, "bendray:segment_queries") == "(none)"
                              ? "0"
                              : value(p->film, "bendray:segment_queries"));
    if (value(p->film, "bendray:seconds") != "(none)")
      seconds += std::stod(value(p->film, "bendray:seconds"));
  }
  for (const auto& [key, v] : first->film.metadata)
    if (!isTileOnlyKey(key)) frame.metadata[key] = v;
  if (first->film.metadata.count("bendray:steps"))
    frame.metadata["bendray:steps"] = std::to_string(steps);
  if (first->film.metadata.count("bendray:segment_queries"))
    frame.metadata["bendray:segment_queries"] = std::to_string(queries);
  if (first->film.metadata.count("bendray:seconds"))
    frame.metadata["bendray:seconds"] = fmt::format("{:.6f}", seconds);
  return frame;
}

std::string framePattern(const std::string& output) {
  std::size_t conversions = 0, at = 0;
  for (std::size_t k = 0; k + 1 < output.size(); ++k)
    if (output[k] == '%') {
      if (output[k + 1] == '%') {
        ++k;
        continue;
      }
      std::size_t e = k + 1;
      while (e < output.size() && std::isdigit(static_cast<unsigned char>(output[e]))) ++e;
      if (e < output.size() && output[e] == 'd') {
        ++conversions;
        at = k;
      } else {
        throw InputError("", 0, "-o",
                         fmt::format("'{}': only %d or %0Nd may name the frame number", output));
      }
    }
  (void)at;
  if (conversions > 1)
    throw InputError("", 0, "-o", fmt::format("'{}' has more than one frame number", output));
  if (conversions == 1) return output;
  return (fs::path(output) / "frame-%04d.exr").string();
}

fs::path frameFile(const std::string& pattern, int frame) {
  std::string out;
  for (std::size_t k = 0; k < pattern.size(); ++k) {
    if (pattern[k] != '%') {
      out += pattern[k];
      continue;
    }
    if (k + 1 < pattern.size() && pattern[k + 1] == '%') {
      out += '%';
      ++k;
      continue;
    }
    std::size_t e = k + 1;
    int width = 0;
    while (e < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[e])))
      width = width * 10 + (pattern[e++] - '0');
    out += fmt::format("{:0{}d}", frame, width);
    k = e;  // the 'd'
  }
  return fs::path(out);
}

}  // namespace bendray
