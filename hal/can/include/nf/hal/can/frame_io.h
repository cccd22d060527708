#pragma once
// Frame I/O: read a struct can_frame with a timeout and a receive timestamp, write one (blocking).
// Implementations: FdFrameIo over any file descriptor carrying struct can_frame records (a
// SocketCAN raw socket, a socketpair in tests, a pipe), SlcanFrameIo (slcan.h), candump logs
// (candump.h). All system calls go through SocketApi so tests can fail them.
#include <linux/can.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/types.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace nf::hal::can {

enum class IoStatus { kFrame, kTimeout, kEndOfStream };

class FrameIo {
 public:
  virtual ~FrameIo() = default;
  FrameIo() = default;
  FrameIo(const FrameIo&) = delete;
  FrameIo& operator=(const FrameIo&) = delete;

  /// Waits up to timeout_s (< 0: forever) for one frame; rx_time_s is the receive time (kernel
  /// SO_TIMESTAMP where available, else the log's time or CLOCK_REALTIME). Throws HalError.
  virtual IoStatus readFrame(struct can_frame& frame, double& rx_time_s, double timeout_s) = 0;
  /// Writes one frame, blocking while the link is full (the back-pressure the simulated IMU uses).
  /// Throws HalError (kConnection once the peer is gone or interrupt() was called).
  virtual void writeFrame(const struct can_frame& frame) = 0;
  /// Writes `count` frames in order; transports that can batch them (one system call for a
  /// sample's frames, one wake-up of the reader) override it.
  virtual void writeFrames(const struct can_frame* frames, std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) writeFrame(frames[i]);
  }
  /// CAN FD frames (payloads up to 64 bytes). The defaults serve transports without FD: a classic
  /// frame read is returned as an FD frame; an FD frame of more than 8 bytes cannot be written
  /// (HalError kConfig), shorter ones go out as classic frames.
  virtual IoStatus readFdFrame(struct canfd_frame& frame, double& rx_time_s, double timeout_s);
  virtual void writeFdFrames(const struct canfd_frame* frames, std::size_t count);
  /// Makes blocked and later readFrame/writeFrame calls return (EOF / throw) from another thread.
  virtual void interrupt() {}
  virtual std::string describe() const = 0;
  /// Received input dropped because it did not parse (ImuIntegrity::bad_lines); any thread.
  virtual std::uint64_t badInput() const { return 0; }
};

/// The system calls of the fd transports: a seam for fault injection (docs/contributing.md §5). The
/// default implementation calls the OS; tests override single calls.
class SocketApi {
 public:
  virtual ~SocketApi() = default;
  virtual int socket(int domain, int type, int protocol);
  virtual int bind(int fd, const struct sockaddr* addr, socklen_t len);
  virtual int ioctl(int fd, unsigned long request, void* arg);
  virtual int setsockopt(int fd, int level, int name, const void* value, socklen_t len);
  virtual int getsockopt(int fd, int level, int name, void* value, socklen_t* len);
  virtual ssize_t recvmsg(int fd, struct msghdr* msg, int flags);
  virtual ssize_t send(int fd, const void* buf, std::size_t count, int flags);
  virtual int sendmmsg(int fd, struct mmsghdr* msgs, unsigned int n, int flags);
  virtual ssize_t read(int fd, void* buf, std::size_t count);
  virtual ssize_t write(int fd, const void* buf, std::size_t count);
  virtual int poll(struct pollfd* fds, nfds_t n, int timeout_ms);
  virtual int shutdown(int fd, int how);
  virtual int close(int fd);
  /// The process-wide pass-through instance.
  static SocketApi& system();
};

/// struct can_frame records over a file descriptor. Always writes CAN_MTU bytes (a CAN_RAW socket
/// refuses anything else); reassembles records from short reads (stream fds, injected faults);
/// EAGAIN waits in poll, EINTR retries, read() == 0 is end of stream. Uses recvmsg with
/// SO_TIMESTAMP on sockets, read() on other fds. One reader thread and one writer thread may use
/// it at the same time (a SocketCAN socket that both receives and transmits).
class FdFrameIo : public FrameIo {
 public:
  /// Takes ownership of `fd` (closed in the destructor when `owns`).
  FdFrameIo(int fd, std::string description, SocketApi& api = SocketApi::system(), bool owns = true);
  ~FdFrameIo() override;

