// Key files (hil/link/udp_key.hpp): written 32 bytes, mode 0600, never over an existing file;
// read back only when owner-only and exactly 32 bytes, else a KeyFileError saying why.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "hil/link/udp_key.hpp"

namespace hil::link {
namespace {

namespace fs = std::filesystem;

class KeyFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("hil_key_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const char* name) const { return (dir_ / name).string(); }
  static void writeBytes(const std::string& p, std::size_t n, mode_t mode) {
    std::ofstream(p, std::ios::binary) << std::string(n, 'k');
    ASSERT_EQ(::chmod(p.c_str(), mode), 0);
  }
  // The KeyFileError message of reading `p`, "" if it reads.
  static std::string readError(const std::string& p) {
    try {
      (void)readKeyFile(p);
    } catch (const KeyFileError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(KeyFile, WritesThirtyTwoBytesOwnerOnly) {
  const std::string p = path("link.key");
  writeKeyFile(p);
  struct stat st {};
  ASSERT_EQ(::stat(p.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0600U);
  EXPECT_EQ(st.st_size, 32);
  std::ifstream in(p, std::ios::binary);
  const std::vector<char> bytes{std::istreambuf_iterator<char>(in), {}};
  const Key key = readKeyFile(p);
  ASSERT_EQ(bytes.size(), 32U);
  for (std::size_t i = 0; i < 32; ++i) {
    EXPECT_EQ(key.bytes()[i], static_cast<std::uint8_t>(bytes[i])) << i;
  }
  // Two keys written are different (32 random bytes each).
  writeKeyFile(path("second.key"));
  EXPECT_NE(readKeyFile(path("second.key")).bytes(), key.bytes());
}

TEST_F(KeyFile, UmaskDoesNotChangeTheMode) {
  const mode_t old = ::umask(0277);  // would take the owner's write bit
  writeKeyFile(path("umask.key"));
  ::umask(old);
  struct stat st {};
  ASSERT_EQ(::stat(path("umask.key").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0600U);
}

TEST_F(KeyFile, RefusesToOverwrite) {
  const std::string p = path("exists.key");
  writeBytes(p, 5, 0600);
  try {
    writeKeyFile(p);
    FAIL() << "overwrote an existing file";
  } catch (const KeyFileError& e) {
    EXPECT_NE(std::string(e.what()).find("exists"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
  EXPECT_EQ(fs::file_size(p), 5U);  // untouched
}

TEST_F(KeyFile, RefusesGroupOrOtherBits) {
  for (const mode_t mode : {0644, 0640, 0604, 0660, 0601}) {
    const std::string p = path("mode.key");
    fs::remove(p);
    writeBytes(p, 32, mode);
    const std::string err = readError(p);
    char octal[8];
    std::snprintf(octal, sizeof octal, "%04o", static_cast<unsigned>(mode));
    EXPECT_NE(err.find(std::string("mode ") + octal), std::string::npos) << err;
    EXPECT_NE(err.find("0600"), std::string::npos) << err;
  }
  // Owner-only read (0400) grants nothing to others: accepted.
  const std::string p = path("readonly.key");
  writeBytes(p, 32, 0400);
  EXPECT_EQ(readError(p), "");
}

TEST_F(KeyFile, RefusesAnyOtherSize) {
  for (const std::size_t n : {0, 16, 31, 33, 64}) {
    const std::string p = path("size.key");
    fs::remove(p);
    writeBytes(p, n, 0600);
    const std::string err = readError(p);
    EXPECT_NE(err.find(std::to_string(n) + " bytes"), std::string::npos) << err;
    EXPECT_NE(err.find("exactly 32"), std::string::npos) << err;
  }
}

TEST_F(KeyFile, RefusesMissingFilesAndDirectories) {
  EXPECT_NE(readError(path("missing.key")).find("cannot open"), std::string::npos);
  fs::create_directories(path("dir.key"));
  ::chmod(path("dir.key").c_str(), 0700);
  EXPECT_NE(readError(path("dir.key")).find("not a regular file"), std::string::npos);
}

}  // namespace
}  // namespace hil::link
