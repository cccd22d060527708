#include "nf/hal/can/frame_io.h"

#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <optional>
#include <vector>

#include "nf/hal/can/protocol.h"
#include "nf/hal/device_url.h"
#include "nf/hal/hal_error.h"

namespace nf::hal::can {

int SocketApi::socket(int domain, int type, int protocol) {
  return ::socket(domain, type, protocol);
}
int SocketApi::bind(int fd, const struct sockaddr* addr, socklen_t len) {
  return ::bind(fd, addr, len);
}
int SocketApi::ioctl(int fd, unsigned long request, void* arg) {
  return ::ioctl(fd, request, arg);
}
int SocketApi::setsockopt(int fd, int level, int name, const void* value, socklen_t len) {
  return ::setsockopt(fd, level, name, value, len);
}
int SocketApi::getsockopt(int fd, int level, int name, void* value, socklen_t* len) {
  return ::getsockopt(fd, level, name, value, len);
}
ssize_t SocketApi::recvmsg(int fd, struct msghdr* msg, int flags) {
  return ::recvmsg(fd, msg, flags);
}
ssize_t SocketApi::send(int fd, const void* buf, std::size_t count, int flags) {
  return ::send(fd, buf, count, flags);
}
int SocketApi::sendmmsg(int fd, struct mmsghdr* msgs, unsigned int n, int flags) {
  return ::sendmmsg(fd, msgs, n, flags);
}
ssize_t SocketApi::read(int fd, void* buf, std::size_t count) {
  return ::read(fd, buf, count);
}
ssize_t SocketApi::write(int fd, const void* buf, std::size_t count) {
  return ::write(fd, buf, count);
}
int SocketApi::poll(struct pollfd* fds, nfds_t n, int timeout_ms) {
  return ::poll(fds, n, timeout_ms);
}
int SocketApi::shutdown(int fd, int how) {
  return ::shutdown(fd, how);
}
int SocketApi::close(int fd) {
  return ::close(fd);
}
SocketApi& SocketApi::system() {
  static SocketApi api;
  return api;
}

double wallTimeNow() {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

namespace {

using Clock = std::chrono::steady_clock;
// Blocking waits are cut into slices so interrupt() is noticed on fds where shutdown() cannot
// wake a poll (ttys, pipes).
constexpr int kPollSliceMs = 100;

[[noreturn]] void throwErrno(HalErrorKind kind, const std::string& call, const std::string& what, int err) {
  throw HalError(kind, call + " on " + what + ": " + std::strerror(err));
}

int sliceMs(bool forever, Clock::time_point deadline) {
  if (forever) return kPollSliceMs;
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
  if (left <= 0) return 0;
  return static_cast<int>(left < kPollSliceMs ? left : kPollSliceMs);
}

// One poll slice for input: ready, nothing yet (slice over or EINTR: poll again), or the
// deadline passed.
enum class Readable { kReady, kNotYet, kTimeout };

Readable waitReadable(SocketApi& api, int fd, const std::string& description, bool forever,
                      Clock::time_point deadline) {
  struct pollfd p {
    fd, POLLIN, 0
  };
  const int r = api.poll(&p, 1, sliceMs(forever, deadline));
  if (r < 0) {
    if (errno == EINTR) return Readable::kNotYet;
    throwErrno(HalErrorKind::kSystem, "poll", description, errno);
  }
  if (r == 0) return !forever && Clock::now() >= deadline ? Readable::kTimeout : Readable::kNotYet;
  if (p.revents & POLLNVAL)
    throw HalError(HalErrorKind::kSystem, "poll on " + description + ": file descriptor not open");
  return Readable::kReady;
}

// One non-blocking recvmsg with the SO_TIMESTAMP receive time, when the kernel attached one.
struct Received {
  ssize_t n = 0;
  int flags = 0;
  bool stamped = false;
  double stamp = 0.0;
};

Received receiveStamped(SocketApi& api, int fd, unsigned char* buf, std::size_t size) {
  Received r;
  struct iovec iov {
    buf, size
  };
  alignas(struct cmsghdr) unsigned char control[CMSG_SPACE(sizeof(struct timeval))];
  struct msghdr m;
  std::memset(&m, 0, sizeof m);
  m.msg_iov = &iov;
  m.msg_iovlen = 1;
  m.msg_control = control;
  m.msg_controllen = sizeof control;
  r.n = api.recvmsg(fd, &m, MSG_DONTWAIT);
  if (r.n <= 0) return r;
  r.flags = m.msg_flags;
  for (struct cmsghdr* c = CMSG_FIRSTHDR(&m); c; c = CMSG_NXTHDR(&m, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMP) {
      struct timeval tv;
      std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
      r.stamp = static_cast<double>(tv.tv_sec) + 1e-6 * static_cast<double>(tv.tv_usec);
      r.stamped = true;
    }
  }
  return r;
}

}  // namespace

FdFrameIo::FdFrameIo(int fd, std::string description, SocketApi& api, bool owns)
    : fd_(fd), description_(std::move(description)), api_(api), owns_(owns) {
  int type = 0;
  socklen_t len = sizeof type;
  if (api_.getsockopt(fd_, SOL_SOCKET, SO_TYPE, &type, &len) == 0) {
    is_socket_ = true;
    record_oriented_ = type != SOCK_STREAM;
    const int on = 1;
    // Without SO_TIMESTAMP the receive time falls back to the wall clock after the read.
    api_.setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on);
  }
}

FdFrameIo::~FdFrameIo() {
  if (owns_ && fd_ >= 0) api_.close(fd_);
}

void FdFrameIo::interrupt() {
  interrupted_ = true;
  if (is_socket_) api_.shutdown(fd_, SHUT_RDWR);
}

IoStatus FdFrameIo::readStreamRecord(unsigned char* out, std::size_t size, double& rx_time_s, double timeout_s) {
  const bool forever = timeout_s < 0;
  // Set when the read first has to wait: a record already queued needs no clock (see CanImuSource::read).
  std::optional<Clock::time_point> deadline;
  bool wait_first = false;  // try a non-blocking read before any poll (see readFrame)
  for (;;) {
    if (ahead_end_ - ahead_begin_ >= size) {
      std::memcpy(out, ahead_ + ahead_begin_, size);
      ahead_begin_ += size;
      rx_time_s = ahead_time_;
      return IoStatus::kFrame;
    }
    if (interrupted_) return IoStatus::kEndOfStream;
    if (ahead_begin_ > 0) {  // keep the partial record, make room behind it
      std::memmove(ahead_, ahead_ + ahead_begin_, ahead_end_ - ahead_begin_);
      ahead_end_ -= ahead_begin_;
      ahead_begin_ = 0;
    }
    if (wait_first) {
      if (!deadline) {
        deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(forever ? 0.0 : timeout_s));
      }
      const Readable r = waitReadable(api_, fd_, description_, forever, *deadline);
      if (r == Readable::kTimeout) return IoStatus::kTimeout;
      if (r == Readable::kNotYet) continue;
    }
    wait_first = false;
    const Received got = receiveStamped(api_, fd_, ahead_ + ahead_end_, kReadAheadBytes - ahead_end_);
    const ssize_t n = got.n;
    const double stamp = got.stamp;
    const bool stamped = got.stamped;
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        wait_first = true;
        continue;
      }
      if (errno == EINTR) continue;
      if (errno == ECONNRESET) return IoStatus::kEndOfStream;
      throwErrno(HalErrorKind::kSystem, "recvmsg", description_, errno);
    }
    if (n == 0) {
      if (ahead_end_ > 0) {
        throw HalError(HalErrorKind::kProtocol, description_ + ": end of stream inside a CAN record (" +
                                                    std::to_string(ahead_end_) + " of " + std::to_string(size) +
                                                    " bytes)");
      }
      return IoStatus::kEndOfStream;
    }
    // A record split over two reads takes the time of the read that completed it.
    ahead_time_ = stamped ? stamp : wallTimeNow();
    ahead_end_ += static_cast<std::size_t>(n);
  }
}

