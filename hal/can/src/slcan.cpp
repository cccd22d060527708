#include "nf/hal/can/slcan.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <optional>

#include "hex.h"
#include "nf/hal/hal_error.h"
#include "nf/hal/ignored_errors.h"

namespace nf::hal::can {
using detail::parseHex;

namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

std::string formatSlcanFrame(const struct can_frame& frame) {
  if (frame.can_id & CAN_ERR_FLAG) throw HalError(HalErrorKind::kConfig, "SLCAN cannot carry CAN error frames");
  const bool ext = frame.can_id & CAN_EFF_FLAG;
  const bool rtr = frame.can_id & CAN_RTR_FLAG;
  const unsigned len = frame.len > CAN_MAX_DLEN ? CAN_MAX_DLEN : frame.len;
  std::string s(1, ext ? (rtr ? 'R' : 'T') : (rtr ? 'r' : 't'));
  const std::uint32_t id = frame.can_id & (ext ? CAN_EFF_MASK : CAN_SFF_MASK);
  detail::appendHex(s, id, ext ? 8 : 3);
  s += static_cast<char>('0' + len);
  if (!rtr) detail::appendHexBytes(s, frame.data, len);
  return s;
}

bool parseSlcanFrame(const std::string& line, struct can_frame& frame, std::string& error) {
  std::memset(&frame, 0, sizeof frame);
  if (line.empty()) {
    error = "empty line";
    return false;
  }
  const char kind = line[0];
  const bool ext = kind == 'T' || kind == 'R';
  const bool rtr = kind == 'r' || kind == 'R';
  if (kind != 't' && kind != 'T' && kind != 'r' && kind != 'R') {
    error = std::string("not a frame: first character '") + kind + "' (expected t, T, r or R)";
    return false;
  }
  const std::size_t id_digits = ext ? 8 : 3;
  if (line.size() < 1 + id_digits + 1) {
    error = "line of " + std::to_string(line.size()) + " characters is too short for the ID and DLC";
    return false;
  }
  std::uint32_t id;
  if (!parseHex(line, 1, id_digits, "ID", id, error)) return false;
  if (!ext && id > CAN_SFF_MASK) {
    error = "standard ID " + line.substr(1, 3) + " exceeds 7FF";
    return false;
  }
  if (ext && id > CAN_EFF_MASK) {
    error = "extended ID " + line.substr(1, 8) + " exceeds 1FFFFFFF";
    return false;
  }
  const std::size_t dlc_pos = 1 + id_digits;
  const int dlc = line[dlc_pos] - '0';
  if (dlc < 0 || dlc > CAN_MAX_DLEN) {
    error = std::string("bad DLC '") + line[dlc_pos] + "' at position " + std::to_string(dlc_pos) + " (0-8)";
    return false;
  }
  const std::size_t data_chars = rtr ? 0 : static_cast<std::size_t>(2 * dlc);
  const std::size_t rest = line.size() - dlc_pos - 1;
  if (rest != data_chars && rest != data_chars + 4) {  // +4: the adapter's optional timestamp
    error = "expected " + std::to_string(data_chars) + " data characters after the DLC, got " + std::to_string(rest);
    return false;
  }
  for (int i = 0; i < (rtr ? 0 : dlc); ++i) {
    std::uint32_t b;
    if (!parseHex(line, dlc_pos + 1 + 2 * static_cast<std::size_t>(i), 2, "data", b, error)) return false;
    frame.data[i] = static_cast<std::uint8_t>(b);
  }
  if (rest == data_chars + 4) {
    std::uint32_t ts;
    if (!parseHex(line, dlc_pos + 1 + data_chars, 4, "timestamp", ts, error)) return false;
  }
  frame.can_id = id | (ext ? CAN_EFF_FLAG : 0u) | (rtr ? CAN_RTR_FLAG : 0u);
  frame.len = static_cast<std::uint8_t>(dlc);
  return true;
}

SlcanFrameIo::SlcanFrameIo(int fd, std::string description, const SlcanOptions& options, SocketApi& api)
    : fd_(fd), description_(std::move(description)), options_(options), api_(api) {
  int type = 0;
  socklen_t len = sizeof type;
  is_socket_ = api_.getsockopt(fd_, SOL_SOCKET, SO_TYPE, &type, &len) == 0;
  if (options_.role == SlcanRole::kHost) {
    const std::optional<int> code = slcanBitrateCode(options_.bitrate);
    if (!code) {
      api_.close(fd_);
      fd_ = -1;
      try {
        checkSlcanBitrate(options_.bitrate);
      } catch (const HalError& e) {
        throw HalError(HalErrorKind::kConfig, description_ + ": " + e.what());
      }
    }
    // Close first: an adapter left open by an earlier session refuses "Sn" while open.
    for (const std::string& cmd : {std::string("C"), "S" + std::to_string(*code), std::string("O")}) {
      pending_commands_.push_back(cmd);
      sendLine(cmd);
    }
  }
}

SlcanFrameIo::~SlcanFrameIo() {
  if (fd_ >= 0) {
    if (options_.role == SlcanRole::kHost && !eof_ && !interrupted_) {
      try {
        sendLine("C");  // leave the adapter closed, as we found it
      } catch (const HalError& e) {
        // A destructor cannot report; the next session sends "C" first anyway (see the
        // constructor). Counted for the diagnostics.
        noteIgnoredError("SLCAN close", e.what());
      }
    }
    api_.close(fd_);
  }
}

void SlcanFrameIo::interrupt() {
  interrupted_ = true;
  api_.shutdown(fd_, SHUT_RDWR);
}

void SlcanFrameIo::sendLine(const std::string& line) {
  sendRaw(line + kSlcanOk);
}

void SlcanFrameIo::sendRaw(const std::string& out) {
  std::size_t off = 0;
  while (off < out.size()) {
    if (interrupted_) throw HalError(HalErrorKind::kConnection, "SLCAN write to " + description_ + ": interrupted");
    const ssize_t n = is_socket_ ? api_.send(fd_, out.data() + off, out.size() - off, MSG_NOSIGNAL)
                                 : api_.write(fd_, out.data() + off, out.size() - off);
    if (n < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      if (err == EAGAIN || err == EWOULDBLOCK) {
        struct pollfd p {
          fd_, POLLOUT, 0
        };
        api_.poll(&p, 1, 100);
        continue;
      }
      throw HalError(err == EPIPE || err == ECONNRESET ? HalErrorKind::kConnection : HalErrorKind::kSystem,
                     "SLCAN write to " + description_ + ": " + std::strerror(err));
    }
    off += static_cast<std::size_t>(n);
  }
}

void SlcanFrameIo::handleLine(const std::string& line, char terminator) {
  if (terminator == kSlcanError) {
    if (options_.role == SlcanRole::kHost && !pending_commands_.empty()) {
      const std::string cmd = pending_commands_.front();
      pending_commands_.pop_front();
      throw HalError(HalErrorKind::kDeviceException,
                     "SLCAN adapter on " + description_ + " refused command '" + cmd + "' (BEL)");
    }
    ++adapter_errors_;
    return;
  }
  if (line.empty()) {  // a bare '\r': the acknowledgement of our oldest command
    if (!pending_commands_.empty()) pending_commands_.pop_front();
    return;
  }
  const char c = line[0];
  if (c == 't' || c == 'T' || c == 'r' || c == 'R') {
    struct can_frame f;
    std::string error;
    if (!parseSlcanFrame(line, f, error)) {
      ++bad_lines_;
      last_bad_line_ = "SLCAN line '" + line + "' from " + description_ + ": " + error;
      if (options_.role == SlcanRole::kAdapter) refuse();
      return;
    }
    if (options_.role == SlcanRole::kAdapter) {
      if (!open_) {  // a closed adapter does not transmit
        refuse();
        return;
      }
      answer(c == 't' || c == 'r' ? "z" : "Z");
    }
    frames_.emplace_back(f, wallTimeNow());
    return;
  }
  if (options_.role == SlcanRole::kHost) {
    // z/Z transmit acks, the V/v (version), N (serial) and F (status flags) replies and the
    // commands a second host may send (the peer test's python-can: O, C, S…, the adapter role's
    // list below) carry nothing for us; a line that starts with none of Lawicel's letters is
    // garbage on the link, and counted, so that a link that delivers nothing usable says so
    // instead of looking silent.
    if (std::string("zZVvNFOCSsXWMmQ").find(c) == std::string::npos) {
      ++bad_lines_;
      last_bad_line_ = "SLCAN line from " + description_ + " is neither a frame nor a reply";
    }
    return;
  }
  // Adapter role: answer the host's commands as a Lawicel CANUSB does.
  switch (c) {
    case 'O':
      open_ = true;
      answer("");
      return;
    case 'C':
      open_ = false;
      answer("");
      return;
    case 'S':
    case 's':
      if (open_) {
        refuse();  // bitrate changes only while closed
      } else {
        answer("");
      }
      return;
    case 'V':
      answer("V1013");
      return;
    case 'N':
      answer("NNFB1");
      return;
    case 'F':
      answer("F00");
      return;
    case 'Z':
    case 'X':
    case 'W':
    case 'M':
    case 'm':
    case 'Q':
      answer("");
      return;
    default:
      ++bad_lines_;
      last_bad_line_ = "SLCAN command '" + line + "' from " + description_ + ": unknown";
      refuse();
  }
}

bool SlcanFrameIo::pump(double timeout_s, bool forever) {
  if (eof_ || interrupted_) return false;
  struct pollfd p {
    fd_, POLLIN, 0
  };
  int ms = forever ? 100 : static_cast<int>(timeout_s * 1000.0 + 0.999);
  if (ms > 100) ms = 100;  // slices, so interrupt() is seen on ttys too
  const int r = api_.poll(&p, 1, ms);
  if (r < 0) {
    if (errno == EINTR) return true;
    throw HalError(HalErrorKind::kSystem, "poll on " + description_ + ": " + std::strerror(errno));
  }
  if (r == 0) return true;
  char buf[512];
  const ssize_t n = api_.read(fd_, buf, sizeof buf);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return true;
    if (errno == ECONNRESET || errno == EIO) {  // EIO: a pty whose other side closed
      eof_ = true;
      return false;
    }
    throw HalError(HalErrorKind::kSystem, "SLCAN read from " + description_ + ": " + std::strerror(errno));
  }
  if (n == 0) {
    eof_ = true;
    return false;
  }
  for (ssize_t i = 0; i < n; ++i) {
    const char ch = buf[i];
    if (ch == kSlcanOk || ch == kSlcanError) {
      const std::string line = buffer_;
      buffer_.clear();
      if (discarding_) {
        discarding_ = false;
        continue;
      }
      handleLine(line, ch);
    } else if (ch == '\n' || discarding_) {
      // The LF of a CR LF (some adapters and terminals send it) carries nothing, and the rest of an
      // overlong line is dropped.
    } else if (buffer_.size() >= kSlcanMaxLine) {
      ++bad_lines_;
      last_bad_line_ =
          "SLCAN line from " + description_ + " longer than " + std::to_string(kSlcanMaxLine) + " characters";
      buffer_.clear();
      discarding_ = true;
    } else {
      buffer_ += ch;
    }
  }
  return true;
}

