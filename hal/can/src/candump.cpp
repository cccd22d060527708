#include "nf/hal/can/candump.h"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "hex.h"
#include "nf/hal/hal_error.h"
#include "nf/input/input_file.h"

namespace nf::hal::can {
namespace {

bool isDigits(const std::string& s, std::size_t from, std::size_t to) {
  if (from >= to) return false;
  for (std::size_t i = from; i < to; ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
  }
  return true;
}

}  // namespace

std::string formatCandumpLine(const struct can_frame& frame, double time_s, const std::string& interface) {
  // Whole microseconds, carried so 0.9999996 s prints as 1.000000, not 0.1000000.
  double sec = std::floor(time_s);
  long long usec = std::llround((time_s - sec) * 1e6);
  if (usec >= 1000000) {
    usec -= 1000000;
    sec += 1.0;
  }
  std::string s = fmt::format("({:010}.{:06}) ", static_cast<long long>(sec), usec);
  s += interface;
  s += ' ';
  const canid_t id = frame.can_id;
  int digits;
  std::uint32_t value;
  if (id & CAN_ERR_FLAG) {
    digits = 8;
    value = id & (CAN_ERR_MASK | CAN_ERR_FLAG);
  } else if (id & CAN_EFF_FLAG) {
    digits = 8;
    value = id & CAN_EFF_MASK;
  } else {
    digits = 3;
    value = id & CAN_SFF_MASK;
  }
  detail::appendHex(s, value, digits);
  s += '#';
  const unsigned len = frame.len > CAN_MAX_DLEN ? CAN_MAX_DLEN : frame.len;
  if ((id & CAN_RTR_FLAG) && !(id & CAN_ERR_FLAG)) {
    s += 'R';
    if (len > 0) s += static_cast<char>('0' + len);
    return s;
  }
  detail::appendHexBytes(s, frame.data, len);
  return s;
}

bool parseCandumpLine(const std::string& line, struct can_frame& frame, double& time_s, std::string& interface,
                      std::string& error) {
  std::memset(&frame, 0, sizeof frame);
  if (line.empty() || line[0] != '(') {
    error = "expected '(' at position 0 (timestamp)";
    return false;
  }
  const auto close = line.find(')');
  const auto dot = line.find('.');
  if (close == std::string::npos || dot == std::string::npos || dot > close || !isDigits(line, 1, dot) ||
      !isDigits(line, dot + 1, close) || close - dot - 1 != 6) {
    error = "timestamp must be (SECONDS.USEC) with 6 microsecond digits";
    return false;
  }
  time_s = std::stod(line.substr(1, dot - 1)) + 1e-6 * std::stod(line.substr(dot + 1, 6));
  if (close + 1 >= line.size() || line[close + 1] != ' ') {
    error = "expected ' ' at position " + std::to_string(close + 1) + " (after timestamp)";
    return false;
  }
  const auto iface_end = line.find(' ', close + 2);
  if (iface_end == std::string::npos || iface_end == close + 2) {
    error = "missing interface name at position " + std::to_string(close + 2);
    return false;
  }
  interface = line.substr(close + 2, iface_end - close - 2);
  const auto hash = line.find('#', iface_end + 1);
  if (hash == std::string::npos) {
    error = "missing '#' between ID and data";
    return false;
  }
  const std::size_t id_pos = iface_end + 1;
  const std::size_t id_len = hash - id_pos;
  if (id_len != 3 && id_len != 8) {
    error = "ID at position " + std::to_string(id_pos) + " must have 3 (standard) or 8 (extended) hex digits, has " +
            std::to_string(id_len);
    return false;
  }
  std::uint32_t id = 0;
  if (!detail::parseHex(line, id_pos, id_len, "ID", id, error)) return false;
  if (id_len == 3) {
    if (id > CAN_SFF_MASK) {
      error = "standard ID exceeds 7FF";
      return false;
    }
    frame.can_id = id;
  } else if (id & CAN_ERR_FLAG) {
    frame.can_id = id & (CAN_ERR_MASK | CAN_ERR_FLAG);
  } else {
    if (id > CAN_EFF_MASK) {
      error = "extended ID exceeds 1FFFFFFF";
      return false;
    }
    frame.can_id = id | CAN_EFF_FLAG;
  }
  std::size_t p = hash + 1;
  if (p < line.size() && line[p] == '#') {
    error = "CAN FD frame ('##') at position " + std::to_string(hash) + ": only classic CAN is supported";
    return false;
  }
  if (p < line.size() && (line[p] == 'R' || line[p] == 'r')) {
    frame.can_id |= CAN_RTR_FLAG;
    ++p;
    if (p < line.size()) {
      const int dlc = line[p] - '0';
      if (dlc < 0 || dlc > CAN_MAX_DLEN || p + 1 != line.size()) {
        error = "bad remote-frame DLC at position " + std::to_string(p);
        return false;
      }
      frame.len = static_cast<std::uint8_t>(dlc);
    }
    return true;
  }
  // Newer can-utils and python-can append a direction flag: " R" (received) or " T" (sent).
  std::size_t end = line.size();
  while (end > p && (line[end - 1] == '\r' || line[end - 1] == ' ')) --end;
  const auto space = line.find(' ', p);
  if (space != std::string::npos && space < end) {
    const std::string flag = line.substr(space + 1, end - space - 1);
    if (flag != "R" && flag != "T" && flag != "r" && flag != "t") {
      error = "unexpected '" + flag + "' at position " + std::to_string(space + 1) + " (expected direction R or T)";
      return false;
    }
    end = space;
  }
  std::size_t n = 0;
  while (p < end) {
    if (line[p] == '.') {  // candump -l may separate bytes with dots
      ++p;
      continue;
    }
    if (p + 1 >= end) {
      error = "odd number of data digits at position " + std::to_string(p);
      return false;
    }
    const int hi = detail::hexValue(line[p]);
    const int lo = detail::hexValue(line[p + 1]);
    if (hi < 0 || lo < 0) {
      error = "bad hex digit at position " + std::to_string(hi < 0 ? p : p + 1) + " (data)";
      return false;
    }
    if (n == CAN_MAX_DLEN) {
      error = "more than 8 data bytes at position " + std::to_string(p);
      return false;
    }
    frame.data[n++] = static_cast<std::uint8_t>(hi << 4 | lo);
    p += 2;
  }
  frame.len = static_cast<std::uint8_t>(n);
  return true;
}

CandumpWriter::CandumpWriter(const std::string& path, std::string interface)
    : path_(path), interface_(std::move(interface)), out_(path, std::ios::out | std::ios::trunc) {
  if (!out_) throw HalError(HalErrorKind::kSystem, "cannot create candump log " + path + ": " + std::strerror(errno));
}

void CandumpWriter::write(const struct can_frame& frame, double time_s) {
  out_ << formatCandumpLine(frame, time_s, interface_) << '\n';
  if (!out_) throw HalError(HalErrorKind::kSystem, "write to candump log " + path_ + " failed");
  ++frames_;
}

void CandumpWriter::flush() {
  out_.flush();
}

CandumpReplayIo::CandumpReplayIo(const std::string& path) : path_(path) {
  if (path == "-") {
    fd_ = STDIN_FILENO;
    return;
  }
  try {
    input::checkStreamInputFile(path, "candump log", input::kMaxDataFileBytes);
  } catch (const input::InputError& e) {
    throw HalError(HalErrorKind::kConfig, e.what());
  }
  // Non-blocking: opening a FIFO for reading would otherwise wait for its writer without limit.
  fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) throw HalError(HalErrorKind::kSystem, "cannot open candump log " + path + ": " + std::strerror(errno));
  owns_fd_ = true;
}