IoStatus FdFrameIo::readFrame(struct can_frame& frame, double& rx_time_s, double timeout_s) {
  if (fd_mode_) {
    for (;;) {
      struct canfd_frame fd_frame;
      const IoStatus st = readFdFrame(fd_frame, rx_time_s, timeout_s);
      if (st != IoStatus::kFrame) return st;
      if (fd_frame.len > CAN_MAX_DLEN) {
        ++bad_records_;  // a classic reader cannot take it
        continue;
      }
      std::memset(&frame, 0, sizeof frame);
      frame.can_id = fd_frame.can_id;
      frame.len = fd_frame.len;
      std::memcpy(frame.data, fd_frame.data, fd_frame.len);
      return st;
    }
  }
  if (is_socket_ && !record_oriented_) {
    return readStreamRecord(reinterpret_cast<unsigned char*>(&frame), CAN_MTU, rx_time_s, timeout_s);
  }
  std::size_t size = CAN_MTU;
  return readRecord(reinterpret_cast<unsigned char*>(&frame), size, rx_time_s, timeout_s);
}

IoStatus FdFrameIo::readFdFrame(struct canfd_frame& frame, double& rx_time_s, double timeout_s) {
  if (!fd_mode_) return FrameIo::readFdFrame(frame, rx_time_s, timeout_s);
  if (is_socket_ && !record_oriented_) {
    return readStreamRecord(reinterpret_cast<unsigned char*>(&frame), CANFD_MTU, rx_time_s, timeout_s);
  }
  std::size_t size = CANFD_MTU;
  std::memset(&frame, 0, sizeof frame);
  const IoStatus st = readRecord(reinterpret_cast<unsigned char*>(&frame), size, rx_time_s, timeout_s);
  if (st == IoStatus::kFrame && size == CAN_MTU) frame.flags = 0;  // a classic record: no FD flags byte
  return st;
}