IoStatus SlcanFrameIo::readFrame(struct can_frame& frame, double& rx_time_s, double timeout_s) {
  const bool forever = timeout_s < 0;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(forever ? 0.0 : timeout_s));
  for (;;) {
    if (!frames_.empty()) {
      frame = frames_.front().first;
      rx_time_s = frames_.front().second;
      frames_.pop_front();
      return IoStatus::kFrame;
    }
    const double left = forever ? 0.1 : std::chrono::duration<double>(deadline - Clock::now()).count();
    if (!forever && left <= 0) return IoStatus::kTimeout;
    if (!pump(left, forever) && frames_.empty()) return IoStatus::kEndOfStream;
  }
}

void SlcanFrameIo::writeFrame(const struct can_frame& frame) {
  if (options_.role == SlcanRole::kAdapter) {
    // Like a real adapter: nothing goes to the host before it opens the channel. Meanwhile the
    // host's commands are answered here (this thread is the adapter's only reader until then).
    while (!open_) {
      if (interrupted_) throw HalError(HalErrorKind::kConnection, "SLCAN write to " + description_ + ": interrupted");
      if (!pump(0.1, false))
        throw HalError(HalErrorKind::kConnection,
                       "SLCAN host on " + description_ + " disconnected before opening the channel");
    }
    // Process commands that arrived meanwhile (e.g. "C") without blocking.
    while (!eof_) {
      struct pollfd p {
        fd_, POLLIN, 0
      };
      if (api_.poll(&p, 1, 0) <= 0) break;
      pump(0.0, false);
    }
    if (!open_) return;  // host closed the channel: the frame is not transmitted
  }
  sendLine(formatSlcanFrame(frame));
}

