// input::OutputFile: the target is replaced only by a complete file, errors keep it and remove
// only the temporary file, special files and inputs are refused. The system calls that a full
// disk makes fail are injected through OutputSystem (a test machine cannot fill a disk on demand).
#include "nf/input/output_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <set>

namespace {

using nf::input::databaseInputs;
using nf::input::OutputError;
using nf::input::OutputFile;
using nf::input::OutputSystem;
using nf::input::refuseOutputOverInput;

// The real calls, except the one chosen to fail with `err` (a write after `write_budget` bytes).
class FailingSystem : public OutputSystem {
 public:
  enum class Call { kNone, kWrite, kFsync, kClose, kRename };
  FailingSystem(Call call, int err, std::size_t write_budget = 0) : call_(call), err_(err), budget_(write_budget) {}
  ssize_t write(int fd, const void* data, std::size_t size) override {
    if (call_ == Call::kWrite) {
      if (budget_ == 0) {
        errno = err_;
        return -1;
      }
      // A short write first, as a disk that fills up gives: the caller must continue it.
      size = std::min(size, budget_);
      budget_ -= size;
    }
    return OutputSystem::write(fd, data, size);
  }
  int fsync(int fd) override { return fail(Call::kFsync) ? -1 : OutputSystem::fsync(fd); }
  int close(int fd) override {
    // The descriptor is released either way (POSIX leaves it unspecified; Linux closes it).
    const int r = OutputSystem::close(fd);
    return fail(Call::kClose) ? -1 : r;
  }
  int rename(const char* from, const char* to) override {
    return fail(Call::kRename) ? -1 : OutputSystem::rename(from, to);
  }

 private:
  bool fail(Call c) {
    if (call_ != c) return false;
    errno = err_;
    return true;
  }
  Call call_;
  int err_;
  std::size_t budget_;
};

class OutputFileTest : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(testing::TempDir()) / ("output-" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name), std::ios::binary) << text;
    return path(name);
  }
  static std::string read(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  // Every name in the directory: an error must leave exactly what was there before.
  std::set<std::string> names() const {
    std::set<std::string> out;
    for (const auto& e : std::filesystem::directory_iterator(dir_)) out.insert(e.path().filename().string());
    return out;
  }
  static std::string errorOf(const std::function<void()>& f) {
    try {
      f();
    } catch (const OutputError& e) {
      return e.what();
    }
    return "no error";
  }
  std::filesystem::path dir_;
};

TEST_F(OutputFileTest, TheTargetChangesOnlyAtCommit) {
  const std::string target = write("rec.csv", "the old recording\n");
  {
    OutputFile out(target, "--out");
    out.stream() << "the new one\n";
    out.stream().flush();
    EXPECT_EQ(read(target), "the old recording\n");  // written to a temporary file beside it
    EXPECT_EQ(names().size(), 2u);
    out.commit();
  }
  EXPECT_EQ(read(target), "the new one\n");
  EXPECT_EQ(names(), std::set<std::string>{"rec.csv"});
}

TEST_F(OutputFileTest, AnUncommittedOutputRemovesOnlyItsTemporaryFile) {
  const std::string target = write("rec.csv", "the old recording\n");
  {
    OutputFile out(target, "--out");
    out.stream() << std::string(200000, 'x');  // past the buffer: the temporary file has data
  }
  EXPECT_EQ(read(target), "the old recording\n");
  EXPECT_EQ(names(), std::set<std::string>{"rec.csv"});
}

TEST_F(OutputFileTest, ANewFileAppearsOnlyAtCommit) {
  const std::string target = path("new.csv");
  {
    OutputFile out(target, "--out");
    out.stream() << "x\n";
  }
  EXPECT_FALSE(std::filesystem::exists(target));
  EXPECT_TRUE(names().empty());
}

TEST_F(OutputFileTest, AFullDiskIsAnErrorThatKeepsTheTarget) {
  // Each call a full disk (ENOSPC), a failing device (EIO) or a quota (EDQUOT on close, as NFS
  // reports it) can fail; each time the old file stays and the message names the call and errno.
  struct Case {
    FailingSystem::Call call;
    int err;
    const char* words;
  };
  const Case cases[] = {{FailingSystem::Call::kWrite, ENOSPC, "write failed: No space left on device"},
                        {FailingSystem::Call::kFsync, EIO, "fsync failed: Input/output error"},
                        {FailingSystem::Call::kClose, EDQUOT, "close failed: Disk quota exceeded"},
                        {FailingSystem::Call::kRename, EXDEV, "rename failed: Invalid cross-device link"}};
  for (const Case& c : cases) {
    const std::string target = write("report.csv", "kept\n");
    FailingSystem sys(c.call, c.err, 1000);
    const std::string error = errorOf([&] {
      OutputFile out(target, "--out", {}, sys);
      out.stream() << std::string(100000, 'r');
      out.commit();
    });
    EXPECT_EQ(error, "--out " + target + ": " + c.words + " (" + target + " is left as it was)");
    EXPECT_EQ(read(target), "kept\n") << c.words;
    EXPECT_EQ(names(), std::set<std::string>{"report.csv"}) << c.words;
  }
}

