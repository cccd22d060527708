#include "nf/hal/can/profile_codec.h"

#include <linux/can/error.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "nf/hal/can/protocol.h"
#include "nf/hal/hal_error.h"

namespace nf::hal::can {

namespace {
// A complete sample this far behind the delivery point, repeatedly, is an IMU that restarted
// (as SampleAssembler's rule, docs/can-imu-protocol.md §7).
constexpr std::uint64_t kStaleSamples = 64;
constexpr unsigned kResyncSamples = 8;
constexpr std::size_t kStatusRolling = kMaxProfileMessages;  // rolling-counter slot of a status message
}  // namespace

ProfileDecoder::ProfileDecoder(const ImuProfile& profile, unsigned reorder_depth)
    : profile_(profile),
      reorder_depth_(reorder_depth),
      complete_mask_((1u << profile.messages.size()) - 1u),
      counter_mask_(profile.hasCounter() ? (profile.counter_bits >= 64 ? ~0ull : (1ull << profile.counter_bits) - 1)
                                         : 0),
      dt_(1.0 / profile.sample_rate_hz),
      numbering_(profile.counter_bits, profile.hasCounter() ? profile.status_counter_bits : 0, profile.sample_rate_hz,
                 profile.timestamp == ProfileTimestamp::kCounter) {
  last_rolling_.fill(-1);
}

void ProfileDecoder::push(const struct can_frame& frame, double rx_time_s) {
  pushPayload(frame.can_id, frame.data, std::min<std::size_t>(frame.len, CAN_MAX_DLEN), rx_time_s);
}

void ProfileDecoder::pushFd(const struct canfd_frame& frame, double rx_time_s) {
  pushPayload(frame.can_id, frame.data, std::min<std::size_t>(frame.len, CANFD_MAX_DLEN), rx_time_s);
}

void ProfileDecoder::pushPayload(canid_t id, const std::uint8_t* data, std::size_t len, double rx_time_s) {
  if (id & CAN_ERR_FLAG) {
    ++integrity_.error_frames;
    // Off the bus, the controller lost an unknown number of frames, possibly more than the
    // sample counter can bridge (docs/can-imu-protocol.md §7.1).
    if (id & (CAN_ERR_BUSOFF | CAN_ERR_RESTARTED)) busOff();
    return;
  }
  if (id & CAN_RTR_FLAG) {
    countUnknownFrame(integrity_, id);
    return;
  }
  const bool extended = (id & CAN_EFF_FLAG) != 0;
  const std::uint32_t raw_id = extended ? (id & CAN_EFF_MASK) : (id & CAN_SFF_MASK);
  const int k = profile_.messageIndex(raw_id, extended);
  const ProfileStatus* status = profile_.status ? &*profile_.status : nullptr;
  const bool own_status =
      status && status->sample_message < 0 && status->message->id == raw_id && status->message->extended == extended;
  if (k < 0 && !own_status) {
    countUnknownFrame(integrity_, id);
    return;
  }
  ++integrity_.frames;
  const dbc::Message& m = k >= 0 ? *profile_.messages[static_cast<std::size_t>(k)].message : *status->message;
  if (len != m.dlc) {
    ++integrity_.bad_dlc;
    return;
  }
  if (profile_.integrity == ProfileIntegrity::kNfbench) {
    if (frameCrc(raw_id, data) != data[kCrcByte]) {
      ++integrity_.crc_errors;
      return;
    }
    const int rolling = data[kRollingByte] >> kRollingShift;
    int& last = last_rolling_[k >= 0 ? static_cast<std::size_t>(k) : kStatusRolling];
    if (last >= 0 && rolling != last && rolling != (last + 1) % kRollingModulo) ++integrity_.rolling_counter_errors;
    last = rolling;
  }
  if (own_status) {
    if (const auto counter = decodeStatus(data, len); counter && status->sample_counter) applyStatus(*counter);
    return;
  }

  const ProfileMessage& pm = profile_.messages[static_cast<std::size_t>(k)];
  const std::uint32_t bit = 1u << k;
  std::optional<std::uint64_t> counter;
  if (pm.counter) counter = pm.counter->extractRaw(data, len) & counter_mask_;
  const auto slot = static_cast<std::size_t>(k);
  const bool repeated = (pending_mask_ & bit) != 0;
  if (repeated && counter && pending_counter_ && *counter == *pending_counter_) {
    // The same frame again (its counter says so): a retransmission, counted once per sample.
    if (!pending_duplicate_) ++integrity_.duplicated_samples;
    pending_duplicate_ = true;
    return;
  }
  if (repeated && !counter) {
    // No counter in this frame: the same bytes again within half a sample period are the same
    // frame (a CAN retransmission comes at once); later, or other bytes, are the next sample's.
    // Without receive times the bytes alone decide, and the closing counter may still show that
    // a sample was skipped (closePending).
    const bool soon = rx_time_s - pending_frame_rx_[slot] < 0.5 * dt_;
    if (soon && std::memcmp(pending_bytes_[slot].data(), data, len) == 0) {
      pending_byte_repeat_ = true;
      return;
    }
  }
  const bool disagrees = counter && pending_counter_ && *counter != *pending_counter_;
  // Frames of two samples the order alone would have assembled into one: refused, and said.
  if (disagrees && !repeated) ++integrity_.mixed_samples;
  // A message seen twice, or a new counter, before the sample closed: the pending one is over.
  if (repeated || disagrees) abandonPending();
  if (counter) pending_counter_ = counter;
  for (std::size_t c = 0; c < kProfileChannels; ++c) {
    const ProfileChannel& ch = profile_.channels[c];
    if (ch.message == slot) {
      pending_value_[c] = ch.signal->decode(data, len) * ch.to_si;
      if (!std::isfinite(pending_value_[c])) pending_bad_ = true;
    }
  }
  std::memcpy(pending_bytes_[slot].data(), data, len);
  pending_frame_rx_[slot] = rx_time_s;
  pending_rx_ = rx_time_s;
  pending_mask_ |= bit;
  if (status && status->sample_message == k) {
    // It names the sample it rides in, which is numbered when it closes.
    if (const auto c = decodeStatus(data, len); c && status->sample_counter) pending_status_ = *c;
  }
  if (static_cast<std::size_t>(k) + 1 == profile_.messages.size()) {
    closePending(rx_time_s);
    if (pending_status_) applyStatus(*pending_status_);
    pending_status_.reset();
  }
}

std::optional<std::uint32_t> ProfileDecoder::decodeStatus(const std::uint8_t* data, std::size_t len) {
  const ProfileStatus& s = *profile_.status;
  const dbc::Message& m = *s.message;
  // A multiplexed status message carries some of its signals per frame: the others keep the value
  // their last frame gave (cantools and canmatrix decode only the frame's page as well).
  ImuStatusReport st = last_status_.value_or(ImuStatusReport{});
  std::optional<std::uint32_t> counter;
  if (s.temperature && m.isPresent(*s.temperature, data, len)) {
    const double t = s.temperature->decode(data, len);
    if (std::isfinite(t)) st.temperature_c = t;
  }
  if (s.sample_counter) {
    if (m.isPresent(*s.sample_counter, data, len)) {
      counter = static_cast<std::uint32_t>(s.sample_counter->extractRaw(data, len));
      st.sample_counter = *counter;
    }
  } else if (pending_counter_) {
    st.sample_counter = static_cast<std::uint32_t>(*pending_counter_);
    counter = st.sample_counter;
  }
  for (const ProfileFlag& f : s.flags) {
    if (!m.isPresent(*f.signal, data, len)) continue;
    const bool set = (f.signal->extractRaw(data, len) & f.mask) != 0;
    st.bit_flags = static_cast<std::uint16_t>(set ? (st.bit_flags | f.flag) : (st.bit_flags & ~f.flag));
  }
  last_status_ = st;
  return counter;
}

void ProfileDecoder::applyStatus(std::uint32_t counter) {
  if (const auto shift = numbering_.status(started_, newest_, counter, integrity_)) renumber(*shift);
}

void ProfileDecoder::renumber(std::uint64_t shift) {
  // A shift back (mod 2^64) past sample 0: after a bus-off the guess numbers the new epoch from the
  // delivery point on, and a status may put its first samples before it (found by
  // fuzz_profile_decoder: the delivery point then wrapped to 2^64 - n and flush never ended).
  const auto back = static_cast<std::int64_t>(shift) < 0 ? std::uint64_t{0} - shift : std::uint64_t{0};
  while (!held_.empty() && held_.front().seq < back) {
    if (held_.front().complete) ++integrity_.out_of_order_samples;  // numbered before sample 0: given up
    held_.erase(held_.begin());
  }
  for (Held& h : held_) h.seq += shift;
  newest_ = newest_ < back ? 0 : newest_ + shift;
  if (next_ < back) {
    // What the status numbers here is behind the old delivery point: resume at the epoch's own
    // samples, keeping every number below them as accounted for.
    next_ = held_.empty() ? newest_ + 1 : held_.front().seq;
  } else {
    next_ += shift;
  }
  // The memory of delivered samples is keyed by number modulo kRecent, which a shift by a period
  // shorter than kRecent would move: rebuild it.
  auto rekey = [shift](std::array<std::uint64_t, kRecent>& ring) {
    std::array<std::uint64_t, kRecent> moved{};
    for (const std::uint64_t v : ring) {
      if (v == 0) continue;
      const std::uint64_t seq = v - 1 + shift;
      moved[seq % kRecent] = seq + 1;
    }
    ring = moved;
  };
  rekey(delivered_);
  rekey(dup_counted_);
}

void ProfileDecoder::forgetEpoch() {
  held_.clear();
  delivered_ = {};
  dup_counted_ = {};
  last_rolling_.fill(-1);
  stale_run_ = 0;
  unnumbered_abandoned_ = 0;
  started_ = false;
}

void ProfileDecoder::busOff() {
  // What is complete is delivered; the rest was lost with the bus and counts as such.
  abandonPending();
  releaseAllHeld();
  const bool rejoin = started_ && profile_.hasCounter();
  const std::uint64_t from = next_;
  forgetEpoch();
  numbering_.busOff(rejoin ? std::optional<std::uint64_t>(from) : std::nullopt, integrity_);
}

std::uint64_t ProfileDecoder::unwrap(std::uint64_t counter, double rx_time_s) {
  if (!started_) {
    const SampleNumbering::First first = numbering_.begin(counter);
    started_ = true;
    newest_ = first.seq;
    newest_rx_ = rx_time_s;
    next_ = first.next;
    return first.seq;
  }
  const std::uint64_t modulus = counter_mask_ + 1;
  const std::uint64_t forward = (counter - newest_) & counter_mask_;
  std::int64_t seq = static_cast<std::int64_t>(newest_);
  // A wider status counter corrects whole periods itself (SampleNumbering); else the receive
  // times may tell how many the counter's step leaves out.
  const std::optional<std::int64_t> timed =
      numbering_.absolute() ? std::nullopt : stepByReceiveTime(forward, rx_time_s);
  if (timed) {
    seq += *timed;
    if (seq < 0) seq += static_cast<std::int64_t>(modulus);
  } else if (forward < modulus / 2) {
    seq += static_cast<std::int64_t>(forward);
    // Samples were lost, and nothing can say that whole periods were not lost with them.
    if (forward > 1 && !numbering_.absolute()) ++integrity_.counter_wrap_suspects;
  } else {
    seq -= static_cast<std::int64_t>(modulus - forward);
    if (seq < 0) seq += static_cast<std::int64_t>(modulus);  // a restart near 0 from a low count
  }
  const auto result = static_cast<std::uint64_t>(seq);
  if (result > newest_) {
    if (result == newest_ + 1 && newest_rx_) noteInterval(rx_time_s - *newest_rx_);
    newest_ = result;
    newest_rx_ = rx_time_s;
  }
  return result;
}

std::optional<std::int64_t> ProfileDecoder::stepByReceiveTime(std::uint64_t forward, double rx_time_s) const {
  if (!clock_tracks_ || !newest_rx_) return std::nullopt;
  const double period = static_cast<double>(counter_mask_) + 1.0;
  if (period > 0x1p52) return std::nullopt;  // wider than a double counts exactly: nothing to add
  const double rate = profile_.sample_rate_hz;
  const double elapsed = (rx_time_s - *newest_rx_) * rate;  // samples, by the receive clock
  // Two time stamps' jitter, and the IMU's clock against the host's (1000 ppm is generous).
  const double uncertainty = 2.0 * clock_jitter_s_ * rate + 1e-3 * std::abs(elapsed) + 0.5;
  const double f = static_cast<double>(forward);
  // A sample one period back is a late one (reordering); further back the time cannot mean.
  const double periods = std::max(-1.0, std::round((elapsed - f) / period));
  const double step = f + periods * period;
  // Another candidate fits the time about as well: the time cannot tell.
  if (std::abs(step - elapsed) + uncertainty >= period / 2) return std::nullopt;
  return static_cast<std::int64_t>(step);
}

void ProfileDecoder::noteInterval(double interval_s) {
  intervals_[interval_count_ % kClockWindow] = interval_s;
  ++interval_count_;
  if (interval_count_ < kClockWindow) return;
  double sum = 0.0, worst = 0.0;
  for (const double d : intervals_) {
    sum += d;
    worst = std::max(worst, std::abs(d - dt_));
  }
  const double mean = sum / static_cast<double>(kClockWindow);
  clock_tracks_ = std::isfinite(mean) && std::abs(mean - dt_) <= 0.1 * dt_;
  clock_jitter_s_ = worst;
}

void ProfileDecoder::skipTo(std::uint64_t seq) {
  if (seq > next_) {
    const std::uint64_t gap = seq - next_;
    // Samples abandoned before their counter was seen are in the gap, already counted incomplete.
    const std::uint64_t known = std::min<std::uint64_t>(gap, unnumbered_abandoned_);
    integrity_.dropped_samples += gap - known;
    next_ = seq;
  }
  unnumbered_abandoned_ = 0;
}

void ProfileDecoder::drainHeld() {
  // A renumbering by whole periods (mod 2^64) can leave a held sample behind the delivery point;
  // it cannot be delivered in order, and kept it would stall the loops that give up gaps.
  while (!held_.empty() && held_.front().seq < next_) {
    if (held_.front().complete) ++integrity_.out_of_order_samples;
    held_.erase(held_.begin());
  }
  while (!held_.empty() && held_.front().seq == next_) {
    const Held& h = held_.front();
    if (h.complete) deliver(h.seq, h.value, h.rx);
    ++next_;
    held_.erase(held_.begin());
  }
}

void ProfileDecoder::releaseAllHeld() {
  while (!held_.empty()) {
    skipTo(held_.front().seq);
    drainHeld();
  }
}

bool ProfileDecoder::wasDelivered(std::uint64_t seq) const {
  return delivered_[seq % kRecent] == seq + 1;
}

void ProfileDecoder::countBehind(std::uint64_t seq) {
  if (wasDelivered(seq)) {
    if (dup_counted_[seq % kRecent] != seq + 1) ++integrity_.duplicated_samples;
    dup_counted_[seq % kRecent] = seq + 1;
  } else {
    ++integrity_.out_of_order_samples;
  }
}

void ProfileDecoder::place(std::uint64_t seq, bool complete, double rx_time_s) {
  auto it = std::lower_bound(held_.begin(), held_.end(), seq, [](const Held& h, std::uint64_t s) { return h.seq < s; });
  if (it != held_.end() && it->seq == seq) {
    ++integrity_.duplicated_samples;  // held already, waiting for the gap before it
    return;
  }
  if (seq == next_ && complete) {
    // Later samples completed before this one: it is out of order, delivered in order.
    if (std::any_of(held_.begin(), held_.end(), [](const Held& h) { return h.complete; })) {
      ++integrity_.out_of_order_samples;
    }
    unnumbered_abandoned_ = 0;
    deliver(seq, pending_value_, rx_time_s);
    ++next_;
    drainHeld();
    return;
  }
  if (seq == next_) {  // given up incomplete
    unnumbered_abandoned_ = 0;
    ++next_;
    drainHeld();
    return;
  }
  held_.insert(it, Held{seq, complete, pending_value_, rx_time_s});
  // The gap is given up once more complete samples wait behind it than the reorder depth.
  for (;;) {
    const auto waiting = std::count_if(held_.begin(), held_.end(), [](const Held& h) { return h.complete; });
    if (static_cast<unsigned>(waiting) <= reorder_depth_ || held_.empty()) break;
    skipTo(held_.front().seq);
    drainHeld();
  }
}

void ProfileDecoder::abandonPending() {
  if (pending_mask_ == 0) return;
  if (!profile_.hasCounter()) {
    ++integrity_.incomplete_samples;
    ++next_;
  } else if (!pending_counter_) {
    ++integrity_.incomplete_samples;
    ++unnumbered_abandoned_;
  } else {
    const std::uint64_t seq = unwrap(*pending_counter_, pending_rx_);
    if (pending_duplicate_) dup_counted_[seq % kRecent] = seq + 1;  // counted already
    if (seq < next_) {
      countBehind(seq);
    } else {
      ++integrity_.incomplete_samples;
      place(seq, false, 0.0);
    }
  }
  pending_mask_ = 0;
  pending_counter_.reset();
  pending_duplicate_ = false;
  pending_byte_repeat_ = false;
  pending_bad_ = false;
  pending_status_.reset();
}

void ProfileDecoder::closePending(double rx_time_s) {
  if (pending_mask_ != complete_mask_) {
    abandonPending();
    return;
  }
  const bool bad = pending_bad_;
  pending_bad_ = false;
  if (bad) ++integrity_.bad_values;
  const bool byte_repeat = pending_byte_repeat_;
  pending_byte_repeat_ = false;
  if (!profile_.hasCounter()) {
    if (byte_repeat) ++integrity_.duplicated_samples;
    pending_mask_ = 0;
    pending_duplicate_ = false;
    if (bad) {
      ++next_;  // its number is used, its values are not
      return;
    }
    deliver(next_++, pending_value_, rx_time_s);
    return;
  }
  const std::uint64_t seq = unwrap(*pending_counter_, rx_time_s);
  if (byte_repeat && seq > next_ && unnumbered_abandoned_ == 0 && (held_.empty() || held_.front().seq > next_)) {
    // The repeated bytes were the next sample's first frames, the sample before lost its closing
    // frame: that one is incomplete (as when the bytes differ), and this one no duplicate.
    ++integrity_.incomplete_samples;
    ++unnumbered_abandoned_;
  } else if (byte_repeat && !pending_duplicate_) {
    ++integrity_.duplicated_samples;
    pending_duplicate_ = true;
  }
  pending_mask_ = 0;
  pending_counter_.reset();
  if (pending_duplicate_) dup_counted_[seq % kRecent] = seq + 1;  // counted already
  pending_duplicate_ = false;
  if (seq < next_) {
    if (next_ - seq > kStaleSamples) {
      ++integrity_.out_of_order_samples;
      if (++stale_run_ >= kResyncSamples) {
        // The IMU restarted: its counter began again; a new epoch numbers the next sample from
        // its counter (docs/can-imu-protocol.md §7.1).
        releaseAllHeld();
        forgetEpoch();
        numbering_.restart(integrity_);
      }
    } else {
      stale_run_ = 0;
      countBehind(seq);
    }
    return;
  }
  stale_run_ = 0;
  // A bad sample keeps its place, as one given up incomplete does, so it is not counted dropped.
  place(seq, !bad, rx_time_s);
}

void ProfileDecoder::deliver(std::uint64_t seq, const std::array<double, kProfileChannels>& value, double rx_time_s) {
  est::ImuSample out;
  out.seq = seq;
  out.dt = dt_;
  if (profile_.timestamp == ProfileTimestamp::kCounter) {
    out.t = static_cast<double>(seq + 1) / profile_.sample_rate_hz;
  } else {
    if (!first_rx_) first_rx_ = rx_time_s;
    out.t = rx_time_s - *first_rx_ + dt_;
  }
  for (std::size_t i = 0; i < 3; ++i) {
    const std::size_t from = profile_.axis_index[i];
    const double sign = profile_.axis_sign[i];
    const double gyro = value[from];
    const double accel = value[from + 3];
    out.dtheta[static_cast<int>(i)] =
        sign * (profile_.channels[from].quantity == ProfileQuantity::kRate ? gyro * dt_ : gyro);
    out.dv[static_cast<int>(i)] =
        sign * (profile_.channels[from + 3].quantity == ProfileQuantity::kRate ? accel * dt_ : accel);
  }
  delivered_[seq % kRecent] = seq + 1;
  ++integrity_.samples;
  if (last_rx_) {
    const double gap = rx_time_s - *last_rx_;
    integrity_.max_gap_s = std::max(integrity_.max_gap_s, gap);
    const double e = gap - dt_;
    jitter_sum_sq_ += e * e;
    ++jitter_n_;
    integrity_.jitter_rms_s = std::sqrt(jitter_sum_sq_ / static_cast<double>(jitter_n_));
  }
  last_rx_ = rx_time_s;
  numbering_.push(out);
}

std::optional<est::ImuSample> ProfileDecoder::pop() {
  return numbering_.pop(integrity_);
}

void ProfileDecoder::flush() {
  abandonPending();
  releaseAllHeld();
}

// ---------------------------------------------------------------------------------------------

ProfileEncoder::ProfileEncoder(const ImuProfile& profile) : profile_(profile) {
  if (!profile_.status) return;
  const ProfileStatus& s = *profile_.status;
  auto page = [this](const dbc::Signal* signal) {
    if (!signal || signal->mux_role != dbc::MuxRole::kMultiplexed) return;
    if (std::find(status_pages_.begin(), status_pages_.end(), signal->mux_value) == status_pages_.end())
      status_pages_.push_back(signal->mux_value);
  };
  page(s.temperature);
  page(s.sample_counter);
  for (const ProfileFlag& f : s.flags) page(f.signal);
  std::sort(status_pages_.begin(), status_pages_.end());
}

void ProfileEncoder::begin(const dbc::Message& m, struct canfd_frame& f) const {
  std::memset(&f, 0, sizeof f);
  f.can_id = m.extended ? (m.id | CAN_EFF_FLAG) : m.id;
  f.len = static_cast<std::uint8_t>(m.dlc);
}

void ProfileEncoder::putStatus(const ImuStatusReport& status, struct canfd_frame& f,
                               std::optional<std::uint64_t> page) const {
  const ProfileStatus& s = *profile_.status;
  auto on_page = [&page](const dbc::Signal& signal) {
    return signal.mux_role != dbc::MuxRole::kMultiplexed || (page && signal.mux_value == *page);
  };
  if (page) s.message->multiplexor()->insertRaw(*page, f.data, f.len);
  if (s.temperature && on_page(*s.temperature)) s.temperature->encode(status.temperature_c, f.data, f.len);
  if (s.sample_counter && on_page(*s.sample_counter)) s.sample_counter->insertRaw(status.sample_counter, f.data, f.len);
  for (const ProfileFlag& flag : s.flags) {
    if (!on_page(*flag.signal)) continue;
    // Flags packed into one signal share its raw value: each sets or clears its own bits.
    std::uint64_t raw = flag.signal->extractRaw(f.data, f.len);
    const std::uint64_t bits = flag.mask == ~std::uint64_t{0} ? 1 : flag.mask;
    raw = (status.bit_flags & flag.flag) ? (raw | bits) : (raw & ~bits);
    flag.signal->insertRaw(raw, f.data, f.len);
  }
}

void ProfileEncoder::seal(std::size_t rolling_index, struct canfd_frame& f) {
  if (profile_.integrity != ProfileIntegrity::kNfbench) return;
  std::uint8_t& rolling = rolling_[rolling_index];
  f.data[kRollingByte] = static_cast<std::uint8_t>((f.data[kRollingByte] & 0x0F) | (rolling << kRollingShift));
  rolling = static_cast<std::uint8_t>((rolling + 1) % kRollingModulo);
  f.data[kCrcByte] = frameCrc(f.can_id & CAN_SFF_MASK, f.data);
}

std::size_t ProfileEncoder::encode(const est::ImuSample& sample, const ImuStatusReport& status,
                                   struct canfd_frame* out) {
  const std::size_t n = profile_.messages.size();
  for (std::size_t k = 0; k < n; ++k) begin(*profile_.messages[k].message, out[k]);
  // Body to case: the inverse of the decoder's body[i] = sign[i] * case[index[i]].
  std::array<double, kProfileChannels> case_si{};
  for (std::size_t i = 0; i < 3; ++i) {
    case_si[profile_.axis_index[i]] = profile_.axis_sign[i] * sample.dtheta[static_cast<int>(i)];
    case_si[profile_.axis_index[i] + 3] = profile_.axis_sign[i] * sample.dv[static_cast<int>(i)];
  }
  const double dt = sample.dt > 0.0 ? sample.dt : 1.0 / profile_.sample_rate_hz;
  for (std::size_t c = 0; c < kProfileChannels; ++c) {
    const ProfileChannel& ch = profile_.channels[c];
    const double si = ch.quantity == ProfileQuantity::kRate ? case_si[c] / dt : case_si[c];
    const double target = si / ch.to_si + residual_[c];
    const std::uint64_t raw = ch.signal->encodeRaw(target);
    const double residual = target - ch.signal->rawToPhysical(raw);
    // A clipped value carries nothing forward: the residual would grow without bound.
    residual_[c] = std::abs(residual) <= std::abs(ch.signal->factor) ? residual : 0.0;
    canfd_frame& f = out[ch.message];
    ch.signal->insertRaw(raw, f.data, f.len);
  }
  const std::uint64_t counter_mask = profile_.counter_bits >= 64 ? ~0ull : (1ull << profile_.counter_bits) - 1;
  for (std::size_t k = 0; k < n; ++k) {
    if (profile_.messages[k].counter)
      profile_.messages[k].counter->insertRaw(sample.seq & counter_mask, out[k].data, out[k].len);
  }
  if (profile_.status && profile_.status->sample_message >= 0) {
    ImuStatusReport st = status;
    st.sample_counter = static_cast<std::uint32_t>(sample.seq);
    putStatus(st, out[static_cast<std::size_t>(profile_.status->sample_message)], std::nullopt);
  }
  for (std::size_t k = 0; k < n; ++k) seal(k, out[k]);
  return n;
}

std::optional<struct canfd_frame> ProfileEncoder::encodeStatus(const ImuStatusReport& status) {
  if (!profile_.status || profile_.status->sample_message >= 0) return std::nullopt;
  struct canfd_frame f;
  begin(*profile_.status->message, f);
  std::optional<std::uint64_t> page;
  if (!status_pages_.empty()) {
    page = status_pages_[next_page_];
    next_page_ = (next_page_ + 1) % status_pages_.size();
  }
  putStatus(status, f, page);
  seal(kStatusRolling, f);
  return f;
}

struct can_frame ProfileEncoder::toClassic(const struct canfd_frame& frame) {
  if (frame.len > CAN_MAX_DLEN) {
    throw HalError(HalErrorKind::kConfig,
                   "a " + std::to_string(frame.len) + "-byte CAN FD frame cannot travel on a classic CAN transport");
  }
  struct can_frame f;
  std::memset(&f, 0, sizeof f);
  f.can_id = frame.can_id;
  f.len = frame.len;
  std::memcpy(f.data, frame.data, frame.len);
  return f;
}

}  // namespace nf::hal::can
