#include "core/atomic_file.h"

#include "core/error.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>
#include <system_error>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace bendray {

namespace {

std::filesystem::path directoryOf(const std::filesystem::path& file) {
  const std::filesystem::path dir = file.parent_path();
  return dir.empty() ? std::filesystem::path(".") : dir;
}

std::string reason(int error) { return std::strerror(error); }

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
  const std::string ext = target_.extension().string();
  const std::string name = fmt::format(".{}.tmp.XXXXXX{}", target_.stem().string(), ext);
  const std::string pattern =
      (target_.parent_path().empty() ? std::filesystem::path(name) : target_.parent_path() / name)
          .string();
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  fd_ = ::mkostemps(buffer.data(), static_cast<int>(ext.size()), O_CLOEXEC);
  if (fd_ < 0) {
    const int error = errno;
    throw RuntimeError(fmt::format("cannot create a temporary file in '{}' to write '{}': {}",
                                   directoryOf(target_).string(), target_.string(), reason(error)));
  }
  temporary_ = buffer.data();
}

AtomicFile::~AtomicFile() {
  if (!committed_) discard();
}

void AtomicFile::discard() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  if (!temporary_.empty()) {
    ::unlink(temporary_.c_str());
    temporary_.clear();
  }
}

void AtomicFile::write(std::string_view bytes) {
  BENDRAY_CHECK(fd_ >= 0, "AtomicFile::write after commit");
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = n < 0 ? errno : EIO;
      throw RuntimeError(fmt::format("cannot write '{}' ({} of {} bytes written): {}",
                                     target_.string(), written, bytes.size(), reason(error)));
    }
    written += static_cast<std::size_t>(n);
  }
}

void AtomicFile::commit() {
  BENDRAY_CHECK(fd_ >= 0 && !committed_, "AtomicFile::commit twice");
  auto fail = [&](const char* what, int error) {
    const std::string temporary = temporary_.string();
    discard();
    throw RuntimeError(fmt::format("cannot write '{}': {} '{}': {}", target_.string(), what,
                                   temporary, reason(error)));
  };
  // mkstemps creates 0600; an output gets the permissions of an ordinary new file.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  if (::fchmod(fd_, 0666 & ~mask) != 0) fail("chmod of", errno);
  if (::fsync(fd_) != 0) fail("fsync of", errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) fail("close of", errno);
  if (::rename(temporary_.c_str(), target_.c_str()) != 0) fail("rename to the target of", errno);
  committed_ = true;
  temporary_.clear();
  // The rename is durable once the directory's entry is on disk.
  const std::filesystem::path dir = directoryOf(target_);
  const int dirFd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  // A directory one may write but not read cannot be opened for the flush; the rename
  // stands, as it does on file systems that cannot flush a directory.
  if (dirFd < 0) return;
  const int synced = ::fsync(dirFd);
  const int error = errno;
  ::close(dirFd);
  if (synced != 0)
    throw RuntimeError(fmt::format("wrote '{}' but cannot flush its directory '{}': {}",
                                   target_.string(), dir.string(), reason(error)));
}

void writeFileAtomic(const std::filesystem::path& file, std::string_view bytes) {
  AtomicFile out(file);
  out.write(bytes);
  out.commit();
}

}  // namespace bendray
