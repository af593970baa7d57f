#include "analysis/text_files.h"

#include "core/error.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>
#include <sys/stat.h>
#include <unistd.h>

namespace bendray {

void writeTextAtomic(const std::filesystem::path& file, std::string_view text) {
  const std::filesystem::path dir = file.parent_path();
  const std::string ext = file.extension().string();
  std::string pattern =
      ((dir.empty() ? std::filesystem::path(".") : dir) / fmt::format(".{}.tmp.XXXXXX{}", file.stem().string(), ext)).string();
  std::vector<char> name(pattern.begin(), pattern.end());
  name.push_back('\0');
  const int fd = mkstemps(name.data(), static_cast<int>(ext.size()));
  if (fd < 0) throw RuntimeError(fmt::format("cannot write '{}': {}", file.string(), std::strerror(errno)));
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n <= 0) break;
    written += static_cast<std::size_t>(n);
  }
  const bool ok = written == text.size() && ::close(fd) == 0;
  std::error_code error;
  if (!ok) {
    std::filesystem::remove(name.data(), error);
    throw RuntimeError(fmt::format("cannot write '{}'", file.string()));
  }
  makeReadable(name.data());
  std::filesystem::rename(name.data(), file, error);
  if (error) {
    std::filesystem::remove(name.data(), error);
    throw RuntimeError(fmt::format("cannot move a temporary file to '{}'", file.string()));
  }
}

void makeReadable(const std::filesystem::path& file) {
  // mkstemps creates 0600; an output gets the 0666 & ~umask of an ordinary file.
  const mode_t mask = umask(0);
  umask(mask);
  ::chmod(file.c_str(), 0666 & ~mask);
}

std::string readWholeFile(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), 0, "", "cannot read the file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string base64Encode(std::string_view bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t k = 0;
  for (; k + 2 < bytes.size(); k += 3) {
    const std::uint32_t v = (static_cast<std::uint8_t>(bytes[k]) << 16) |
                            (static_cast<std::uint8_t>(bytes[k + 1]) << 8) | static_cast<std::uint8_t>(bytes[k + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  const std::size_t rest = bytes.size() - k;
  if (rest > 0) {
    std::uint32_t v = static_cast<std::uint8_t>(bytes[k]) << 16;
    if (rest == 2) v |= static_cast<std::uint8_t>(bytes[k + 1]) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t seed) {
  std::uint64_t h = seed;
  for (char c : bytes) {
    h ^= static_cast<std::uint8_t>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

}  // namespace bendray