std::unique_ptr<SlcanFrameIo> openSlcan(const std::string& where, const SlcanOptions& options) {
  const SlcanPort at = SlcanPort::parse(where);
  if (at.tcp) {
    const std::string host = at.address.host;
    const std::string port = std::to_string(at.address.port);
    struct addrinfo hints;
    std::memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    struct addrinfo* res = nullptr;
    const int gai = getaddrinfo(host.c_str(), port.c_str(), &hints, &res);
    if (gai != 0) throw HalError(HalErrorKind::kConfig, "SLCAN URL '" + where + "': " + gai_strerror(gai));
    int fd = -1;
    int err = 0;
    for (auto* ai = res; ai; ai = ai->ai_next) {
      fd = ::socket(ai->ai_family, ai->ai_socktype | SOCK_CLOEXEC, ai->ai_protocol);
      if (fd < 0) {
        err = errno;
        continue;
      }
      if (::connect(fd, ai->ai_addr, ai->ai_addrlen) == 0) break;
      err = errno;
      ::close(fd);
      fd = -1;
    }
    freeaddrinfo(res);
    if (fd < 0) throw HalError(HalErrorKind::kConnection, "connect to SLCAN " + where + ": " + std::strerror(err));
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);  // one frame per line, no batching delay
    return std::make_unique<SlcanFrameIo>(fd, "SLCAN " + where, options);
  }
  const int fd = ::open(where.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) throw HalError(HalErrorKind::kConnection, "open SLCAN device " + where + ": " + std::strerror(errno));
  struct termios tio;
  if (tcgetattr(fd, &tio) != 0) {
    const int err = errno;
    ::close(fd);
    throw HalError(HalErrorKind::kConfig, "SLCAN device " + where + " is not a tty: " + std::strerror(err));
  }
  cfmakeraw(&tio);
  speed_t speed;
  switch (options.tty_baud) {
    case 9600:
      speed = B9600;
      break;
    case 19200:
      speed = B19200;
      break;
    case 38400:
      speed = B38400;
      break;
    case 57600:
      speed = B57600;
      break;
    case 115200:
      speed = B115200;
      break;
    case 230400:
      speed = B230400;
      break;
    case 460800:
      speed = B460800;
      break;
    case 921600:
      speed = B921600;
      break;
    case 1000000:
      speed = B1000000;
      break;
    case 2000000:
      speed = B2000000;
      break;
    case 3000000:
      speed = B3000000;
      break;
    default:
      ::close(fd);
      throw HalError(HalErrorKind::kConfig, "SLCAN device " + where + ": tty_baud " + std::to_string(options.tty_baud) +
                                                " is not a standard rate");
  }
  cfsetispeed(&tio, speed);
  cfsetospeed(&tio, speed);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (tcsetattr(fd, TCSANOW, &tio) != 0) {
    const int err = errno;
    ::close(fd);
    throw HalError(HalErrorKind::kSystem, "tcsetattr on SLCAN device " + where + ": " + std::strerror(err));
  }
  return std::make_unique<SlcanFrameIo>(fd, "SLCAN " + where, options);
}

