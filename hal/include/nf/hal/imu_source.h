#pragma once
// A stream of timestamped IMU increments (docs/architecture.md "Hardware abstraction").
//
// Threading contract: read() blocks up to its timeout; call it from the bench's worker thread.
// integrity() and lastStatus() may be called from any thread (they return copies).
#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "nf/estimation/imu_sample.h"

namespace nf::hal {

/// Sample-integrity counters, as a trial reports them (issue "bench": drops, CRC failures, gaps,
/// timestamp jitter).
struct ImuIntegrity {
  std::uint64_t frames = 0;           ///< frames received with one of our IDs
  std::uint64_t samples = 0;          ///< complete samples delivered
  std::uint64_t dropped_samples = 0;  ///< gaps in the sample counter
  std::uint64_t duplicated_samples = 0;
  std::uint64_t out_of_order_samples = 0;
  std::uint64_t incomplete_samples = 0;  ///< a sample whose frames never all arrived
  std::uint64_t crc_errors = 0;
  std::uint64_t bad_dlc = 0;
  std::uint64_t rolling_counter_errors = 0;
  std::uint64_t error_frames = 0;    ///< CAN error frames (SocketCAN only)
  std::uint64_t unknown_frames = 0;  ///< other IDs on the bus
  /// Transport input that did not parse and was dropped: malformed or overlong SLCAN lines,
  /// wrong-size records on a record socket. Like crc_errors, a frame may have been lost with it.
  std::uint64_t bad_lines = 0;
  /// Samples handed out with a provisional number (before a status frame's full-width counter
  /// fixed the numbering: a receiver that joined mid-stream, or after a resynchronisation).
  std::uint64_t provisional_samples = 0;
  /// Times the receiver resynchronised its numbering: an IMU restart (stale counters, or the status
  /// counter going backwards), a bus-off, a status counter that disagreed with the data frames'.
  std::uint64_t resyncs = 0;
  /// Samples refused because a channel decoded to a value that is not finite (a float signal's
  /// NaN or infinity, or a scale that overflows): never delivered.
  std::uint64_t bad_values = 0;
  /// Samples refused because their frames disagreed on the sample counter, or their frames' order
  /// showed a sample boundary crossed: frames of two samples that would have been delivered as one.
  std::uint64_t mixed_samples = 0;
  /// Gaps in a narrow sample counter that may hide whole counter periods: neither the receive times
  /// (missing, or too jittery to resolve a period) nor a wider status counter could tell.
  std::uint64_t counter_wrap_suspects = 0;
  /// The first identifiers of unknown_frames seen, with their counts (id with CAN_EFF_FLAG for a
  /// 29-bit one; count 0: slot unused); further identifiers are counted in unknown_frames only.
  struct UnknownId {
    std::uint32_t id = 0;
    std::uint64_t count = 0;
  };
  static constexpr std::size_t kUnknownIdSlots = 8;
  std::array<UnknownId, kUnknownIdSlots> unknown_ids{};
  double max_gap_s = 0.0;     ///< largest receive-time gap between samples
  double jitter_rms_s = 0.0;  ///< RMS of receive-time interval minus the nominal period
};

/// The IMU's status frame.
struct ImuStatusReport {
  double temperature_c = 0.0;
  std::uint16_t bit_flags = 0;  ///< built-in-test flags, see docs/can-imu-protocol.md
  std::uint32_t sample_counter = 0;
};

enum class ReadStatus { kSample, kTimeout, kEndOfStream };

class ImuSource {
 public:
  virtual ~ImuSource() = default;
  ImuSource() = default;
  ImuSource(const ImuSource&) = delete;
  ImuSource& operator=(const ImuSource&) = delete;

  /// The next complete sample, in IMU time (t from the sample counter, dt = 1/rate); seq is the
  /// IMU's sample counter, unwrapped. table_angle is left 0: the bench puts the turntable's angle on
  /// the sample. Throws HalError on a transport failure.
  virtual ReadStatus read(est::ImuSample& sample, double timeout_s) = 0;

  virtual ImuIntegrity integrity() const = 0;
  virtual std::optional<ImuStatusReport> lastStatus() const = 0;
  virtual double sampleRate() const = 0;
  virtual std::string identity() const = 0;
  /// The host's monotonic clock that read() stamps samples with (ImuSample::host_t) [s]; the bench
  /// stamps its status polls with it too, so that frames and polls share one time base. The
  /// default is CLOCK_MONOTONIC; the simulated rig's is the simulated lab's host clock.
  virtual double hostNow() const;
};

/// CLOCK_MONOTONIC [s].
double monotonicNow();

}  // namespace nf::hal
