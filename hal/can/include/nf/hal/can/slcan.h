#pragma once
// SLCAN (the Lawicel CAN232/CANUSB ASCII protocol) over a serial device or TCP: many USB-CAN
// adapters speak it, and it needs no kernel CAN. Lines end in '\r'; an adapter acknowledges a
// command with '\r' and refuses it with BEL ('\a'). Frames: "tIIILDD..", "TIIIIIIIILDD..",
// "rIIIL", "RIIIIIIIIL" (hex, L = DLC 0-8). Setup: "C" close, "S0".."S8" bitrate, "O" open.
// See docs/can-imu-protocol.md §8.
#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <utility>

#include "nf/hal/can/frame_io.h"
#include "nf/hal/device_url.h"  // kSlcanBitrates, kDefaultSlcanBitrate, SlcanPort

namespace nf::hal::can {

inline constexpr char kSlcanOk = '\r';
inline constexpr char kSlcanError = '\a';
inline constexpr std::size_t kSlcanMaxLine = 32;  ///< longest valid line: "T" + 8 + 1 + 16 + 4 (timestamp)

/// The SLCAN line for `frame` (no terminator). Error frames cannot be expressed: HalError kConfig.
std::string formatSlcanFrame(const struct can_frame& frame);
/// Parses a received frame line (no terminator; an optional 4-hex-digit timestamp after the data is
/// accepted and ignored). On failure returns false and sets `error` to a one-line reason naming the
/// position and field, e.g. "bad hex digit 'G' at position 2 (ID)".
bool parseSlcanFrame(const std::string& line, struct can_frame& frame, std::string& error);

enum class SlcanRole {
  kHost,     ///< we drive an adapter: send C / Sn / O, expect '\r' or BEL back
  kAdapter,  ///< we are the adapter (the simulated IMU behind a virtual USB-CAN dongle): answer
             ///< the host's commands, forward frames only while the host has the channel open
};

struct SlcanOptions {
  SlcanRole role = SlcanRole::kHost;
  int bitrate = kDefaultSlcanBitrate;  ///< CAN bitrate (host role sends the matching "Sn")
  int tty_baud = 115200;               ///< serial line speed (devices only)
};

/// Threading: one thread at a time may call readFrame/writeFrame (in the adapter role writeFrame
/// also reads the host's commands); interrupt() may be called from any thread.
class SlcanFrameIo : public FrameIo {
 public:
  /// Over an open byte-stream fd (tty, TCP socket, pty, socketpair); takes ownership. Host role
  /// sends the setup commands at once.
  SlcanFrameIo(int fd, std::string description, const SlcanOptions& options, SocketApi& api = SocketApi::system());
  ~SlcanFrameIo() override;

  IoStatus readFrame(struct can_frame& frame, double& rx_time_s, double timeout_s) override;
  void writeFrame(const struct can_frame& frame) override;
  void interrupt() override;
  std::string describe() const override { return description_; }

  std::uint64_t badLines() const { return bad_lines_; }
  std::uint64_t badInput() const override { return bad_lines_; }
  const std::string& lastBadLine() const { return last_bad_line_; }  ///< reason for the last one
  std::uint64_t adapterErrors() const { return adapter_errors_; }    ///< BELs not tied to a command
  bool channelOpen() const { return open_; }

 private:
  void sendLine(const std::string& line);
  bool pump(double timeout_s, bool wait_forever);  // read once (waiting up to timeout); false on EOF
  void handleLine(const std::string& line, char terminator);
  void sendRaw(const std::string& bytes);
  void answer(const std::string& reply) { sendLine(reply); }
  void refuse() { sendRaw(std::string(1, kSlcanError)); }  // Lawicel: a bare BEL, no '\r'

  int fd_;
  std::string description_;
  SlcanOptions options_;
  SocketApi& api_;
  std::atomic<bool> interrupted_{false};
  bool eof_ = false;
  bool is_socket_ = false;  // send(MSG_NOSIGNAL) instead of write: a closed peer is an error, not SIGPIPE
  bool open_ = false;       // adapter role: the host has sent "O"
  std::string buffer_;
  bool discarding_ = false;  // inside an overlong line: drop up to its terminator
  std::deque<std::pair<struct can_frame, double>> frames_;
  std::deque<std::string> pending_commands_;  // host role: commands awaiting '\r' / BEL
  std::atomic<std::uint64_t> bad_lines_{0};   // read by integrity() from other threads
  std::uint64_t adapter_errors_ = 0;
  std::string last_bad_line_;
};

/// Opens `where` (SlcanPort syntax): "tcp://HOST:PORT" (connects) or a serial device path (raw 8N1 at
/// options.tty_baud). Throws HalError naming the URL and the failing call.
std::unique_ptr<SlcanFrameIo> openSlcan(const std::string& where, const SlcanOptions& options = {});

/// A loopback TCP listener for the adapter role (the simulated IMU serving a host) and for tests:
/// port 0 picks a free port.
class TcpListener {
 public:
  explicit TcpListener(const std::string& host = "127.0.0.1", int port = 0);
  ~TcpListener();
  TcpListener(const TcpListener&) = delete;
  TcpListener& operator=(const TcpListener&) = delete;
  int port() const { return port_; }
  /// The connected fd, or -1 after timeout_s. Throws HalError on failure.
  int accept(double timeout_s);

 private:
  int fd_ = -1;
  int port_ = 0;
};

}  // namespace nf::hal::can