IoStatus FdFrameIo::readRecord(unsigned char* out, std::size_t& size, double& rx_time_s, double timeout_s) {
  const std::size_t want = size;
  const bool forever = timeout_s < 0;
  // Set when the read first has to wait: a record already queued needs no clock (see CanImuSource::read).
  std::optional<Clock::time_point> deadline;
  // Sockets are read with MSG_DONTWAIT before any poll: when frames are queued (the simulated
  // IMU running ahead) that is one system call per frame instead of two.
  bool wait_first = !is_socket_;
  for (;;) {
    if (interrupted_) return IoStatus::kEndOfStream;
    if (wait_first) {
      if (!deadline) {
        deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(forever ? 0.0 : timeout_s));
      }
      const Readable r = waitReadable(api_, fd_, description_, forever, *deadline);
      if (r == Readable::kTimeout) return IoStatus::kTimeout;
      if (r == Readable::kNotYet) continue;
    }
    wait_first = !is_socket_;

    ssize_t n;
    double stamp = 0.0;
    bool stamped = false;
    int msg_flags = 0;
    if (is_socket_) {
      const Received got = receiveStamped(api_, fd_, partial_ + have_, want - have_);
      n = got.n;
      msg_flags = got.flags;
      stamp = got.stamp;
      stamped = got.stamped;
    } else {
      n = api_.read(fd_, partial_ + have_, want - have_);
    }
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        wait_first = true;
        continue;
      }
      if (errno == EINTR) continue;
      if (errno == ECONNRESET) return IoStatus::kEndOfStream;
      throwErrno(HalErrorKind::kSystem, is_socket_ ? "recvmsg" : "read", description_, errno);
    }
    if (n == 0) {
      if (have_ > 0) {
        throw HalError(HalErrorKind::kProtocol, description_ + ": end of stream inside a CAN record (" +
                                                    std::to_string(have_) + " of " + std::to_string(want) + " bytes)");
      }
      return IoStatus::kEndOfStream;
    }
    if (have_ == 0) partial_time_ = stamped ? stamp : wallTimeNow();
    if (record_oriented_) {
      // A datagram is a whole record: its tail will not follow. In FD mode classic records come too.
      const auto got = static_cast<std::size_t>(n);
      const bool whole = got == want || (fd_mode_ && got == CAN_MTU);
      if (!whole || (msg_flags & MSG_TRUNC)) {
        ++bad_records_;
        continue;
      }
      std::memcpy(out, partial_, got);
      size = got;
      rx_time_s = partial_time_;
      return IoStatus::kFrame;
    }
    have_ += static_cast<std::size_t>(n);
    if (have_ < want) continue;  // stream fd: the rest of the record follows
    std::memcpy(out, partial_, want);
    size = want;
    have_ = 0;
    rx_time_s = partial_time_;
    return IoStatus::kFrame;
  }
}

