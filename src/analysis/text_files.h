// Reading whole input files, the base64 that embeds images in the report, and a content
// hash. Outputs are written through writeFileAtomic (core/atomic_file.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace bendray {

// The whole file as bytes; throws InputError naming it when it cannot be read.
std::string readWholeFile(const std::filesystem::path& file);

// RFC 4648 base64 (standard alphabet, '=' padding).
std::string base64Encode(std::string_view bytes);

// FNV-1a, 64 bit (Fowler, Noll & Vo): a stable content hash for cache names.
std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t seed = 0xcbf29ce484222325ull);

}  // namespace bendray
