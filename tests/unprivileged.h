// Runs a piece of a test as an unprivileged user, so that permission checks hold even
// when the suite runs as root (as CI does): root writes into read-only directories.
#pragma once

#include <grp.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace bendray::test {

// The uid and gid a root test drops to (Debian's "nobody" and "nogroup").
inline constexpr uid_t kUnprivilegedUid = 65534;
inline constexpr gid_t kUnprivilegedGid = 65534;

// The exit status of a child that could not drop its privileges.
inline constexpr int kCannotDropPrivileges = 99;

// Forks; the child, as an unprivileged user that owns `dir` (root gives it to that user
// first), runs `body` and exits with its result. Returns the child's exit status, -1 if
// it did not exit normally. Call it before anything in the test starts threads.
template <class F>
int runUnprivileged(const std::filesystem::path& dir, F&& body) {
  const bool root = ::geteuid() == 0;
  if (root && ::chown(dir.c_str(), kUnprivilegedUid, kUnprivilegedGid) != 0)
    return kCannotDropPrivileges;
  const pid_t pid = ::fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    if (root && (::setgroups(0, nullptr) != 0 || ::setgid(kUnprivilegedGid) != 0 ||
                 ::setuid(kUnprivilegedUid) != 0 || ::setuid(0) == 0))
      ::_exit(kCannotDropPrivileges);
    int status = 1;
    try {
      status = body();
    } catch (...) {
      status = 98;
    }
    ::_exit(status);
  }
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace bendray::test