void FdFrameIo::waitWritable(int err) {
  struct pollfd p {
    fd_, POLLOUT, 0
  };
  // CAN_RAW reports POLLOUT even when the device queue is full (ENOBUFS): the short slice bounds
  // the spin.
  api_.poll(&p, 1, err == ENOBUFS ? 1 : kPollSliceMs);
}

void FdFrameIo::throwWriteError(int err, const char* call) {
  if (err == EPIPE || err == ECONNRESET || err == ENOTCONN) {
    throw HalError(HalErrorKind::kConnection,
                   "write to " + description_ + ": peer closed (" + std::strerror(err) + ")");
  }
  throwErrno(HalErrorKind::kSystem, call, description_, err);
}

void FdFrameIo::writeBytes(const unsigned char* bytes, std::size_t size) {
  std::size_t off = 0;
  while (off < size) {
    if (interrupted_) throw HalError(HalErrorKind::kConnection, "write to " + description_ + ": interrupted");
    // MSG_NOSIGNAL: a vanished peer is an error to report, not a SIGPIPE that kills the process.
    const ssize_t n =
        is_socket_ ? api_.send(fd_, bytes + off, size - off, MSG_NOSIGNAL) : api_.write(fd_, bytes + off, size - off);
    if (n < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      if (err == EAGAIN || err == EWOULDBLOCK || err == ENOBUFS) {
        waitWritable(err);
        continue;
      }
      throwWriteError(err, is_socket_ ? "send" : "write");
    }
    off += static_cast<std::size_t>(n);
  }
}

namespace {
struct canfd_frame toFd(const struct can_frame& f) {
  struct canfd_frame out;
  std::memset(&out, 0, sizeof out);
  out.can_id = f.can_id;
  out.len = std::min<std::uint8_t>(f.len, CAN_MAX_DLEN);
  std::memcpy(out.data, f.data, out.len);
  return out;
}
}  // namespace

IoStatus FrameIo::readFdFrame(struct canfd_frame& frame, double& rx_time_s, double timeout_s) {
  struct can_frame classic;
  const IoStatus st = readFrame(classic, rx_time_s, timeout_s);
  if (st == IoStatus::kFrame) frame = toFd(classic);
  return st;
}

void FrameIo::writeFdFrames(const struct canfd_frame* frames, std::size_t count) {
  std::vector<struct can_frame> classic(count);
  for (std::size_t i = 0; i < count; ++i) {
    if (frames[i].len > CAN_MAX_DLEN) {
      throw HalError(HalErrorKind::kConfig, describe() + ": a " + std::to_string(frames[i].len) +
                                                "-byte CAN FD frame cannot travel on this classic CAN transport");
    }
    std::memset(&classic[i], 0, sizeof classic[i]);
    classic[i].can_id = frames[i].can_id;
    classic[i].len = frames[i].len;
    std::memcpy(classic[i].data, frames[i].data, frames[i].len);
  }
  writeFrames(classic.data(), count);
}

void FdFrameIo::enableCanFd() {
  if (is_socket_ && record_oriented_) {
    int domain = 0;
    socklen_t len = sizeof domain;
    if (api_.getsockopt(fd_, SOL_SOCKET, SO_DOMAIN, &domain, &len) == 0 && domain == AF_CAN) {
      const int on = 1;
      if (api_.setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0) {
        throwErrno(HalErrorKind::kSystem, "setsockopt(CAN_RAW_FD_FRAMES)", description_, errno);
      }
    }
  }
  fd_mode_ = true;
}

void FdFrameIo::writeFdFrames(const struct canfd_frame* frames, std::size_t count) {
  if (!fd_mode_) {
    FrameIo::writeFdFrames(frames, count);
    return;
  }
  if (!record_oriented_) {
    writeBytes(reinterpret_cast<const unsigned char*>(frames), count * CANFD_MTU);
    return;
  }
  // One datagram per frame; classic-sized ones as classic records, as CAN_RAW expects them.
  for (std::size_t i = 0; i < count; ++i) {
    writeBytes(reinterpret_cast<const unsigned char*>(&frames[i]), frames[i].len > CAN_MAX_DLEN ? CANFD_MTU : CAN_MTU);
  }
}

void FdFrameIo::writeFrame(const struct can_frame& frame) {
  if (fd_mode_) {
    const struct canfd_frame f = toFd(frame);
    writeFdFrames(&f, 1);
    return;
  }
  writeBytes(reinterpret_cast<const unsigned char*>(&frame), CAN_MTU);
}

