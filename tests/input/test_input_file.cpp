#include "nf/input/input_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace {

using nf::input::checkInputFile;
using nf::input::excerpt;
using nf::input::InputError;
using nf::input::readInputFile;

std::string errorOf(const std::string& path, std::uint64_t max_bytes = 1 << 20) {
  try {
    readInputFile(path, "test file", max_bytes);
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

class Scratch : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(testing::TempDir()) / ("input-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  std::filesystem::path dir_;
};

TEST_F(Scratch, ReadsARegularFileWhole) {
  const std::string text(200000, 'x');
  EXPECT_EQ(readInputFile(write("a.txt", text), "test file", 1 << 20), text);
  EXPECT_EQ(readInputFile(write("empty.txt", ""), "test file", 1 << 20), "");
}

TEST_F(Scratch, RefusesSpecialFilesBeforeOpeningThem) {
  EXPECT_EQ(errorOf("/dev/zero"), "/dev/zero: cannot read test file: it is a character device, not a regular file");
  EXPECT_EQ(errorOf("/dev/urandom"),
            "/dev/urandom: cannot read test file: it is a character device, not a regular file");
  EXPECT_EQ(errorOf(dir_.string()), dir_.string() + ": cannot read test file: it is a directory, not a regular file");
  // Opening a FIFO for reading blocks until a writer comes: this returns only if nothing opens it.
  const std::string fifo = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(errorOf(fifo), fifo + ": cannot read test file: it is a FIFO, not a regular file");
  EXPECT_EQ(errorOf((dir_ / "missing").string()),
            (dir_ / "missing").string() + ": cannot read test file: No such file or directory");
  EXPECT_EQ(errorOf(""), "'': cannot read test file: the file name is empty");
}

TEST_F(Scratch, FollowsSymlinksToRegularFiles) {
  const std::string target = write("t.txt", "ok");
  const std::string link = (dir_ / "link").string();
  std::filesystem::create_symlink(target, link);
  EXPECT_EQ(readInputFile(link, "test file", 10), "ok");
  std::filesystem::create_symlink("/dev/zero", dir_ / "zero-link");
  EXPECT_NE(errorOf((dir_ / "zero-link").string()).find("a character device"), std::string::npos);
}

TEST_F(Scratch, RefusesFilesBeyondTheLimit) {
  const std::string p = write("b.txt", std::string(101, 'x'));
  EXPECT_EQ(errorOf(p, 100), p + ": cannot read test file: size 101 bytes exceeds the limit of 100 bytes");
  EXPECT_EQ(readInputFile(p, "test file", 101).size(), 101u);
  // Sparse: the size is what stat says, nothing is read.
  const std::string sparse = (dir_ / "sparse").string();
  std::filesystem::resize_file(write("sparse", ""), nf::input::kMaxConfigFileBytes + 1);
  EXPECT_EQ(errorOf(sparse, nf::input::kMaxConfigFileBytes),
            sparse + ": cannot read test file: size 16777217 bytes exceeds the limit of 16 MiB");
  EXPECT_EQ(checkInputFile(p, "test file", 1000), 101u);
}

TEST_F(Scratch, AStreamingReaderMayTakeAFifoButNoDevice) {
  // checkStreamInputFile (candump logs): a FIFO passes without being opened (a stat, so the test
  // does not block with no writer), a regular file is size-checked, a device is refused.
  const std::string fifo = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_TRUE(nf::input::checkStreamInputFile(fifo, "candump log", 10));
  EXPECT_FALSE(nf::input::checkStreamInputFile(write("a.log", "x\n"), "candump log", 10));
  try {
    nf::input::checkStreamInputFile(write("b.log", std::string(11, 'x')), "candump log", 10);
    ADD_FAILURE() << "a file beyond the limit accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("exceeds the limit of 10 bytes"), std::string::npos) << e.what();
  }
  try {
    nf::input::checkStreamInputFile("/dev/zero", "candump log", 10);
    ADD_FAILURE() << "/dev/zero accepted";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "/dev/zero: cannot read candump log: it is a character device, not a regular file");
  }
}

TEST_F(Scratch, AFileThatMayBeAbsentIsCheckedOnlyWhenThere) {
  // A database's WAL file: absent is no error; there, it is checked as any input file.
  EXPECT_FALSE(nf::input::checkInputFileIfPresent((dir_ / "missing").string(), "WAL file", 10));
  EXPECT_TRUE(nf::input::checkInputFileIfPresent(write("w", "x"), "WAL file", 10));
  const std::string fifo = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  try {
    nf::input::checkInputFileIfPresent(fifo, "WAL file", 10);
    ADD_FAILURE() << "a FIFO accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), fifo + ": cannot read WAL file: it is a FIFO, not a regular file");
  }
  // A path through a regular file is no absence: it names nothing that could ever be there.
  const std::string through = write("plain", "x") + "/w";
  try {
    nf::input::checkInputFileIfPresent(through, "WAL file", 10);
    ADD_FAILURE() << "a path through a file accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), through + ": cannot read WAL file: Not a directory");
  }
}

TEST(Excerpt, CutsLongTextWithoutSplittingUtf8OrKeepingNewlines) {
  EXPECT_EQ(excerpt("short"), "short");
  EXPECT_EQ(excerpt(std::string(100, 'a'), 10), "aaaaaaaaaa...");
  // "é" is two bytes (C3 A9); a cut at byte 10 would split the one starting at byte 9.
  const std::string accents = "aaaaaaaaa\xC3\xA9zzz";
  EXPECT_EQ(excerpt(accents, 10), "aaaaaaaaa...");
  EXPECT_EQ(excerpt("two\nlines\r\x01"), "two?lines??");
}

}  // namespace