CandumpReplayIo::~CandumpReplayIo() {
  if (owns_fd_) ::close(fd_);
}

void CandumpReplayIo::refuseLongLine() const {
  throw HalError(HalErrorKind::kProtocol, path_ + ":" + std::to_string(line_no_ + 1) + ": line longer than " +
                                              std::to_string(kMaxCandumpLineBytes) + " bytes (not a candump log)");
}

CandumpReplayIo::Line CandumpReplayIo::readLine(std::string& line, double timeout_s) {
  using Clock = std::chrono::steady_clock;
  // Waits are cut into slices so that interrupt() is noticed (a poll on a pipe is not woken).
  constexpr int kSliceMs = 100;
  constexpr std::size_t kChunkBytes = 1 << 16;
  const bool forever = timeout_s < 0;
  const Clock::time_point deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                        std::chrono::duration<double>(forever ? 0 : timeout_s));
  std::size_t searched = begin_;  // no newline before this
  for (;;) {
    const std::size_t newline = buffer_.find('\n', searched);
    if (newline != std::string::npos) {
      if (newline - begin_ > kMaxCandumpLineBytes) refuseLongLine();
      line.assign(buffer_, begin_, newline - begin_);
      begin_ = newline + 1;
      return Line::kLine;
    }
    searched = buffer_.size();
    if (searched - begin_ > kMaxCandumpLineBytes) refuseLongLine();
    if (at_end_) {
      if (begin_ == buffer_.size()) return Line::kEnd;
      line.assign(buffer_, begin_, std::string::npos);  // a last line without its newline
      begin_ = buffer_.size();
      return Line::kLine;
    }
    if (interrupted_) return Line::kEnd;
    // Only the unconsumed part is kept: the buffer holds at most one bounded line and a chunk.
    buffer_.erase(0, begin_);
    searched -= begin_;
    begin_ = 0;
    int wait_ms = kSliceMs;
    if (!forever) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      wait_ms = static_cast<int>(std::clamp<long long>(left, 0, kSliceMs));
    }
    struct pollfd p {
      fd_, POLLIN, 0
    };
    const int ready = ::poll(&p, 1, wait_ms);
    if (ready < 0 && errno != EINTR) {
      throw HalError(HalErrorKind::kSystem, "poll on candump log " + path_ + ": " + std::strerror(errno));
    }
    if (ready <= 0) {
      if (!forever && Clock::now() >= deadline) return Line::kTimeout;
      continue;
    }
    // Readable, or the writer hung up (POLLHUP): read() tells data from the end.
    const std::size_t have = buffer_.size();
    buffer_.resize(have + kChunkBytes);
    const ssize_t n = ::read(fd_, &buffer_[have], kChunkBytes);
    buffer_.resize(have + (n > 0 ? static_cast<std::size_t>(n) : 0));
    if (n == 0) {
      at_end_ = true;
    } else if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      throw HalError(HalErrorKind::kSystem, "read from candump log " + path_ + ": " + std::strerror(errno));
    }
  }
}

