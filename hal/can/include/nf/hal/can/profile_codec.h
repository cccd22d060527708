#pragma once
// The profile-driven codec (docs/imu-profiles.md): ProfileDecoder turns the frames of any IMU an
// ImuProfile describes into est::ImuSample with the integrity counters of nf::hal::ImuIntegrity;
// ProfileEncoder is the IMU side, for the simulated IMU speaking that profile.
#include <linux/can.h>

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "nf/estimation/imu_sample.h"
#include "nf/hal/can/codec.h"
#include "nf/hal/can/imu_profile.h"
#include "nf/hal/can/sample_numbering.h"
#include "nf/hal/imu_source.h"

namespace nf::hal::can {

/// Receive side. A sample is the profile's messages in turn; the closing message completes it.
///
/// Counting: frames of the sample's messages (and its status message) count in `frames`; any other
/// id in unknown_frames. A frame shorter than its message's DLC counts in bad_dlc, and with
/// "integrity": "nfbench" a CRC mismatch in crc_errors (both dropped) and a rolling counter that is
/// neither last+1 nor a repeat in rolling_counter_errors. With a sample counter (unwrapped against
/// the newest one seen, a step of -2^(bits-1)..2^(bits-1)-1): a sample whose counter skips ahead of
/// the next expected one counts the gap as dropped; a sample begun but not completed (a message of
/// it repeated without a counter to show it is the same frame, or missing when the closing one
/// arrives, or a counter change in mid-sample) counts as incomplete; a frame repeated with the same
/// counter is a retransmission and marks its sample duplicated (once); a sample that completes
/// after a later one is held and delivered in order (out of order) while at most reorder_depth
/// complete samples wait behind it; one behind the delivery point counts as duplicated (delivered
/// already) or out of order (given up), and is not delivered; 8 complete samples in a row more than
/// 64 behind mean the IMU restarted, and the decoder resynchronises on the new counter. Without a
/// counter the samples are numbered as they complete and only incomplete ones can be told apart.
///
/// A counter narrower than the outages it must bridge is reconciled with the receive times: the
/// samples elapsed since the newest one, round((t_rx - t_rx_newest) * rate), choose among the
/// candidates the counter allows (its step plus whole periods), once 32 consecutive receive
/// intervals have shown the receive clock following the sample rate (their mean within 10 % of
/// 1/rate) and the jitter they show leaves one candidate within half a period. Where the receive
/// times cannot tell (no times, a clock that does not follow, too much jitter) and no wider status
/// counter numbers the samples, a gap counts in counter_wrap_suspects.
///
/// A frame repeated within its sample without a counter is a retransmission when its bytes are the
/// same and it came within half a sample period (or without receive times); a counter that differs
/// between the frames of one sample where the frame order alone would not show a boundary counts in
/// mixed_samples; a channel that decodes to a value that is not finite makes its sample bad
/// (bad_values). Neither is delivered.
///
/// A status.sample_counter wider than the sample counter numbers the samples absolutely, as the
/// native SampleAssembler does and through the same SampleNumbering (docs/can-imu-protocol.md
/// §7.1): provisional numbers until the epoch's first status, then a shift by whole counter
/// periods; a bus-off (CAN_ERR_BUSOFF / CAN_ERR_RESTARTED), an IMU restart or a contradicting
/// status begins a new epoch (resyncs), and the outage of a bus-off is counted in whole.
class ProfileDecoder : public FrameDecoder {
 public:
  /// `profile` must outlive the decoder. Samples that complete out of counter order are held
  /// while at most `reorder_depth` complete samples wait behind a gap (as SampleAssembler).
  explicit ProfileDecoder(const ImuProfile& profile, unsigned reorder_depth = 3);

  void push(const struct can_frame& frame, double rx_time_s) override;
  /// CAN FD frames (payloads up to 64 bytes) the same way.
  void pushFd(const struct canfd_frame& frame, double rx_time_s) override;
  bool needsCanFd() const override { return profile_.needsCanFd(); }
  std::optional<est::ImuSample> pop() override;
  void flush() override;
  const ImuIntegrity& integrity() const override { return integrity_; }
  std::optional<ImuStatusReport> lastStatus() const override { return last_status_; }

 private:
  void pushPayload(canid_t id, const std::uint8_t* data, std::size_t len, double rx_time_s);
  // Updates last_status_ from the signals this frame carries; returns the status's sample counter
  // when the frame carries one.
  std::optional<std::uint32_t> decodeStatus(const std::uint8_t* data, std::size_t len);
  void applyStatus(std::uint32_t counter);
  void renumber(std::uint64_t shift);
  void forgetEpoch();  // an IMU restart or a bus-off: nothing of the old numbering is kept
  void busOff();
  void abandonPending();
  void closePending(double rx_time_s);
  std::uint64_t unwrap(std::uint64_t counter, double rx_time_s);
  // The step from newest_ the receive times call for, if they can tell (see the class comment).
  std::optional<std::int64_t> stepByReceiveTime(std::uint64_t forward, double rx_time_s) const;
  void noteInterval(double interval_s);  // a receive interval between consecutive counters
  void skipTo(std::uint64_t seq);        // count the gap before seq as dropped, expect seq next
  // A numbered sample at or after next_: delivered now, or held behind a gap.
  void place(std::uint64_t seq, bool complete, double rx_time_s);
  void drainHeld();                     // deliver the held samples that follow next_ without a gap
  void releaseAllHeld();                // give up every gap: end of stream, IMU restart
  void countBehind(std::uint64_t seq);  // a sample behind next_: duplicated or out of order
  bool wasDelivered(std::uint64_t seq) const;
  void deliver(std::uint64_t seq, const std::array<double, kProfileChannels>& value, double rx_time_s);

