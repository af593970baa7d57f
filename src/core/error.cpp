#include "core/error.h"

#include <fmt/format.h>

namespace bendray {

namespace {
std::string formatInputError(const std::string& file, int line, const std::string& key,
                             const std::string& what) {
  std::string where;
  if (!file.empty()) where = line > 0 ? fmt::format("{}:{}: ", file, line) : file + ": ";
  if (!key.empty()) where += fmt::format("key '{}': ", key);
  return where + what;
}
}  // namespace

InputError::InputError(std::string file, int line, std::string key, const std::string& what)
    : std::runtime_error(formatInputError(file, line, key, what)), file_(std::move(file)),
      line_(line), key_(std::move(key)), detail_(what) {}

void checkFailed(const char* expr, const char* file, int line, const std::string& msg) {
  std::fprintf(stderr, "bendray: internal check failed: %s (%s:%d): %s\n", expr, file, line,
               msg.c_str());
  std::abort();
}

}  // namespace bendray
