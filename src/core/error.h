// Errors. Bad input (a scene file, a command-line value, an image that cannot be read)
// is the user's to fix: InputError carries the file, line and key so the message lets
// them (exit status 2). Anything else that fails at run time is a RuntimeError (exit
// status 1). Broken internal invariants abort through BENDRAY_CHECK.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace bendray {

class InputError : public std::runtime_error {
 public:
  // file: the input file ("" when the input is the command line), line: 1-based or 0
  // when unknown, key: the dotted key ("camera.fov") or "" when not about a key.
  InputError(std::string file, int line, std::string key, const std::string& what);

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }
  const std::string& detail() const { return detail_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
  std::string detail_;
};

class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Exit statuses of the command line (docs/conventions.md "Exit statuses").
inline constexpr int kExitSuccess = 0;
inline constexpr int kExitRuntimeFailure = 1;
inline constexpr int kExitBadInput = 2;

[[noreturn]] void checkFailed(const char* expr, const char* file, int line, const std::string& msg);

}  // namespace bendray

#define BENDRAY_CHECK(expr, msg)                                           \
  do {                                                                     \
    if (!(expr)) ::bendray::checkFailed(#expr, __FILE__, __LINE__, (msg)); \
  } while (0)