TcpListener::TcpListener(const std::string& host, int port) {
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0)
    throw HalError(HalErrorKind::kSystem, std::string("socket(AF_INET) for the TCP listener: ") + std::strerror(errno));
  const int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  struct sockaddr_in addr;
  std::memset(&addr, 0, sizeof addr);
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) {
    ::close(fd_);
    throw HalError(HalErrorKind::kConfig, "TCP listener: '" + host + "' is not an IPv4 address");
  }
  if (::bind(fd_, reinterpret_cast<struct sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd_, 1) != 0) {
    const int err = errno;
    ::close(fd_);
    throw HalError(HalErrorKind::kSystem,
                   "bind/listen on " + host + ":" + std::to_string(port) + ": " + std::strerror(err));
  }
  socklen_t len = sizeof addr;
  ::getsockname(fd_, reinterpret_cast<struct sockaddr*>(&addr), &len);
  port_ = ntohs(addr.sin_port);
}

TcpListener::~TcpListener() {
  if (fd_ >= 0) ::close(fd_);
}

int TcpListener::accept(double timeout_s) {
  struct pollfd p {
    fd_, POLLIN, 0
  };
  const int r = ::poll(&p, 1, static_cast<int>(timeout_s * 1000));
  if (r < 0) throw HalError(HalErrorKind::kSystem, std::string("poll on TCP listener: ") + std::strerror(errno));
  if (r == 0) return -1;
  const int fd = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
  if (fd < 0) throw HalError(HalErrorKind::kSystem, std::string("accept on TCP listener: ") + std::strerror(errno));
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return fd;
}

}  // namespace nf::hal::can