TEST_F(OutputFileTest, AShortWriteIsContinued) {
  const std::string target = path("short.csv");
  FailingSystem sys(FailingSystem::Call::kWrite, ENOSPC, 1u << 20);  // 1 MiB, then ENOSPC
  OutputFile out(target, "--out", {}, sys);
  const std::string text(300000, 'a');
  out.stream() << text;
  out.commit();
  EXPECT_EQ(read(target), text);
}

TEST_F(OutputFileTest, AFailedWriteIsNamedBeforeCommit) {
  // A caller whose writer says only "write failed" asks for the errno first.
  FailingSystem sys(FailingSystem::Call::kWrite, ENOSPC);
  OutputFile out(path("x.csv"), "FILE", {}, sys);
  out.stream() << std::string(100000, 'r');
  EXPECT_TRUE(out.stream().bad());
  EXPECT_NE(errorOf([&] { out.throwIfFailed(); }).find("FILE " + path("x.csv") + ": write failed: No space"),
            std::string::npos);
  EXPECT_TRUE(names().empty());
}

TEST_F(OutputFileTest, StdoutErrorsAreErrorsToo) {
  FailingSystem sys(FailingSystem::Call::kWrite, ENOSPC);
  const std::string error = errorOf([&] {
    OutputFile out("-", "--out", {}, sys);
    EXPECT_TRUE(out.toStdout());
    out.stream() << "a small report\n";
    out.commit();
  });
  EXPECT_EQ(error, "stdout: write failed: No space left on device");
}

TEST_F(OutputFileTest, SpecialFilesAreRefusedAndLeftAlone) {
  ::mkfifo(path("fifo").c_str(), 0600);
  std::filesystem::create_directory(path("dir"));
  struct Case {
    std::string path;
    const char* kind;
  };
  const Case cases[] = {{"/dev/null", "is a character device, not a regular file"},
                        {path("fifo"), "is a FIFO, not a regular file"},
                        {path("dir"), "is a directory, not a regular file"}};
  for (const Case& c : cases) {
    EXPECT_EQ(errorOf([&] { OutputFile out(c.path, "--out"); }),
              "--out " + c.path + ": " + c.kind + " (refused; '-' writes to stdout)");
  }
  struct stat st {};
  ASSERT_EQ(::lstat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  ASSERT_EQ(::lstat(path("fifo").c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  EXPECT_EQ(names(), (std::set<std::string>{"dir", "fifo"}));
}

TEST_F(OutputFileTest, ASymlinkStaysALinkAndItsTargetIsReplacedWhole) {
  const std::string target = write("data.csv", "old\n");
  std::filesystem::create_symlink(target, path("link.csv"));
  {  // an error: neither the link nor the file it names changes
    OutputFile out(path("link.csv"), "--out");
    out.stream() << "half";
  }
  EXPECT_EQ(read(target), "old\n");
  {
    OutputFile out(path("link.csv"), "--out");
    out.stream() << "new\n";
    out.commit();
  }
  EXPECT_TRUE(std::filesystem::is_symlink(path("link.csv")));
  EXPECT_EQ(read(target), "new\n");
  EXPECT_EQ(names(), (std::set<std::string>{"data.csv", "link.csv"}));
}

TEST_F(OutputFileTest, ADanglingSymlinkIsRefused) {
  std::filesystem::create_symlink(path("nowhere.csv"), path("link.csv"));
  EXPECT_EQ(errorOf([&] { OutputFile out(path("link.csv"), "--out"); }),
            "--out " + path("link.csv") + ": is a symlink to a missing file (refused: give the file itself)");
  EXPECT_FALSE(std::filesystem::exists(path("nowhere.csv")));
}

TEST_F(OutputFileTest, PermissionsOfTheReplacedFileAreKept) {
  const std::string target = write("plan.json", "{}\n");
  ::chmod(target.c_str(), 0640);
  OutputFile out(target, "--write-plan");
  out.stream() << "{\"a\": 1}\n";
  out.commit();
  struct stat st {};
  ASSERT_EQ(::stat(target.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
}

TEST_F(OutputFileTest, AnOutputOverAnInputIsRefusedHoweverItIsSpelt) {
  const std::string db = write("b.db", "SQLite format 3");
  std::filesystem::create_hard_link(db, path("hard.db"));
  std::filesystem::create_symlink(db, path("soft.db"));
  std::filesystem::create_directory(path("sub"));
  const auto inputs = databaseInputs(db, "--db");
  const std::string spellings[] = {db,          path("hard.db"), path("soft.db"), path("sub/../b.db"),
                                   db + "-wal", db + "-shm",     db + "-journal"};
  for (const std::string& out : spellings) {
    EXPECT_NE(errorOf([&] {
                refuseOutputOverInput(out, "--out", inputs);
              }).find("--out " + out + ": is the same file as --db "),
              std::string::npos)
        << out;
    EXPECT_NE(errorOf([&] { OutputFile o(out, "--out", inputs); }), "no error") << out;
  }
  EXPECT_EQ(read(db), "SQLite format 3");
  EXPECT_EQ(errorOf([&] { refuseOutputOverInput(path("report.csv"), "--out", inputs); }), "no error");
  EXPECT_EQ(errorOf([&] { refuseOutputOverInput("-", "--out", inputs); }), "no error");
}

}  // namespace
