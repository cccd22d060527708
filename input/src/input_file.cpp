#include "nf/input/input_file.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <iterator>

namespace nf::input {
namespace {

std::string sizeText(std::uint64_t bytes) {
  if (bytes >= (std::uint64_t{1} << 30) && bytes % (std::uint64_t{1} << 30) == 0) {
    return std::to_string(bytes >> 30) + " GiB";
  }
  if (bytes >= (std::uint64_t{1} << 20) && bytes % (std::uint64_t{1} << 20) == 0) {
    return std::to_string(bytes >> 20) + " MiB";
  }
  return std::to_string(bytes) + " bytes";
}

const char* kindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  return "a special file";
}

[[noreturn]] void refuse(const std::string& path, const std::string& what, const std::string& reason) {
  throw InputError((path.empty() ? std::string("''") : path) + ": cannot read " + what + ": " + reason);
}

std::uint64_t checkRegularWithin(const std::string& path, const std::string& what, const struct stat& st,
                                 std::uint64_t max_bytes) {
  if (!S_ISREG(st.st_mode)) refuse(path, what, std::string("it is ") + kindOf(st.st_mode) + ", not a regular file");
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size > max_bytes) {
    refuse(path, what, "size " + std::to_string(size) + " bytes exceeds the limit of " + sizeText(max_bytes));
  }
  return size;
}

}  // namespace

std::uint64_t checkInputFile(const std::string& path, const std::string& what, std::uint64_t max_bytes) {
  if (path.empty()) refuse(path, what, "the file name is empty");
  // stat, not open: opening a FIFO blocks until a writer comes.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) refuse(path, what, std::strerror(errno));
  return checkRegularWithin(path, what, st, max_bytes);
}

bool checkInputFileIfPresent(const std::string& path, const std::string& what, std::uint64_t max_bytes) {
  if (path.empty()) refuse(path, what, "the file name is empty");
  // One stat: between two, the file may go (a writer deletes its WAL file as it closes).
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return false;
    refuse(path, what, std::strerror(errno));
  }
  checkRegularWithin(path, what, st, max_bytes);
  return true;
}

bool checkStreamInputFile(const std::string& path, const std::string& what, std::uint64_t max_bytes) {
  struct stat st {};
  if (!path.empty() && ::stat(path.c_str(), &st) == 0 && S_ISFIFO(st.st_mode)) return true;
  checkInputFile(path, what, max_bytes);
  return false;
}

std::ifstream openInputFile(const std::string& path, const std::string& what, std::uint64_t max_bytes) {
  checkInputFile(path, what, max_bytes);
  std::ifstream in(path, std::ios::binary);
  if (!in) refuse(path, what, std::strerror(errno));
  return in;
}

std::string readInputFile(const std::string& path, const std::string& what, std::uint64_t max_bytes) {
  std::ifstream in = openInputFile(path, what, max_bytes);
  std::string text;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    text.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes)
      refuse(path, what, "it grew beyond the limit of " + sizeText(max_bytes) + " while read");
  }
  if (in.bad()) refuse(path, what, "read error");
  return text;
}

std::string excerpt(const std::string& text, std::size_t max_chars) {
  std::size_t cut = text.size();
  if (cut > max_chars) {
    cut = max_chars;
    // Back off continuation bytes (10xxxxxx) so the cut never splits a UTF-8 sequence.
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  }
  std::string out = text.substr(0, cut);
  // A control character (a newline above all) would break the one-line message.
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) c = '?';
  }
  return cut < text.size() ? out + "..." : out;
}

}  // namespace nf::input