  IoStatus readFrame(struct can_frame& frame, double& rx_time_s, double timeout_s) override;
  void writeFrame(const struct can_frame& frame) override;
  /// Record sockets: sendmmsg, one record per frame; streams: one contiguous write.
  void writeFrames(const struct can_frame* frames, std::size_t count) override;
  /// CAN FD mode (both ends of a stream or pipe must be in it): every record on a stream or pipe
  /// is a struct canfd_frame (CANFD_MTU bytes), classic frames included; a record socket takes
  /// records of either size, and a SocketCAN socket gets CAN_RAW_FD_FRAMES. In this mode readFrame
  /// skips (and counts in badRecords) frames of more than 8 bytes. Throws HalError if the socket
  /// refuses FD.
  void enableCanFd();
  bool canFd() const { return fd_mode_; }
  IoStatus readFdFrame(struct canfd_frame& frame, double& rx_time_s, double timeout_s) override;
  void writeFdFrames(const struct canfd_frame* frames, std::size_t count) override;
  void interrupt() override;
  std::string describe() const override { return description_; }
  int fd() const { return fd_; }
  /// Records of the wrong size on a record-oriented socket (a short datagram, or one longer than
  /// CAN_MTU such as a CAN FD frame): discarded, counted here.
  std::uint64_t badRecords() const { return bad_records_; }
  std::uint64_t badInput() const override { return bad_records_; }

 private:
  int fd_;
  std::string description_;
  SocketApi& api_;
  bool owns_;
  bool is_socket_ = false;
  bool record_oriented_ = false;  // SOCK_SEQPACKET / SOCK_RAW / SOCK_DGRAM keep record boundaries
  std::atomic<std::uint64_t> bad_records_{0};
  std::atomic<bool> interrupted_{false};
  bool fd_mode_ = false;
  unsigned char partial_[CANFD_MTU];
  std::size_t have_ = 0;  // bytes of partial_ filled
  double partial_time_ = 0.0;
  // Stream sockets are read ahead in blocks: one system call then
  // serves up to kReadAheadBytes / CAN_MTU records, where reading record by record cost one each.
  static constexpr std::size_t kReadAheadBytes = 4096;
  IoStatus readStreamRecord(unsigned char* out, std::size_t size, double& rx_time_s, double timeout_s);
  // A whole record from a record socket or a non-socket fd: `size` in, the record's size out.
  IoStatus readRecord(unsigned char* out, std::size_t& size, double& rx_time_s, double timeout_s);
  unsigned char ahead_[kReadAheadBytes];
  std::size_t ahead_begin_ = 0;
  std::size_t ahead_end_ = 0;
  double ahead_time_ = 0.0;  // receive time of the block the next record comes from
  void writeBytes(const unsigned char* bytes, std::size_t size);
  [[noreturn]] void throwWriteError(int err, const char* call);
  void waitWritable(int err);
};

/// The native protocol's acceptance filter: standard-ID data frames 0x100..0x107 (protocol.h
/// kFilterId/kFilterMask; the EFF and RTR bits are part of the match).
std::vector<struct can_filter> nativeCanFilters();

/// Opens a SocketCAN raw socket on `interface` (e.g. "can0", "vcan0"): CAN_RAW_FILTER with
/// `filters` (at most CAN_RAW_FILTER_MAX; an IMU profile's from profileCanFilters), error frames
/// enabled (CAN_ERR_MASK), SO_TIMESTAMP, bound to the interface. Throws HalError naming the system
/// call and the interface; on a kernel without CAN (EAFNOSUPPORT) the message says so and points
/// to slcan / candump replay.
std::unique_ptr<FdFrameIo> openSocketCan(const std::string& interface, SocketApi& api = SocketApi::system(),
                                         const std::vector<struct can_filter>& filters = nativeCanFilters());

/// Wall clock (CLOCK_REALTIME) in seconds, the time base of SO_TIMESTAMP and candump logs.
double wallTimeNow();

}  // namespace nf::hal::can
