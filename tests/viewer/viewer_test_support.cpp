#include "viewer_test_support.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace viewer_test {

Background::Background(const std::string& command, const std::filesystem::path& log) : log_(log) {
  pid_ = fork();
  if (pid_ == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
      close(fd);
    }
    setpgid(0, 0);
    execl("/bin/sh", "sh", "-c", ("exec " + command).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
}

Background::~Background() {
  if (pid_ > 0 && !done_) {
    kill(pid_, SIGKILL);
    waitpid(pid_, &status_, 0);
  }
}

void Background::terminate() {
  if (pid_ > 0 && running()) {
    kill(pid_, SIGTERM);
    if (wait(std::chrono::seconds(5)) == -1) return;  // killed
  }
}

bool Background::running() {
  if (done_) return false;
  const pid_t r = waitpid(pid_, &status_, WNOHANG);
  if (r == pid_) done_ = true;
  return !done_;
}

int Background::wait(std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (running() && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (running()) {
    kill(pid_, SIGKILL);
    waitpid(pid_, &status_, 0);
    done_ = true;
    return -1;
  }
  return WIFEXITED(status_) ? WEXITSTATUS(status_) : -2;
}

std::string Background::log() const {
  std::ifstream in(log_);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

Xvfb::Xvfb(const std::filesystem::path& dir) {
  // Xvfb picks a free display itself and writes its number to the log (-displayfd 1).
  // -noreset: an X server resets when its last client leaves, and a client connecting in
  // that moment is dropped; the xdpyinfo below is that last client, and the viewer the
  // next one.
  const auto log = dir / "xvfb.log";
  server_ = std::make_unique<Background>(
      "Xvfb -displayfd 1 -screen 0 640x480x24 -nolisten tcp -noreset", log);
  for (int i = 0; i < 200; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    // The number is a line of digits alone (stderr, in the same log, has its own lines).
    std::istringstream lines(server_->log());
    for (std::string line; display_.empty() && std::getline(lines, line);)
      if (!line.empty() && line.find_first_not_of("0123456789") == std::string::npos)
        display_ = ":" + line;
    if (!display_.empty() && shell("xdpyinfo -display " + display_ + " >/dev/null").status == 0) {
      ok_ = true;
      return;
    }
    if (!server_->running()) break;
  }
  error_ = "Xvfb did not start (display '" + display_ + "'):\n" + server_->log();
}

Xvfb::~Xvfb() {
  if (server_) server_->terminate();
}

namespace {

std::uint32_t be32(const std::string& d, std::size_t at) {
  return (static_cast<std::uint32_t>(static_cast<unsigned char>(d[at])) << 24) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(d[at + 1])) << 16) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(d[at + 2])) << 8) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(d[at + 3]));
}

}  // namespace

Screenshot screenshot(const std::string& display, const std::string& id) {
  // xwd's dump is binary: through a file, not a pipe read as text.
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("bendray_xwd_" + std::to_string(getpid()));
  const RunResult r =
      shell("xwd -silent -display " + display + " -id " + id + " -out " + file.string());
  const std::string d = bendray::testing::bytesOf(file);
  std::filesystem::remove(file);
  if (r.status != 0 || d.size() < 100) throw std::runtime_error("xwd failed: " + r.output);
  // The XWD header (X11 XWDFile.h): 25 big-endian CARD32s, then the window name, then
  // ncolors 12-byte colour entries, then the pixels.
  const std::uint32_t headerSize = be32(d, 0), width = be32(d, 16), height = be32(d, 20),
                      byteOrder = be32(d, 28), bitsPerPixel = be32(d, 44),
                      bytesPerLine = be32(d, 48), ncolors = be32(d, 76);
  if (bitsPerPixel != 32) throw std::runtime_error("xwd: expected 32 bits per pixel");
  const std::size_t start = headerSize + 12ull * ncolors;
  if (d.size() < start + static_cast<std::size_t>(bytesPerLine) * height)
    throw std::runtime_error("xwd: short dump");
  Screenshot s;
  s.width = static_cast<int>(width);
  s.height = static_cast<int>(height);
  s.rgb.resize(static_cast<std::size_t>(width) * height * 3);
  for (std::uint32_t y = 0; y < height; ++y)
    for (std::uint32_t x = 0; x < width; ++x) {
      const auto* p =
          reinterpret_cast<const unsigned char*>(d.data() + start + y * bytesPerLine + 4 * x);
      // 24-bit TrueColor in 32 bits: blue, green, red, pad (LSBFirst) or the reverse.
      const unsigned char r8 = byteOrder == 0 ? p[2] : p[1], g8 = byteOrder == 0 ? p[1] : p[2],
                          b8 = byteOrder == 0 ? p[0] : p[3];
      std::uint8_t* o = &s.rgb[(static_cast<std::size_t>(y) * width + x) * 3];
      o[0] = r8, o[1] = g8, o[2] = b8;
    }
  return s;
}

double Screenshot::meanAbsDifference(const Screenshot& o) const {
  if (o.rgb.size() != rgb.size() || rgb.empty()) return 1e9;
  double sum = 0;
  for (std::size_t k = 0; k < rgb.size(); ++k) sum += std::abs(int(rgb[k]) - int(o.rgb[k]));
  return sum / static_cast<double>(rgb.size());
}

double Screenshot::fractionDifferent(const Screenshot& o, int tolerance) const {
  if (o.rgb.size() != rgb.size() || rgb.empty()) return 1;
  std::size_t n = 0;
  for (std::size_t k = 0; k < rgb.size(); k += 3) {
    int most = 0;
    for (int c = 0; c < 3; ++c)
      most = std::max(most, std::abs(int(rgb[k + c]) - int(o.rgb[k + c])));
    if (most > tolerance) ++n;
  }
  return static_cast<double>(n) / static_cast<double>(rgb.size() / 3);
}

bool Screenshot::blank() const {
  for (std::size_t k = 3; k < rgb.size(); ++k)
    if (rgb[k] != rgb[k % 3]) return false;
  return true;
}

}  // namespace viewer_test
