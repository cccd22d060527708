#pragma once
// Frame codec of the CAN IMU protocol (docs/can-imu-protocol.md): encode a sample into its six
// data frames and the status frame, decode any struct can_frame, and reassemble samples with the
// integrity counters of nf::hal::ImuIntegrity.
#include <linux/can.h>

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "nf/estimation/imu_sample.h"
#include "nf/hal/can/protocol.h"
#include "nf/hal/can/sample_numbering.h"
#include "nf/hal/imu_source.h"

namespace nf::hal::can {

/// CRC-8 SAE J1850 (protocol.h §6) over `size` bytes: init 0xFF, final XOR 0xFF applied.
std::uint8_t crc8J1850(const std::uint8_t* data, std::size_t size);
/// The CRC our frames carry: over the 11-bit ID (two bytes, high first) and payload bytes 0..6.
std::uint8_t frameCrc(std::uint32_t id, const std::uint8_t* payload);

enum class FrameKind { kData, kStatus };
enum class DecodeError {
  kNone,
  kErrorFrame,  ///< CAN_ERR_FLAG set
  kUnknownId,   ///< not one of ours (incl. extended and remote frames)
  kBadDlc,      ///< one of our IDs with a DLC other than 8
  kBadCrc,
};
const char* toString(DecodeError error);

/// One decoded frame. For kData: `index` 0..5 (dtheta x,y,z, dv x,y,z), `raw` the int32 value,
/// `counter16` the sample counter. For kStatus: `status` filled, `counter32` its counter.
struct DecodedFrame {
  FrameKind kind = FrameKind::kData;
  std::uint32_t id = 0;
  unsigned index = 0;
  std::int32_t raw = 0;
  std::uint16_t counter16 = 0;
  std::uint8_t rolling = 0;
  ImuStatusReport status;
};

/// Decodes any frame: never reads outside the struct, whatever `len` says. Returns kNone and
/// fills `out`, or the reason the frame was rejected.
DecodeError decodeFrame(const struct can_frame& frame, DecodedFrame& out);

/// Build one data frame / status frame (the rolling counter is the caller's).
struct can_frame makeDataFrame(unsigned index, std::int32_t raw, std::uint16_t counter16, std::uint8_t rolling);
struct can_frame makeStatusFrame(const ImuStatusReport& status, std::uint8_t rolling);

/// The IMU side: quantises increments to the protocol LSBs and keeps the rolling counter per ID.
/// Like a real IMU's accumulator, the rounding residual is carried into the next sample, so the
/// sum of decoded increments stays within LSB/2 of the sum of true ones (no quantisation drift).
class SampleEncoder {
 public:
  /// The six data frames of `sample` (seq's low 16 bits as the counter). `saturated` gets the
  /// kBitGyroSaturated / kBitAccelSaturated flags if a value had to be clipped.
  std::array<struct can_frame, kFramesPerSample> encode(const est::ImuSample& sample,
                                                        std::uint16_t* saturated = nullptr);
  struct can_frame encodeStatus(const ImuStatusReport& status);

