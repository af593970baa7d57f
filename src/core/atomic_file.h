// Every output file (EXR, PNG, JSON, CSV, HTML) is written completely or not at all, and
// survives a crash once written: the bytes go to a temporary file beside the target
// (".NAME.tmp.XXXXXX.EXT", created exclusively, so no two writers share one), which is
// flushed to disk (fsync), closed, renamed over the target, and then the directory is
// flushed so that the rename itself is on disk. A failure at any point removes the
// temporary and leaves an existing target as it was.
#pragma once

#include <filesystem>
#include <string_view>

namespace bendray {

class AtomicFile {
 public:
  // Creates the temporary (mode 0600 until commit). Throws RuntimeError naming the
  // directory when it cannot be created (a read-only or missing directory).
  explicit AtomicFile(std::filesystem::path target);
  // Closes and removes the temporary unless commit() succeeded.
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // The temporary's name, for writers that open it themselves (OpenImageIO picks the
  // format from the extension, which stays last). The descriptor stays open meanwhile,
  // so commit() flushes whatever they wrote to the same file.
  const std::filesystem::path& temporaryPath() const { return temporary_; }
  const std::filesystem::path& target() const { return target_; }

  // Appends all of `bytes` (retrying interrupted and partial writes). Throws RuntimeError
  // with the system's reason (a full disk, a file size limit).
  void write(std::string_view bytes);

  // fsync, close, the permissions of an ordinary new file (0666 & ~umask), rename over
  // the target, fsync the directory. Throws RuntimeError when any step fails; the
  // temporary is gone either way.
  void commit();

 private:
  void discard() noexcept;

  std::filesystem::path target_;
  std::filesystem::path temporary_;
  int fd_ = -1;
  bool committed_ = false;
};

// `bytes` to `file` through an AtomicFile.
void writeFileAtomic(const std::filesystem::path& file, std::string_view bytes);

}  // namespace bendray
