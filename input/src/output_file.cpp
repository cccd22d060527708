#include "nf/input/output_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <streambuf>

namespace nf::input {
namespace {

const char* kindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  return "a special file";
}

std::string parentOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string baseOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string realPath(const std::string& path) {
  char resolved[PATH_MAX];
  return ::realpath(path.c_str(), resolved) ? std::string(resolved) : std::string();
}

// The directory entry a path names, resolved as far as it exists: two spellings of one entry
// (./b.db, dir/../b.db, a symlinked directory) compare equal even before the file exists.
std::string entryName(const std::string& path) {
  if (std::string full = realPath(path); !full.empty()) return full;
  const std::string dir = realPath(parentOf(path));
  return dir.empty() ? path : (dir == "/" ? "" : dir) + "/" + baseOf(path);
}

mode_t newFileMode() {
  // umask can only be read by setting it; the commands are single-threaded when they open outputs.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  return 0666 & ~mask;
}

}  // namespace

ssize_t OutputSystem::write(int fd, const void* data, std::size_t size) {
  return ::write(fd, data, size);
}
int OutputSystem::fsync(int fd) {
  return ::fsync(fd);
}
int OutputSystem::close(int fd) {
  return ::close(fd);
}
int OutputSystem::rename(const char* from, const char* to) {
  return ::rename(from, to);
}
OutputSystem& OutputSystem::system() {
  static OutputSystem real;
  return real;
}

std::vector<InputRef> databaseInputs(const std::string& path, const std::string& option) {
  return {{path, option}, {path + "-wal", option}, {path + "-shm", option}, {path + "-journal", option}};
}

void refuseOutputOverInput(const std::string& output, const std::string& option, const std::vector<InputRef>& inputs) {
  if (output == "-" || output.empty()) return;
  struct stat out {};
  const bool out_exists = ::stat(output.c_str(), &out) == 0;
  const std::string out_entry = entryName(output);
  for (const InputRef& in : inputs) {
    if (in.path.empty() || in.path == "-") continue;
    struct stat st {};
    const bool same_inode =
        out_exists && ::stat(in.path.c_str(), &st) == 0 && st.st_dev == out.st_dev && st.st_ino == out.st_ino;
    if (same_inode || entryName(in.path) == out_entry) {
      throw OutputError(option + " " + output + ": is the same file as " + in.option + " " + in.path +
                        " (refused: the input would be overwritten)");
    }
  }
}

// A streambuf over a file descriptor through OutputSystem: every short write is continued, every
// failure kept with its errno so that commit() can name it.
class OutputFile::Buffer : public std::streambuf {
 public:
  Buffer(OutputSystem& sys, int fd) : sys_(sys), fd_(fd) { setp(data_, data_ + sizeof data_); }
  int error() const { return error_; }

 protected:
  int_type overflow(int_type c) override {
    if (drain() != 0) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return drain(); }

 private:
  int drain() {
    if (error_ != 0) return -1;
    const char* p = pbase();
    while (p < pptr()) {
      const ssize_t n = sys_.write(fd_, p, static_cast<std::size_t>(pptr() - p));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        error_ = n < 0 ? errno : EIO;
        return -1;
      }
      p += n;
    }
    setp(data_, data_ + sizeof data_);
    return 0;
  }

  OutputSystem& sys_;
  int fd_;
  int error_ = 0;
  char data_[1 << 16];
};

OutputFile::OutputFile(std::string path, std::string option, const std::vector<InputRef>& inputs, OutputSystem& sys)
    : path_(std::move(path)), option_(std::move(option)), sys_(sys) {
  if (path_.empty()) throw OutputError(option_ + ": the file name is empty");
  if (path_ == "-") {
    to_stdout_ = true;
    std::cout.flush();  // what the command printed before comes first
    fd_ = STDOUT_FILENO;
  } else {
    refuseOutputOverInput(path_, option_, inputs);
    const auto refuse = [&](const std::string& why) { throw OutputError(option_ + " " + path_ + ": " + why); };
    struct stat link {};
    target_ = path_;
    if (::lstat(path_.c_str(), &link) == 0 && S_ISLNK(link.st_mode)) {
      target_ = realPath(path_);
      if (target_.empty()) refuse("is a symlink to a missing file (refused: give the file itself)");
    }
    struct stat st {};
    if (::stat(target_.c_str(), &st) == 0) {
      if (!S_ISREG(st.st_mode)) {
        refuse(std::string("is ") + kindOf(st.st_mode) + ", not a regular file (refused; '-' writes to stdout)");
      }
      // Renaming over a read-only file would bypass its permission; the operator meant to keep it.
      if (::access(target_.c_str(), W_OK) != 0) refuse(std::string("cannot write: ") + std::strerror(errno));
      mode_ = st.st_mode & 07777;
    } else if (errno != ENOENT) {
      refuse(std::string("cannot write: ") + std::strerror(errno));
    } else {
      mode_ = newFileMode();
    }
    std::string name = parentOf(target_) + "/." + baseOf(target_) + ".nfbench-XXXXXX";
    fd_ = ::mkostemp(name.data(), O_CLOEXEC);
    if (fd_ < 0) refuse(std::string("cannot create a file in ") + parentOf(target_) + ": " + std::strerror(errno));
    temp_ = name;
    if (::fchmod(fd_, mode_) != 0) {
      const int err = errno;
      discard();
      refuse(std::string("cannot set its permissions: ") + std::strerror(err));
    }
  }
  buffer_ = std::make_unique<Buffer>(sys_, fd_);
  stream_ = std::make_unique<std::ostream>(buffer_.get());
}

OutputFile::~OutputFile() {
  if (stream_ && to_stdout_) stream_->flush();  // stdout has no temporary file: what was written stays
  discard();
}

std::ostream& OutputFile::stream() {
  return *stream_;
}

std::string OutputFile::name() const {
  return to_stdout_ ? std::string("stdout") : path_;
}

void OutputFile::throwIfFailed() {
  if (buffer_->error() != 0) fail("write", buffer_->error());
}

void OutputFile::fail(const std::string& what, int err) {
  discard();
  if (to_stdout_) throw OutputError("stdout: " + what + " failed: " + std::strerror(err));
  throw OutputError(option_ + " " + path_ + ": " + what + " failed: " + std::strerror(err) + " (" + path_ +
                    " is left as it was)");
}

void OutputFile::commit() {
  stream_->flush();
  throwIfFailed();
  if (to_stdout_) return;
  if (fd_ < 0) throw OutputError(option_ + " " + path_ + ": already written or discarded");
  // fsync before the rename: otherwise a crash can leave the new name pointing at an empty file.
  if (sys_.fsync(fd_) != 0) fail("fsync", errno);
  const int fd = fd_;
  fd_ = -1;
  if (sys_.close(fd) != 0) fail("close", errno);
  if (sys_.rename(temp_.c_str(), target_.c_str()) != 0) fail("rename", errno);
  temp_.clear();
  // The rename is durable once the directory is synced. It has happened by now, so a failure here
  // (some file systems refuse fsync on a directory) cannot be reported as "left as it was".
  const int dir = ::open(parentOf(target_).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

void OutputFile::discard() {
  if (to_stdout_) return;
  if (fd_ >= 0) {
    sys_.close(fd_);
    fd_ = -1;
  }
  if (!temp_.empty()) {
    ::unlink(temp_.c_str());
    temp_.clear();
  }
}

}  // namespace nf::input
