// Running a command for a test: its exit status and its output (stdout and stderr together),
// and a file's bytes. Shared by every test that runs the bendray binary or a tool.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace bendray::testing {

struct RunResult {
  int status = -1;
  std::string output;  // stdout and stderr together
};

inline RunResult shell(const std::string& command) {
  RunResult r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) r.output += buf;
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline std::string bytesOf(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// `bendray ARGS`, the binary under test (BENDRAY_BINARY, defined by the test target).
#ifdef BENDRAY_BINARY
inline RunResult runBendray(const std::string& args) {
  return shell(std::string(BENDRAY_BINARY) + " " + args);
}
#endif

}  // namespace bendray::testing