void FdFrameIo::writeFrames(const struct can_frame* frames, std::size_t count) {
  if (fd_mode_) {
    std::vector<struct canfd_frame> fd_frames(count);
    for (std::size_t i = 0; i < count; ++i) fd_frames[i] = toFd(frames[i]);
    writeFdFrames(fd_frames.data(), count);
    return;
  }
  if (!record_oriented_) {
    writeBytes(reinterpret_cast<const unsigned char*>(frames), count * CAN_MTU);
    return;
  }
  constexpr std::size_t kBatch = 16;
  std::size_t done = 0;
  while (done < count) {
    if (interrupted_) throw HalError(HalErrorKind::kConnection, "write to " + description_ + ": interrupted");
    struct iovec iov[kBatch];
    struct mmsghdr msgs[kBatch];
    const std::size_t n = std::min(kBatch, count - done);
    std::memset(msgs, 0, sizeof msgs);
    for (std::size_t i = 0; i < n; ++i) {
      iov[i].iov_base = const_cast<struct can_frame*>(&frames[done + i]);
      iov[i].iov_len = CAN_MTU;
      msgs[i].msg_hdr.msg_iov = &iov[i];
      msgs[i].msg_hdr.msg_iovlen = 1;
    }
    const int sent = api_.sendmmsg(fd_, msgs, static_cast<unsigned>(n), MSG_NOSIGNAL);
    if (sent < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      if (err == EAGAIN || err == EWOULDBLOCK || err == ENOBUFS) {
        waitWritable(err);
        continue;
      }
      throwWriteError(err, "sendmmsg");
    }
    done += static_cast<std::size_t>(sent);
  }
}

std::vector<struct can_filter> nativeCanFilters() {
  // Only standard-ID data frames 0x100..0x107 pass (EFF and RTR bits are part of the match).
  return {{kFilterId, kFilterMask | CAN_EFF_FLAG | CAN_RTR_FLAG}};
}

std::unique_ptr<FdFrameIo> openSocketCan(const std::string& interface, SocketApi& api,
                                         const std::vector<struct can_filter>& filters) {
  const std::string what = "CAN interface '" + interface + "'";
  checkCanInterface(interface);
  const int fd = api.socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) {
    const int err = errno;
    std::string msg = "socket(PF_CAN, SOCK_RAW, CAN_RAW) for " + what + ": " + std::strerror(err);
    if (err == EAFNOSUPPORT) msg += " (this kernel has no CAN support; use an SLCAN adapter or replay a candump log)";
    throw HalError(HalErrorKind::kSystem, msg);
  }
  auto fail = [&](const std::string& call) {
    const int err = errno;
    api.close(fd);
    throwErrno(HalErrorKind::kSystem, call, what, err);
  };
  struct ifreq ifr;
  std::memset(&ifr, 0, sizeof ifr);
  std::memcpy(ifr.ifr_name, interface.c_str(), interface.size());
  if (api.ioctl(fd, SIOCGIFINDEX, &ifr) < 0) fail("ioctl(SIOCGIFINDEX)");
  if (filters.empty() || filters.size() > CAN_RAW_FILTER_MAX) {
    api.close(fd);
    throw HalError(HalErrorKind::kConfig, std::to_string(filters.size()) + " receive filters for " + what +
                                              ", allowed 1 to " + std::to_string(CAN_RAW_FILTER_MAX));
  }
  if (api.setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                     static_cast<socklen_t>(filters.size() * sizeof(struct can_filter))) < 0)
    fail("setsockopt(CAN_RAW_FILTER)");
  const can_err_mask_t err_mask = CAN_ERR_MASK;
  if (api.setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0)
    fail("setsockopt(CAN_RAW_ERR_FILTER)");
  const int on = 1;
  if (api.setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) < 0) fail("setsockopt(SO_TIMESTAMP)");
  struct sockaddr_can addr;
  std::memset(&addr, 0, sizeof addr);
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (api.bind(fd, reinterpret_cast<const struct sockaddr*>(&addr), sizeof addr) < 0) fail("bind");
  return std::make_unique<FdFrameIo>(fd, "SocketCAN " + interface, api);
}

}  // namespace nf::hal::can
