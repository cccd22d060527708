#pragma once
// Absolute sample numbers from a status counter wider than the sample counter
// (docs/can-imu-protocol.md §7.1), one piece shared by the native SampleAssembler and the
// profile-driven ProfileDecoder: the epoch's first number, the shift by whole counter periods a
// status frame calls for, the new epochs of an IMU restart and a bus-off, and the queue of
// delivered samples whose numbers a status may still correct.
#include <cstdint>
#include <deque>
#include <optional>

#include "nf/estimation/imu_sample.h"
#include "nf/hal/imu_source.h"

namespace nf::hal::can {

class SampleNumbering {
 public:
  /// `sample_bits`: the sample counter's width (1..64). `status_bits`: the status counter's width
  /// (0: no status counter); numbers are provisional until a status only when it is the wider.
  /// `restamp`: t = (seq + 1) / rate, so a renumbered sample gets a new time stamp too.
  SampleNumbering(unsigned sample_bits, unsigned status_bits, double rate_hz, bool restamp);

  /// Whether a status counter can correct the sample counter's period (status wider than sample).
  bool absolute() const { return absolute_; }
  /// Signed step from the number `from` to the sample counter `counter`, in [-2^(b-1), 2^(b-1)).
  std::int64_t step(std::uint64_t from, std::uint64_t counter) const;

  struct First {
    std::uint64_t seq = 0;   ///< the number of the epoch's first sample
    std::uint64_t next = 0;  ///< where delivery begins (before seq after a bus-off: the outage)
  };
  /// The first sample of an epoch, with sample counter `counter`.
  First begin(std::uint64_t counter);

  /// A status counter. `started`: whether this epoch has numbered a sample; `newest` the newest
  /// number then (the sample the status follows has the status's low bits). Returns the shift
  /// (mod 2^64, a multiple of the sample counter's period) the caller adds to every number it
  /// holds; the queued samples are shifted here. Counts resyncs and the dropped samples of an
  /// outage longer than one period.
  std::optional<std::uint64_t> status(bool started, std::uint64_t newest, std::uint64_t counter, ImuIntegrity& in);

  /// A new epoch: the IMU restarted (stale counters). Counts a resync.
  void restart(ImuIntegrity& in);
  /// A new epoch after a bus-off; `next` is the number delivery had reached, if any. Counts a resync.
  void busOff(std::optional<std::uint64_t> next, ImuIntegrity& in);

  /// Queue a delivered sample, marked provisional while the epoch has no confirmed numbering.
  void push(est::ImuSample sample);
  /// The next queued sample; counts provisional_samples.
  std::optional<est::ImuSample> pop(ImuIntegrity& in);

 private:
  std::uint64_t nearestWithStatusLow(std::uint64_t ref, std::uint64_t low) const;
  void shiftQueued(std::uint64_t shift);

  std::uint64_t sample_mask_;
  unsigned status_bits_;
  bool absolute_;
  double rate_hz_;
  bool restamp_;
  // Whether a status confirmed this epoch's numbers; a status heard before the epoch's first
  // sample; after a bus-off, the number delivery had reached and whether the epoch is still
  // numbered by the shortest-outage guess.
  bool numbered_ = false;
  std::optional<std::uint64_t> early_status_;
  std::optional<std::uint64_t> rejoin_from_;
  bool rejoined_ = false;
  std::uint64_t epoch_ = 0;
  struct Queued {
    est::ImuSample sample;
    std::uint64_t epoch = 0;
  };
  std::deque<Queued> queue_;
};

}  // namespace nf::hal::can