IoStatus CandumpReplayIo::readFrame(struct can_frame& frame, double& rx_time_s, double timeout_s) {
  std::string line;
  for (;;) {
    const Line got = readLine(line, timeout_s);
    if (got == Line::kTimeout) return IoStatus::kTimeout;
    if (got == Line::kEnd) return IoStatus::kEndOfStream;
    ++line_no_;
    if (line.empty() || line[0] == '#') continue;  // blank lines and comments
    std::string iface, error;
    if (!parseCandumpLine(line, frame, rx_time_s, iface, error)) {
      throw HalError(HalErrorKind::kProtocol, path_ + ":" + std::to_string(line_no_) + ": " + error);
    }
    return IoStatus::kFrame;
  }
}

void CandumpReplayIo::writeFrame(const struct can_frame&) {
  throw HalError(HalErrorKind::kConfig, "candump log " + path_ + " is opened for replay: cannot transmit");
}

CandumpSinkIo::CandumpSinkIo(const std::string& path, std::string interface)
    : path_(path), writer_(path, std::move(interface)) {}

IoStatus CandumpSinkIo::readFrame(struct can_frame&, double&, double) {
  throw HalError(HalErrorKind::kConfig, "candump log " + path_ + " is opened for recording: cannot receive");
}

void CandumpSinkIo::writeFrame(const struct can_frame& frame) {
  writer_.write(frame, time_s_ < 0 ? wallTimeNow() : time_s_);
}

RecordingFrameIo::RecordingFrameIo(FrameIo& inner, const std::string& path, std::string interface)
    : inner_(inner), writer_(path, std::move(interface)) {}

IoStatus RecordingFrameIo::readFrame(struct can_frame& frame, double& rx_time_s, double timeout_s) {
  const IoStatus s = inner_.readFrame(frame, rx_time_s, timeout_s);
  if (s == IoStatus::kFrame) writer_.write(frame, rx_time_s);
  if (s == IoStatus::kEndOfStream) writer_.flush();
  return s;
}

}  // namespace nf::hal::can
