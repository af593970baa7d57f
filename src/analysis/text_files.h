// Text outputs of the analysis commands (JSON, CSV, HTML), written completely or not at
// all, and the base64 that embeds images in the report.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace bendray {

// Writes `text` to a temporary file beside `file`, then renames it over `file`.
// Throws RuntimeError when that fails.
void writeTextAtomic(const std::filesystem::path& file, std::string_view text);

// Gives a temporary file the permissions of an ordinary new file (0666 & ~umask).
void makeReadable(const std::filesystem::path& file);

// The whole file as bytes; throws InputError naming it when it cannot be read.
std::string readWholeFile(const std::filesystem::path& file);

// RFC 4648 base64 (standard alphabet, '=' padding).
std::string base64Encode(std::string_view bytes);

// FNV-1a, 64 bit (Fowler, Noll & Vo): a stable content hash for cache names.
std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t seed = 0xcbf29ce484222325ull);

}  // namespace bendray
