#pragma once
// The guard every reader of an operator's file goes through (docs/input-files.md): the path must
// name a regular file (a symlink to one is fine) no larger than the reader's limit. A FIFO would
// block on open, /dev/zero and /dev/urandom never end, a directory reads as an error from deep in
// the standard library; all are refused here, before anything is opened, with one line naming the
// file and what it was meant to be.
#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>

namespace nf::input {

/// A refused input file or document. what() is one line that starts with the file (or the
/// document's source) and names the field, line or limit.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Campaign plans, parameter files, register profiles: hand-written JSON of a few kB.
inline constexpr std::uint64_t kMaxConfigFileBytes = std::uint64_t{16} << 20;  // 16 MiB
/// IMU files and rate files: hours of samples at hundreds of Hz.
inline constexpr std::uint64_t kMaxDataFileBytes = std::uint64_t{4} << 30;  // 4 GiB

/// Throws InputError "<path>: cannot read <what>: <reason>" unless `path` is a regular file of at
/// most `max_bytes`; returns its size. `what` names the file's role ("campaign plan").
std::uint64_t checkInputFile(const std::string& path, const std::string& what, std::uint64_t max_bytes);

/// checkInputFile for a file that may rightly be absent, in one look (a database's WAL file, which
/// its writer deletes as it closes, perhaps while a reader checks it): false if there is no such
/// file; a file that is there is checked as checkInputFile checks it.
bool checkInputFileIfPresent(const std::string& path, const std::string& what, std::uint64_t max_bytes);

/// checkInputFile for a reader that streams (candump logs): a FIFO is accepted as well and returns
/// true (a pipe has no size to check; the reader bounds what it keeps, a line); a regular file
/// returns false after the size check; anything else is refused in checkInputFile's words.
bool checkStreamInputFile(const std::string& path, const std::string& what, std::uint64_t max_bytes);

/// checkInputFile, then open for reading (binary: line ends are the readers' business).
std::ifstream openInputFile(const std::string& path, const std::string& what, std::uint64_t max_bytes);

/// checkInputFile, then the whole file; refuses a file that grew beyond the limit while read.
std::string readInputFile(const std::string& path, const std::string& what, std::uint64_t max_bytes);

/// `text` cut to at most `max_chars` bytes (with "..." when cut, never inside a UTF-8 sequence),
/// so a message never echoes a whole value.
std::string excerpt(const std::string& text, std::size_t max_chars = 40);

}  // namespace nf::input
