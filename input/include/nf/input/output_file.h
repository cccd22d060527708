#pragma once
// The one way a command writes a file (docs/input-files.md "Output files"). A file is written
// under a temporary name in the target's directory and renamed over the target only when every
// write, the fsync and the close have succeeded, so an error, a full disk or a refused input
// leaves the target as it was and removes only the temporary file this object created. Special
// files (device nodes, FIFOs, sockets, directories) are refused, `-` is stdout; an output that is
// the same file as one of the command's inputs is refused before anything is written.
#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace nf::input {

/// A refused or failed output. what() is one line that starts with the option (or file) and says
/// what happened to the target ("left unchanged").
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The system calls an output makes, behind a seam (docs/contributing.md §5) so that a test can
/// make a write, the fsync, the close or the rename fail with any errno (a full disk cannot be
/// made on demand on a test machine). Each returns what the POSIX call returns and sets errno.
class OutputSystem {
 public:
  virtual ~OutputSystem() = default;
  virtual ssize_t write(int fd, const void* data, std::size_t size);
  virtual int fsync(int fd);
  virtual int close(int fd);
  virtual int rename(const char* from, const char* to);
  /// The real calls.
  static OutputSystem& system();
};

/// An input of the command, for the same-file check: its path and the option that named it.
struct InputRef {
  std::string path;
  std::string option;  ///< "--db", "--params", "--connect candump:"
};

/// The SQLite database `path` and the files SQLite keeps beside it (-wal, -shm, -journal): an
/// output over any of them destroys the database.
std::vector<InputRef> databaseInputs(const std::string& path, const std::string& option);

/// Throws OutputError "<option> <output>: is the same file as <input option> <input>" when `output`
/// names (through symlinks or as a hard link) the file of any existing input, or the same
/// directory entry as an input that does not exist yet. `-` (stdout) is never an input's file.
void refuseOutputOverInput(const std::string& output, const std::string& option, const std::vector<InputRef>& inputs);

/// A file being written. Until commit() nothing is visible at the target; the destructor of an
/// uncommitted output removes its temporary file (and nothing else).
///
/// A symlink as the target is followed: the file it points to is replaced by rename within that
/// file's directory, and the link itself stays a link. A dangling link is refused (the command
/// would otherwise create a file somewhere the operator may not expect).
class OutputFile {
 public:
  /// `path` the operator's name for the file (`-` for stdout), `option` the option that gave it
  /// ("--out", "FILE"); `inputs` are refused as targets (refuseOutputOverInput). Throws
  /// OutputError before creating anything if the target is refused.
  OutputFile(std::string path, std::string option, const std::vector<InputRef>& inputs = {},
             OutputSystem& sys = OutputSystem::system());
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  /// Where to write. A failed write sets the stream's badbit (the reason is kept for commit()).
  std::ostream& stream();
  bool toStdout() const { return to_stdout_; }
  /// The operator's name of the target ("stdout" for `-`), for messages.
  std::string name() const;
  /// Throws commit()'s OutputError (naming the errno) if a write has failed: a caller whose own
  /// writer reports only "write failed" calls it first.
  void throwIfFailed();

  /// Flushes, fsyncs and closes the temporary file and renames it over the target; for stdout,
  /// flushes it. Throws OutputError naming the option, the file and the errno text on any failure,
  /// after removing the temporary file: the target keeps its old content.
  void commit();
  /// Throws away what was written (removes the temporary file); idempotent.
  void discard();

 private:
  class Buffer;
  [[noreturn]] void fail(const std::string& what, int err);

  std::string path_;
  std::string option_;
  OutputSystem& sys_;
  bool to_stdout_ = false;
  std::string target_;  // the file renamed over: path_ with its symlinks resolved
  std::string temp_;    // the temporary file while it exists
  mode_t mode_ = 0;     // the permissions the target will have
  int fd_ = -1;
  std::unique_ptr<Buffer> buffer_;
  std::unique_ptr<std::ostream> stream_;
};

}  // namespace nf::input