 private:
  std::array<double, kFramesPerSample> residual_{};
  std::array<std::uint8_t, kFramesPerSample + 1> rolling_{};
};

/// Counts a frame of an identifier the decoder does not know in unknown_frames, and the identifier
/// in unknown_ids (id with CAN_EFF_FLAG for a 29-bit one; remote frames by their id too).
void countUnknownFrame(ImuIntegrity& integrity, canid_t can_id);
/// "48000 unknown frames: 0x0CF02A80 (16000), 0x0CF02D80 (16000), 0x18FF1080 (16000)": the
/// identifiers as candump writes them (3 hex digits standard, 8 extended), most frequent first,
/// and "N more of other identifiers" past the slots kept. Empty without unknown frames.
std::string unknownFramesSummary(const ImuIntegrity& integrity);

/// What CanImuSource reads frames through: the native protocol's SampleAssembler, or a
/// ProfileDecoder for any IMU a profile describes (profile_codec.h).
class FrameDecoder {
 public:
  virtual ~FrameDecoder() = default;
  /// Feed one received frame with its receive time [s].
  virtual void push(const struct can_frame& frame, double rx_time_s) = 0;
  /// The next complete sample.
  virtual std::optional<est::ImuSample> pop() = 0;
  /// End of stream: deliver what is complete, count the rest.
  virtual void flush() = 0;
  virtual const ImuIntegrity& integrity() const = 0;
  virtual std::optional<ImuStatusReport> lastStatus() const = 0;
  /// Whether the protocol has CAN FD frames: the source then reads them with readFdFrame.
  virtual bool needsCanFd() const { return false; }
  /// A CAN FD frame; the default passes one of at most 8 bytes on as a classic frame and ignores
  /// longer ones (a classic protocol has no such frame).
  virtual void pushFd(const struct canfd_frame& frame, double rx_time_s);
};

/// Receive side: turns decoded frames into complete samples in sample-counter order.
///
/// Counting rules (docs/can-imu-protocol.md §7): the 16-bit counter is unwrapped to 64 bits
/// against the newest counter seen. A sample is delivered when its six frames are in. Samples that
/// complete out of counter order are held (up to `reorder_depth` complete samples ahead) and
/// delivered in order, each counted once in out_of_order_samples. A counter never seen by the time
/// delivery passes it counts as dropped; one with some but not all frames as incomplete. A frame
/// for a (sample, index) already received, or for a sample already delivered, marks that sample
/// duplicated (once). Frames rejected by decodeFrame count as crc_errors / bad_dlc /
/// error_frames / unknown_frames; a rolling counter that is neither last+1 nor a repeat of last
/// counts in rolling_counter_errors. 48 consecutive frames (8 samples) more than 64 samples behind
/// the delivery point are an IMU restart: those 8 count as out of order, and the receiver
/// resynchronises on the new counter (delivered seq then starts again from it).
///
/// Absolute numbers (§7 "Absolute sample numbers"): the status frame's 32-bit counter fixes which
/// 65536-block the 16-bit counter is in. Until the first status frame of an epoch, samples are
/// delivered at once with a provisional number (seq_provisional, counted in provisional_samples);
/// the status frame then shifts the numbering by a multiple of 65536, from the samples not yet
/// popped on. A bus-off (error frame with CAN_ERR_BUSOFF or CAN_ERR_RESTARTED), an IMU restart or a
/// status counter that disagrees with the numbering starts a new epoch (counted in resyncs).
class SampleAssembler : public FrameDecoder {
 public:
  explicit SampleAssembler(double sample_rate, unsigned reorder_depth = 3);

  /// Feed one received frame with its receive time [s].
  void push(const struct can_frame& frame, double rx_time_s) override;
  /// The next complete sample (t = (seq+1)/rate, dt = 1/rate, as ImuSimulator stamps them).
  std::optional<est::ImuSample> pop() override;
  /// End of stream: deliver what is complete, count the rest as incomplete / dropped.
  void flush() override;

  const ImuIntegrity& integrity() const override { return integrity_; }
  std::optional<ImuStatusReport> lastStatus() const override { return last_status_; }
  double sampleRate() const { return rate_; }

 private:
  static constexpr std::size_t kWindow = 64;  // samples tracked around the delivery point
  // Consecutive frames more than kWindow samples behind that are taken as an IMU restart (§7).
  static constexpr unsigned kResyncFrames = 8 * kFramesPerSample;
  struct Slot {
    std::uint64_t seq = 0;
    bool used = false;
    std::uint8_t mask = 0;
    bool complete = false;
    bool delivered = false;
    bool dup_counted = false;
    bool late_counted = false;
    std::array<std::int32_t, kFramesPerSample> raw{};
    double rx_time = 0.0;
  };
  Slot& slot(std::uint64_t seq) { return slots_[seq % kWindow]; }
  void deliverUpTo(std::uint64_t end);  // advance next_ to `end`, delivering / counting
  void advance();
  bool deliverNext();  // deliver the sample at next_ if complete
  void giveUpNext();   // count the sample at next_ as dropped / incomplete and pass it
  void noteDuplicate(Slot& s);
  void resynchronise();
  void busOff();
  void onStatus(std::uint32_t counter32);
  void renumber(std::uint64_t shift);  // add `shift` (mod 2^64, a multiple of 65536) to every number held
  void recordTiming(double rx_time);

  double rate_;
  unsigned reorder_depth_;
  std::array<Slot, kWindow> slots_{};
  bool started_ = false;
  std::uint64_t newest_ = 0;          // newest unwrapped counter seen
  std::uint64_t next_ = 0;            // next sample to deliver
  std::uint64_t complete_ahead_ = 0;  // complete samples waiting behind a gap
  std::optional<std::uint64_t> max_complete_;
  unsigned stale_run_ = 0;
  SampleNumbering numbering_;  // absolute numbers and the delivered samples (§7.1)
  std::array<int, kFramesPerSample + 1> last_rolling_;
  ImuIntegrity integrity_;
  std::optional<ImuStatusReport> last_status_;
  std::optional<double> last_rx_;
  double jitter_sum_sq_ = 0.0;
  std::uint64_t jitter_n_ = 0;
};

}  // namespace nf::hal::can