  struct Held {
    std::uint64_t seq = 0;
    bool complete = false;  // false: given up incomplete, holds its place
    std::array<double, kProfileChannels> value{};
    double rx = 0.0;
  };
  static constexpr std::size_t kRecent = 64;  // delivered samples remembered for duplicates

  const ImuProfile& profile_;
  unsigned reorder_depth_;
  std::uint32_t complete_mask_ = 0;
  std::uint64_t counter_mask_ = 0;
  double dt_ = 0.0;
  // The sample being received.
  std::uint32_t pending_mask_ = 0;
  std::optional<std::uint64_t> pending_counter_;
  bool pending_duplicate_ = false;    // a frame of it came twice
  bool pending_byte_repeat_ = false;  // a frame without a counter came again with the same bytes
  bool pending_bad_ = false;          // a channel decoded to a value that is not finite
  double pending_rx_ = 0.0;           // the receive time of its latest frame
  std::array<double, kProfileChannels> pending_value_{};
  // Each message's bytes and receive time in the sample being received, to tell a retransmission.
  std::array<std::array<std::uint8_t, CANFD_MAX_DLEN>, kMaxProfileMessages> pending_bytes_{};
  std::array<double, kMaxProfileMessages> pending_frame_rx_{};
  // Delivery.
  bool started_ = false;
  std::uint64_t newest_ = 0;                        // newest unwrapped counter seen
  std::uint64_t next_ = 0;                          // the next sample number expected
  std::vector<Held> held_;                          // by seq, all after next_
  std::array<std::uint64_t, kRecent> delivered_{};  // seq + 1 of the delivered sample in each slot
  std::array<std::uint64_t, kRecent> dup_counted_{};
  unsigned stale_run_ = 0;
  std::uint64_t unnumbered_abandoned_ = 0;  // incomplete samples whose counter never arrived
  std::optional<double> first_rx_;
  // The receive clock, as the intervals between consecutive counters show it.
  static constexpr std::size_t kClockWindow = 32;
  std::optional<double> newest_rx_;  // receive time of the newest numbered sample
  std::array<double, kClockWindow> intervals_{};
  std::size_t interval_count_ = 0;
  bool clock_tracks_ = false;    // the window's mean interval is within 10 % of 1/rate
  double clock_jitter_s_ = 0.0;  // the window's largest |interval - 1/rate|
  std::array<int, kMaxProfileMessages + 1> last_rolling_;
  std::optional<std::uint32_t> pending_status_;  // a status counter in the sample being received
  SampleNumbering numbering_;                    // absolute numbers and the delivered samples
  ImuIntegrity integrity_;
  std::optional<ImuStatusReport> last_status_;
  std::optional<double> last_rx_;
  double jitter_sum_sq_ = 0.0;
  std::uint64_t jitter_n_ = 0;
};

/// The IMU side: a sample's frames in the profile's message order, through the DBC. Like an
/// accumulating IMU (and SampleEncoder), each channel carries its quantisation residual into the
/// next sample, so the decoded increments sum to within one quantum of the true integral even
/// when the quantum is larger than the signal (a J1939 gyro's 1/128 deg/s against Earth rate).
class ProfileEncoder {
 public:
  explicit ProfileEncoder(const ImuProfile& profile);

  /// Frames of `sample` (count = profile.messages.size()); the status signals that ride in the
  /// sample's messages carry `status`.
  std::size_t encode(const est::ImuSample& sample, const ImuStatusReport& status, struct canfd_frame* out);
  /// The status message when it is a message of its own (nullopt otherwise); a multiplexed one
  /// sends its pages (those the profile's status signals are on) in turn, one per call.
  std::optional<struct canfd_frame> encodeStatus(const ImuStatusReport& status);
  /// Classic CAN copy of an encoded frame; HalError kConfig if its payload exceeds 8 bytes.
  static struct can_frame toClassic(const struct canfd_frame& frame);

 private:
  void begin(const dbc::Message& m, struct canfd_frame& f) const;
  // `page`: the multiplexor value of a multiplexed status message's frame (its signals of other
  // pages are left out).
  void putStatus(const ImuStatusReport& status, struct canfd_frame& f, std::optional<std::uint64_t> page) const;
  void seal(std::size_t rolling_index, struct canfd_frame& f);

  const ImuProfile& profile_;
  std::array<double, kProfileChannels> residual_{};
  std::array<std::uint8_t, kMaxProfileMessages + 1> rolling_{};
  std::vector<std::uint64_t> status_pages_;  // a multiplexed status message's pages, sent in turn
  std::size_t next_page_ = 0;
};

}  // namespace nf::hal::can
