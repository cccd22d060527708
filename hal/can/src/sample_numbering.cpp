#include "nf/hal/can/sample_numbering.h"

#include <utility>

namespace nf::hal::can {

namespace {
std::uint64_t maskOf(unsigned bits) {
  return bits >= 64 ? ~0ull : (1ull << bits) - 1;
}
}  // namespace

SampleNumbering::SampleNumbering(unsigned sample_bits, unsigned status_bits, double rate_hz, bool restamp)
    : sample_mask_(maskOf(sample_bits)),
      status_bits_(status_bits),
      absolute_(status_bits > sample_bits),
      rate_hz_(rate_hz),
      restamp_(restamp) {}

std::int64_t SampleNumbering::step(std::uint64_t from, std::uint64_t counter) const {
  const std::uint64_t forward = (counter - from) & sample_mask_;
  if (sample_mask_ == ~0ull) return static_cast<std::int64_t>(forward);
  const std::uint64_t half = (sample_mask_ >> 1) + 1;
  return forward < half ? static_cast<std::int64_t>(forward) : -static_cast<std::int64_t>(sample_mask_ - forward + 1);
}

std::uint64_t SampleNumbering::nearestWithStatusLow(std::uint64_t ref, std::uint64_t low) const {
  // The status counter unwrapped past its own width against our numbering.
  if (status_bits_ >= 64) return low;
  const std::uint64_t span = 1ull << status_bits_;
  std::uint64_t n = (ref & ~(span - 1)) | (low & (span - 1));
  if (n > ref && n - ref > span / 2 && n >= span) n -= span;
  if (n < ref && ref - n > span / 2) n += span;
  return n;
}

SampleNumbering::First SampleNumbering::begin(std::uint64_t counter) {
  First f;
  const std::uint64_t named = early_status_ ? nearestWithStatusLow(rejoin_from_.value_or(0), *early_status_) : 0;
  const std::int64_t after_named = early_status_ ? step(named, counter) : 0;
  if (early_status_ && (after_named >= 0 || named >= static_cast<std::uint64_t>(-after_named))) {
    // The status came first: this sample follows the one it names. Unless that numbers it before
    // sample 0 (the number wrapped to 2^64 - n, and the epoch's delivery with it): such a status
    // is not believed for it, the sample is numbered as without one, and the next status says.
    f.seq = named + static_cast<std::uint64_t>(after_named);
    numbered_ = true;
  } else if (rejoin_from_) {
    // After a bus-off: the first number at or after the delivery point with this counter, right
    // for an outage shorter than one counter period; the next status frame says.
    f.seq = *rejoin_from_ + ((counter - *rejoin_from_) & sample_mask_);
  } else {
    f.seq = counter;
  }
  early_status_.reset();
  rejoined_ = rejoin_from_.has_value() && !numbered_;
  f.next = rejoin_from_ && *rejoin_from_ <= f.seq ? *rejoin_from_ : f.seq;
  rejoin_from_.reset();
  return f;
}

std::optional<std::uint64_t> SampleNumbering::status(bool started, std::uint64_t newest, std::uint64_t counter,
                                                     ImuIntegrity& in) {
  if (!absolute_) return std::nullopt;
  if (!started) {
    early_status_ = counter;
    return std::nullopt;
  }
  // The sample the status follows, in our numbering: its sample counter is the status's low bits.
  const std::int64_t delta = step(newest, counter);
  if (delta < 0 && newest < static_cast<std::uint64_t>(-delta)) return std::nullopt;  // before our first
  const std::uint64_t ours = newest + static_cast<std::uint64_t>(delta);
  const std::uint64_t theirs = nearestWithStatusLow(ours, counter);
  if (theirs == ours) {
    numbered_ = true;
    rejoined_ = false;
    return std::nullopt;
  }
  if (numbered_) {
    // A confirmed numbering that the IMU now contradicts: it restarted (its counter went back) or
    // was renumbered. The status is the new truth, a new epoch from here.
    ++epoch_;
    ++in.resyncs;
  }
  // After a bus-off the guess took the shortest outage; the status shows whole periods more were
  // lost with the bus.
  if (rejoined_ && theirs > ours) in.dropped_samples += theirs - ours;
  const std::uint64_t shift = theirs - ours;
  shiftQueued(shift);
  numbered_ = true;
  rejoined_ = false;
  return shift;
}

void SampleNumbering::shiftQueued(std::uint64_t shift) {
  // Samples queued in an earlier epoch, or confirmed already, keep their numbers.
  for (Queued& q : queue_) {
    if (q.epoch != epoch_ || !q.sample.seq_provisional) continue;
    q.sample.seq += shift;
    if (restamp_) q.sample.t = static_cast<double>(q.sample.seq + 1) / rate_hz_;
    q.sample.seq_provisional = false;
  }
}

void SampleNumbering::restart(ImuIntegrity& in) {
  numbered_ = false;
  rejoined_ = false;
  early_status_.reset();
  rejoin_from_.reset();
  ++epoch_;
  ++in.resyncs;
}

void SampleNumbering::busOff(std::optional<std::uint64_t> next, ImuIntegrity& in) {
  // A second bus-off before any sample keeps the delivery point of the first.
  const std::optional<std::uint64_t> from = next ? next : rejoin_from_;
  restart(in);
  rejoin_from_ = from;
}

void SampleNumbering::push(est::ImuSample sample) {
  sample.seq_provisional = absolute_ && !numbered_;
  queue_.push_back({std::move(sample), epoch_});
}

std::optional<est::ImuSample> SampleNumbering::pop(ImuIntegrity& in) {
  if (queue_.empty()) return std::nullopt;
  est::ImuSample s = queue_.front().sample;
  queue_.pop_front();
  if (s.seq_provisional) ++in.provisional_samples;
  return s;
}

}  // namespace nf::hal::can
