// Outputs written completely or not at all: the bytes and permissions of a committed
// file, and after every failure (a short write, a failed rename, a read-only or missing
// directory) no temporary, no leaked descriptor and an existing file left as it was.
#include "core/atomic_file.h"

#include "core/error.h"
#include "unprivileged.h"

#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/stat.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace bendray {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device seed;
    dir_ = fs::temp_directory_path() /
           ("bendray-atomic-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(seed()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ignored);
    fs::remove_all(dir_, ignored);
  }
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_))
      names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  static std::string bytes(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  static int openDescriptors() {
    int n = 0;
    for (const auto& e : fs::directory_iterator("/proc/self/fd")) n += !e.path().empty();
    return n;
  }
  fs::path dir_;
};

TEST_F(AtomicFileTest, CommittedFileHasTheBytesAndOrdinaryPermissions) {
  const std::string text = "name,value\na,1\n";
  writeFileAtomic(dir_ / "table.csv", text);
  EXPECT_EQ(bytes(dir_ / "table.csv"), text);
  EXPECT_EQ(entries(), std::vector<std::string>{"table.csv"});
  const mode_t mask = ::umask(0);
  ::umask(mask);
  struct stat st {};
  ASSERT_EQ(::stat((dir_ / "table.csv").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0666 & ~mask);
  // Written again, the file is replaced whole.
  writeFileAtomic(dir_ / "table.csv", "x");
  EXPECT_EQ(bytes(dir_ / "table.csv"), "x");
  EXPECT_EQ(entries(), std::vector<std::string>{"table.csv"});
}

TEST_F(AtomicFileTest, TheTemporaryIsBesideTheTargetAndKeepsItsExtension) {
  AtomicFile out(dir_ / "frame.exr");
  EXPECT_EQ(out.temporaryPath().parent_path(), dir_);
  EXPECT_EQ(out.temporaryPath().extension(), ".exr");
  EXPECT_EQ(out.temporaryPath().filename().string().rfind(".frame.tmp.", 0), 0u)
      << out.temporaryPath();
  EXPECT_TRUE(fs::exists(out.temporaryPath()));
}

TEST_F(AtomicFileTest, AnUncommittedFileLeavesNothing) {
  writeFileAtomic(dir_ / "summary.json", "{}\n");
  const int before = openDescriptors();
  {
    AtomicFile out(dir_ / "summary.json");
    out.write("{\"partial\": ");
  }
  EXPECT_EQ(bytes(dir_ / "summary.json"), "{}\n");
  EXPECT_EQ(entries(), std::vector<std::string>{"summary.json"});
  EXPECT_EQ(openDescriptors(), before);
}

// A file size limit makes write() fail part way (EFBIG): the error names the file and how
// much was written, the descriptor is closed, the temporary removed, the old file kept.
TEST_F(AtomicFileTest, AShortWriteThrowsClosesTheDescriptorAndKeepsTheOldFile) {
  writeFileAtomic(dir_ / "report.html", "old");
  rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  const auto previous = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = saved;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const int before = openDescriptors();
  std::string message;
  try {
    writeFileAtomic(dir_ / "report.html", std::string(10000, 'x'));
  } catch (const RuntimeError& e) {
    message = e.what();
  }
  const int after = openDescriptors();
  ::setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, previous);
  EXPECT_NE(message.find("report.html"), std::string::npos) << message;
  EXPECT_NE(message.find("4096 of 10000 bytes written"), std::string::npos) << message;
  EXPECT_EQ(after, before) << "the temporary's descriptor leaked";
  EXPECT_EQ(entries(), std::vector<std::string>{"report.html"});
  EXPECT_EQ(bytes(dir_ / "report.html"), "old");
}

// A directory where the target should be: the rename fails after everything was written.
TEST_F(AtomicFileTest, AFailedRenameLeavesNoTemporary) {
  fs::create_directories(dir_ / "results.csv" / "inside");
  const int before = openDescriptors();
  EXPECT_THROW(writeFileAtomic(dir_ / "results.csv", "a,b\n"), RuntimeError);
  EXPECT_EQ(openDescriptors(), before);
  EXPECT_EQ(entries(), std::vector<std::string>{"results.csv"});
  EXPECT_TRUE(fs::is_directory(dir_ / "results.csv"));
}

TEST_F(AtomicFileTest, AMissingDirectoryIsNamed) {
  try {
    writeFileAtomic(dir_ / "absent" / "out.json", "{}");
    ADD_FAILURE() << "no error";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find((dir_ / "absent").string()), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(entries().empty());
}

// As an unprivileged user (root writes anywhere): a read-only directory refuses the write.
TEST_F(AtomicFileTest, AReadOnlyDirectoryRefusesTheWrite) {
  const int status = test::runUnprivileged(dir_, [&] {
    try {
      writeFileAtomic(dir_ / "profile.json", "{}");
    } catch (...) {
      return 10;
    }
    fs::permissions(dir_, fs::perms::owner_read | fs::perms::owner_exec);
    try {
      writeFileAtomic(dir_ / "profile.json", "{\"new\": 1}");
      return 11;
    } catch (const RuntimeError&) {
    }
    if (entries() != std::vector<std::string>{"profile.json"}) return 12;
    return bytes(dir_ / "profile.json") == "{}" ? 0 : 13;
  });
  EXPECT_NE(status, test::kCannotDropPrivileges)
      << "could not run the test as an unprivileged user";
  EXPECT_EQ(status, 0)
      << "10: the writable directory refused, 11: the read-only one took the file, "
         "12: something was left, 13: the old file changed";
}

}  // namespace
}  // namespace bendray
