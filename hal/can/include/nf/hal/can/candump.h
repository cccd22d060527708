#pragma once
// candump log files, the format of can-utils' `candump -l` / `-L` and python-can's LogReader:
//   (1700000000.123456) can0 123#DEADBEEF
// one frame per line: receive time (seconds.microseconds), interface, ID (3 hex digits standard,
// 8 extended; error frames 8 digits with CAN_ERR_FLAG), '#', data as hex pairs ("R" for a remote
// frame, optionally followed by its DLC digit). Record a trial's bus traffic, replay it as an IMU
// source. docs/can-imu-protocol.md §9.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <memory>
#include <string>

#include "nf/hal/can/frame_io.h"

namespace nf::hal::can {

/// One log line (no newline), e.g. "(1700000000.123456) can0 101#0102030405060708".
std::string formatCandumpLine(const struct can_frame& frame, double time_s, const std::string& interface);
/// Parses a line; on failure returns false with `error` naming the field and position.
bool parseCandumpLine(const std::string& line, struct can_frame& frame, double& time_s, std::string& interface,
                      std::string& error);

/// Appends frames to a candump log (flushed at destruction / flush()).
class CandumpWriter {
 public:
  /// Throws HalError kSystem naming the path if it cannot be created.
  explicit CandumpWriter(const std::string& path, std::string interface = "can0");
  void write(const struct can_frame& frame, double time_s);
  void flush();
  std::uint64_t frames() const { return frames_; }

 private:
  std::string path_;
  std::string interface_;
  std::ofstream out_;
  std::uint64_t frames_ = 0;
};

/// The longest candump line read: a classic frame's line is under 60 bytes, a line with a long
/// interface name under 100; a file without newlines (/dev/zero behind a FIFO, a binary file)
/// would otherwise be read into memory whole.
inline constexpr std::size_t kMaxCandumpLineBytes = 4096;

/// Replays a candump log as a frame source: readFrame returns the logged frames with their logged
/// times, then kEndOfStream. A malformed line, or one longer than kMaxCandumpLineBytes, throws
/// HalError kProtocol "<path>:<line>: <reason>". writeFrame is refused (kConfig).
///
/// `path` is a regular file within nf::input's data-file limit, a FIFO, or `-` for standard input
/// (a pipe from `candump -L` or another program); a device node, a directory or a socket is
/// refused with HalError kConfig before anything is read (docs/input-files.md). A file is read as
/// fast as it is asked for. A FIFO or a pipe is waited on for at most readFrame's timeout: a writer
/// that goes silent (or has not opened the FIFO yet) gives kTimeout, as a silent bus does, and a
/// line it left half written is kept for the next call; the end is the writer closing its end.
class CandumpReplayIo : public FrameIo {
 public:
  explicit CandumpReplayIo(const std::string& path);
  ~CandumpReplayIo() override;
  CandumpReplayIo(const CandumpReplayIo&) = delete;
  CandumpReplayIo& operator=(const CandumpReplayIo&) = delete;
  IoStatus readFrame(struct can_frame& frame, double& rx_time_s, double timeout_s) override;
  void writeFrame(const struct can_frame& frame) override;
  /// A blocked or later readFrame returns kEndOfStream (another thread may call it).
  void interrupt() override { interrupted_ = true; }
  std::string describe() const override { return "candump log " + (path_ == "-" ? std::string("stdin") : path_); }

 private:
  enum class Line { kLine, kTimeout, kEnd };
  // The next line (without its newline) within timeout_s (< 0: no limit); bounded by
  // kMaxCandumpLineBytes.
  Line readLine(std::string& line, double timeout_s);
  [[noreturn]] void refuseLongLine() const;

  std::string path_;
  int fd_ = -1;           // the log, or 0 for `-`
  bool owns_fd_ = false;  // not standard input
  std::string buffer_;    // read ahead; what is before begin_ is consumed
  std::size_t begin_ = 0;
  bool at_end_ = false;  // read() gave 0: the file or the writer's end is closed
  std::atomic<bool> interrupted_{false};
  std::uint64_t line_no_ = 0;
};

/// A FrameIo that writes every frame it sends to a candump log (a write-only "bus"; the simulated
/// IMU recording a trial without a consumer). readFrame is refused (kConfig).
class CandumpSinkIo : public FrameIo {
 public:
  explicit CandumpSinkIo(const std::string& path, std::string interface = "can0");
  IoStatus readFrame(struct can_frame& frame, double& rx_time_s, double timeout_s) override;
  /// Stamped with the wall clock, or with the time given to setFrameTime (deterministic logs).
  void writeFrame(const struct can_frame& frame) override;
  std::string describe() const override { return "candump log " + path_; }
  void setFrameTime(double time_s) { time_s_ = time_s; }  ///< time for the following frames
  CandumpWriter& writer() { return writer_; }

 private:
  std::string path_;
  CandumpWriter writer_;
  double time_s_ = -1.0;  // < 0: use the wall clock
};

/// Tees every frame read through `inner` into a candump log: records a trial's bus traffic.
class RecordingFrameIo : public FrameIo {
 public:
  RecordingFrameIo(FrameIo& inner, const std::string& path, std::string interface = "can0");
  IoStatus readFrame(struct can_frame& frame, double& rx_time_s, double timeout_s) override;
  void writeFrame(const struct can_frame& frame) override { inner_.writeFrame(frame); }
  void interrupt() override { inner_.interrupt(); }
  std::string describe() const override { return inner_.describe() + " (recording)"; }
  std::uint64_t badInput() const override { return inner_.badInput(); }
  CandumpWriter& writer() { return writer_; }

 private:
  FrameIo& inner_;
  CandumpWriter writer_;
};

}  // namespace nf::hal::can
