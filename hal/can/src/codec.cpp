#include "nf/hal/can/codec.h"

#include <linux/can/error.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <vector>

#include "nf/core/enum_names.h"

namespace nf::hal::can {

void FrameDecoder::pushFd(const struct canfd_frame& frame, double rx_time_s) {
  if (frame.len > CAN_MAX_DLEN) return;
  struct can_frame classic;
  std::memset(&classic, 0, sizeof classic);
  classic.can_id = frame.can_id;
  classic.len = frame.len;
  std::memcpy(classic.data, frame.data, frame.len);
  push(classic, rx_time_s);
}
void countUnknownFrame(ImuIntegrity& integrity, canid_t can_id) {
  ++integrity.unknown_frames;
  const bool extended = (can_id & CAN_EFF_FLAG) != 0;
  const auto id =
      static_cast<std::uint32_t>(extended ? ((can_id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (can_id & CAN_SFF_MASK));
  for (ImuIntegrity::UnknownId& slot : integrity.unknown_ids) {
    if (slot.count != 0 && slot.id == id) {
      ++slot.count;
      return;
    }
    if (slot.count == 0) {
      slot = {id, 1};
      return;
    }
  }
}

std::string unknownFramesSummary(const ImuIntegrity& integrity) {
  if (integrity.unknown_frames == 0) return "";
  std::vector<ImuIntegrity::UnknownId> ids;
  for (const ImuIntegrity::UnknownId& slot : integrity.unknown_ids) {
    if (slot.count != 0) ids.push_back(slot);
  }
  std::stable_sort(ids.begin(), ids.end(), [](const auto& a, const auto& b) { return a.count > b.count; });
  std::string out =
      std::to_string(integrity.unknown_frames) + " unknown frame" + (integrity.unknown_frames == 1 ? "" : "s") + ":";
  std::uint64_t listed = 0;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    char hex[16];
    const bool extended = (ids[i].id & CAN_EFF_FLAG) != 0;
    std::snprintf(hex, sizeof hex, extended ? "%08X" : "%03X", ids[i].id & (extended ? CAN_EFF_MASK : CAN_SFF_MASK));
    out += std::string(i == 0 ? " 0x" : ", 0x") + hex + " (" + std::to_string(ids[i].count) + ")";
    listed += ids[i].count;
  }
  if (listed < integrity.unknown_frames) {
    out += ", " + std::to_string(integrity.unknown_frames - listed) + " more of other identifiers";
  }
  return out;
}

namespace {

void putLe32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t getLe32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 | std::uint32_t{p[3]} << 24;
}

struct can_frame blankFrame(std::uint32_t id) {
  struct can_frame f;
  std::memset(&f, 0, sizeof f);
  f.can_id = id;
  f.len = kPayloadBytes;
  return f;
}

void seal(struct can_frame& f) {
  f.data[kCrcByte] = frameCrc(f.can_id & CAN_SFF_MASK, f.data);
}

double lsbOf(unsigned index) {
  return index < 3 ? kDthetaLsb : kDvLsb;
}

}  // namespace

namespace {
// The bitwise CRC of each byte value, so the per-frame CRC costs one lookup per byte (it was a
// fifth of the simulated IMU's time bit by bit).
struct CrcTable {
  std::uint8_t entry[256];
  CrcTable() {
    for (int v = 0; v < 256; ++v) {
      auto crc = static_cast<std::uint8_t>(v);
      for (int b = 0; b < 8; ++b) {
        crc =
            (crc & 0x80) ? static_cast<std::uint8_t>((crc << 1) ^ kCrcPolynomial) : static_cast<std::uint8_t>(crc << 1);
      }
      entry[v] = crc;
    }
  }
};
const CrcTable kCrcTable;
}  // namespace

std::uint8_t crc8J1850(const std::uint8_t* data, std::size_t size) {
  std::uint8_t crc = kCrcInit;
  for (std::size_t i = 0; i < size; ++i) crc = kCrcTable.entry[crc ^ data[i]];
  return crc ^ kCrcXorOut;
}

std::uint8_t frameCrc(std::uint32_t id, const std::uint8_t* payload) {
  // The ID is inside the CRC so a frame whose ID was corrupted (or misrouted by a gateway) is
  // rejected rather than decoded as another axis.
  std::uint8_t buf[2 + kCrcByte];
  buf[0] = static_cast<std::uint8_t>(id >> 8);
  buf[1] = static_cast<std::uint8_t>(id);
  std::memcpy(buf + 2, payload, kCrcByte);
  return crc8J1850(buf, sizeof buf);
}

const char* toString(DecodeError error) {
  static constexpr EnumNames<DecodeError, 5> kNames = {{{DecodeError::kNone, "ok"},
                                                        {DecodeError::kErrorFrame, "CAN error frame"},
                                                        {DecodeError::kUnknownId, "unknown CAN ID"},
                                                        {DecodeError::kBadDlc, "bad DLC (expected 8)"},
                                                        {DecodeError::kBadCrc, "CRC-8 mismatch"}}};
  static_assert(namesAreUnique(kNames));
  return nameOf(kNames, error, "?").data();
}

DecodeError decodeFrame(const struct can_frame& frame, DecodedFrame& out) {
  if (frame.can_id & CAN_ERR_FLAG) return DecodeError::kErrorFrame;
  if (frame.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) return DecodeError::kUnknownId;
  const std::uint32_t id = frame.can_id & CAN_SFF_MASK;
  if (id < kIdDthetaX || id > kIdStatus) return DecodeError::kUnknownId;
  if (frame.len != kPayloadBytes) return DecodeError::kBadDlc;
  const std::uint8_t* d = frame.data;
  if (frameCrc(id, d) != d[kCrcByte]) return DecodeError::kBadCrc;
  out.id = id;
  out.rolling = static_cast<std::uint8_t>(d[kRollingByte] >> kRollingShift);
  if (id == kIdStatus) {
    out.kind = FrameKind::kStatus;
    out.status.sample_counter = getLe32(d);
    // int12 temperature in bits 32-43, sign-extended by hand (no implementation-defined shifts).
    int temp = d[4] | ((d[5] & 0x0F) << 8);
    if (temp & 0x800) temp -= 0x1000;
    out.status.temperature_c = temp * kTemperatureLsbC;
    out.status.bit_flags = static_cast<std::uint16_t>((d[5] >> 4) | ((d[6] & 0x0F) << 4));
    return DecodeError::kNone;
  }
  out.kind = FrameKind::kData;
  out.index = id - kIdDthetaX;
  const std::uint32_t u = getLe32(d + kValueByte);
  std::int32_t raw;
  std::memcpy(&raw, &u, sizeof raw);  // two's complement on the wire
  out.raw = raw;
  out.counter16 = static_cast<std::uint16_t>(d[kCounterByte] | d[kCounterByte + 1] << 8);
  return DecodeError::kNone;
}

struct can_frame makeDataFrame(unsigned index, std::int32_t raw, std::uint16_t counter16, std::uint8_t rolling) {
  struct can_frame f = blankFrame(kIdDthetaX + index);
  std::uint32_t u;
  std::memcpy(&u, &raw, sizeof u);
  putLe32(f.data + kValueByte, u);
  f.data[kCounterByte] = static_cast<std::uint8_t>(counter16);
  f.data[kCounterByte + 1] = static_cast<std::uint8_t>(counter16 >> 8);
  f.data[kRollingByte] = static_cast<std::uint8_t>((rolling % kRollingModulo) << kRollingShift);
  seal(f);
  return f;
}

struct can_frame makeStatusFrame(const ImuStatusReport& status, std::uint8_t rolling) {
  struct can_frame f = blankFrame(kIdStatus);
  putLe32(f.data, status.sample_counter);
  const double limit = std::ldexp(1.0, kTemperatureBits - 1);
  double q = std::round(status.temperature_c / kTemperatureLsbC);
  if (!std::isfinite(q)) q = 0.0;
  const int temp = static_cast<int>(std::clamp(q, -limit, limit - 1.0)) & 0xFFF;
  const unsigned flags = status.bit_flags & 0xFFu;
  f.data[4] = static_cast<std::uint8_t>(temp);
  f.data[5] = static_cast<std::uint8_t>((temp >> 8) | ((flags & 0x0F) << 4));
  f.data[6] = static_cast<std::uint8_t>((flags >> 4) | ((rolling % kRollingModulo) << kRollingShift));
  seal(f);
  return f;
}

std::array<struct can_frame, kFramesPerSample> SampleEncoder::encode(const est::ImuSample& sample,
                                                                     std::uint16_t* saturated) {
  std::array<struct can_frame, kFramesPerSample> frames;
  const auto counter = static_cast<std::uint16_t>(sample.seq);
  constexpr double kMax = std::numeric_limits<std::int32_t>::max();
  constexpr double kMin = std::numeric_limits<std::int32_t>::min();
  for (unsigned i = 0; i < kFramesPerSample; ++i) {
    const double value = i < 3 ? sample.dtheta[static_cast<int>(i)] : sample.dv[static_cast<int>(i - 3)];
    const double x = value / lsbOf(i) + residual_[i];
    std::int32_t raw;
    if (!(x >= kMin && x <= kMax)) {  // also catches NaN
      raw = !std::isfinite(x)
                ? 0
                : (x > 0 ? std::numeric_limits<std::int32_t>::max() : std::numeric_limits<std::int32_t>::min());
      residual_[i] = 0.0;
      if (saturated) *saturated |= i < 3 ? kBitGyroSaturated : kBitAccelSaturated;
    } else {
      const double r = std::nearbyint(x);
      raw = static_cast<std::int32_t>(std::clamp(r, kMin, kMax));
      residual_[i] = x - raw;
    }
    frames[i] = makeDataFrame(i, raw, counter, rolling_[i]);
    rolling_[i] = static_cast<std::uint8_t>((rolling_[i] + 1) % kRollingModulo);
  }
  return frames;
}

struct can_frame SampleEncoder::encodeStatus(const ImuStatusReport& status) {
  auto& rc = rolling_[kFramesPerSample];
  const struct can_frame f = makeStatusFrame(status, rc);
  rc = static_cast<std::uint8_t>((rc + 1) % kRollingModulo);
  return f;
}

SampleAssembler::SampleAssembler(double sample_rate, unsigned reorder_depth)
    : rate_(sample_rate),
      reorder_depth_(reorder_depth),
      numbering_(kDataCounterBits, kStatusCounterBits, sample_rate, true) {
  last_rolling_.fill(-1);
}

void SampleAssembler::push(const struct can_frame& frame, double rx_time_s) {
  DecodedFrame d;
  switch (decodeFrame(frame, d)) {
    case DecodeError::kErrorFrame:
      ++integrity_.error_frames;
      // Off the bus, the controller lost an unknown number of frames, possibly more than the
      // 16-bit counter can bridge: the numbering starts over from the next status frame.
      if (frame.can_id & (CAN_ERR_BUSOFF | CAN_ERR_RESTARTED)) busOff();
      return;
    case DecodeError::kUnknownId:
      countUnknownFrame(integrity_, frame.can_id);
      return;
    case DecodeError::kBadDlc:
      ++integrity_.frames;
      ++integrity_.bad_dlc;
      return;
    case DecodeError::kBadCrc:
      ++integrity_.frames;
      ++integrity_.crc_errors;
      return;
    case DecodeError::kNone:
      break;
  }
  ++integrity_.frames;
  const unsigned rc_slot = d.kind == FrameKind::kStatus ? kFramesPerSample : d.index;
  int& last = last_rolling_[rc_slot];
  // A repeat of the last counter is a retransmitted frame (counted as a duplicate below), not a
  // rolling-counter fault.
  if (last >= 0 && d.rolling != (last + 1) % kRollingModulo && d.rolling != last) ++integrity_.rolling_counter_errors;
  last = d.rolling;
  if (d.kind == FrameKind::kStatus) {
    last_status_ = d.status;
    onStatus(d.status.sample_counter);
    return;
  }

  std::uint64_t seq;
  if (!started_) {
    started_ = true;
    const SampleNumbering::First first = numbering_.begin(d.counter16);
    seq = first.seq;
    newest_ = seq;
    next_ = first.next;
  } else {
    const auto delta =
        static_cast<std::int16_t>(static_cast<std::uint16_t>(d.counter16 - static_cast<std::uint16_t>(newest_)));
    if (delta < 0 && newest_ < static_cast<std::uint64_t>(-static_cast<int>(delta))) {
      if (d.index == 0) ++integrity_.out_of_order_samples;  // before the first counter we saw
      return;
    }
    seq = static_cast<std::uint64_t>(static_cast<std::int64_t>(newest_) + delta);
    newest_ = std::max(newest_, seq);
  }

  if (seq + kWindow < next_) {
    // Far older than anything the reorder window explains. A run of these is an IMU that
    // restarted (counter back near 0): resynchronise on it rather than discard its data until the
    // counter catches up. Until then they count as out of order (once per sample).
    if (d.index == 0) ++integrity_.out_of_order_samples;
    if (++stale_run_ >= kResyncFrames) {
      resynchronise();
      numbering_.restart(integrity_);
    }
    return;
  }
  stale_run_ = 0;
  if (seq < next_) {
    Slot& s = slot(seq);
    if (s.used && s.seq == seq) {
      if (s.delivered) {
        noteDuplicate(s);
      } else if (!s.late_counted) {  // given up on already: too late to deliver
        s.late_counted = true;
        ++integrity_.out_of_order_samples;
      }
    } else if (d.index == 0) {
      ++integrity_.out_of_order_samples;  // its slot was reused: count its first frame only
    }
    return;
  }
  if (seq >= next_ + kWindow) deliverUpTo(seq - kWindow + 1);

  Slot& s = slot(seq);
  if (!s.used || s.seq != seq) {
    s = Slot{};
    s.used = true;
    s.seq = seq;
  }
  const auto bit = static_cast<std::uint8_t>(1u << d.index);
  if (s.mask & bit) {
    noteDuplicate(s);
    return;
  }
  s.mask |= bit;
  s.raw[d.index] = d.raw;
  s.rx_time = rx_time_s;
  if (s.mask == (1u << kFramesPerSample) - 1) {
    s.complete = true;
    if (max_complete_ && *max_complete_ > seq) ++integrity_.out_of_order_samples;
    max_complete_ = std::max(max_complete_.value_or(seq), seq);
    ++complete_ahead_;
  }
  advance();
}

void SampleAssembler::resynchronise() {
  // Everything complete was delivered already (delivery is in order); partial samples of the old
  // epoch are abandoned uncounted, as the restart itself is the event.
  slots_ = {};
  started_ = false;
  complete_ahead_ = 0;
  max_complete_.reset();
  last_rolling_.fill(-1);
  stale_run_ = 0;
}

void SampleAssembler::busOff() {
  // What is complete is delivered; the rest was lost with the bus and counts as such.
  if (started_) deliverUpTo(newest_ + 1);
  const auto from = started_ ? std::optional<std::uint64_t>(next_) : std::nullopt;
  resynchronise();
  numbering_.busOff(from, integrity_);
}

void SampleAssembler::onStatus(std::uint32_t counter32) {
  if (const auto shift = numbering_.status(started_, newest_, counter32, integrity_)) renumber(*shift);
}

void SampleAssembler::renumber(std::uint64_t shift) {
  // A multiple of 65536, so every slot keeps its place in the window (seq % kWindow). A shift back
  // (mod 2^64) past sample 0, as ProfileDecoder::renumber meets it: after a bus-off the guess
  // numbers the new epoch from the delivery point on, and a status may put its first samples
  // before it. The delivery point used to wrap to 2^64 - n, after which every sample looked far
  // older than it: thrown away as out of order until a false restart.
  const auto back = static_cast<std::int64_t>(shift) < 0 ? std::uint64_t{0} - shift : std::uint64_t{0};
  std::optional<std::uint64_t> first_pending;  // the lowest number not yet delivered or given up
  for (Slot& s : slots_) {
    if (!s.used) continue;
    if (s.seq < back) {
      // Numbered before sample 0: behind delivery for ever, given up.
      if (s.complete && !s.delivered) {
        ++integrity_.out_of_order_samples;
        --complete_ahead_;
      }
      s = Slot{};
      continue;
    }
    if (s.seq >= next_ && s.mask != 0) first_pending = std::min(first_pending.value_or(s.seq), s.seq);
    s.seq += shift;
  }
  if (first_pending) *first_pending += shift;
  newest_ = newest_ < back ? 0 : newest_ + shift;
  if (next_ < back) {
    // What the status numbers here is behind the old delivery point: resume at the epoch's own
    // samples, every number below them accounted for already.
    next_ = first_pending.value_or(newest_ + 1);
  } else {
    next_ += shift;
  }
  if (max_complete_) {
    max_complete_ = *max_complete_ < back ? std::nullopt : std::optional<std::uint64_t>(*max_complete_ + shift);
  }
}

void SampleAssembler::noteDuplicate(Slot& s) {
  if (!s.dup_counted) {
    s.dup_counted = true;
    ++integrity_.duplicated_samples;
  }
}

void SampleAssembler::recordTiming(double rx_time) {
  if (last_rx_) {
    const double gap = rx_time - *last_rx_;
    integrity_.max_gap_s = std::max(integrity_.max_gap_s, gap);
    const double e = gap - 1.0 / rate_;
    jitter_sum_sq_ += e * e;
    ++jitter_n_;
    integrity_.jitter_rms_s = std::sqrt(jitter_sum_sq_ / static_cast<double>(jitter_n_));
  }
  last_rx_ = rx_time;
}

void SampleAssembler::deliverUpTo(std::uint64_t end) {
  while (next_ < end) {
    if (!deliverNext()) giveUpNext();
  }
  advance();
}

bool SampleAssembler::deliverNext() {
  Slot& s = slot(next_);
  if (!(s.used && s.seq == next_ && s.complete)) return false;
  est::ImuSample out;
  out.seq = s.seq;
  out.dt = 1.0 / rate_;
  out.t = static_cast<double>(s.seq + 1) / rate_;
  for (int i = 0; i < 3; ++i) {
    out.dtheta[i] = s.raw[static_cast<std::size_t>(i)] * kDthetaLsb;
    out.dv[i] = s.raw[static_cast<std::size_t>(i) + 3] * kDvLsb;
  }
  s.delivered = true;
  --complete_ahead_;
  ++integrity_.samples;
  recordTiming(s.rx_time);
  numbering_.push(out);
  ++next_;
  return true;
}

void SampleAssembler::giveUpNext() {
  Slot& s = slot(next_);
  if (s.used && s.seq == next_ && s.mask != 0) {
    ++integrity_.incomplete_samples;
  } else {
    ++integrity_.dropped_samples;
    s = Slot{};
    s.used = true;
    s.seq = next_;  // so a frame of it arriving later counts as late, not as new
  }
  ++next_;
}

void SampleAssembler::advance() {
  for (;;) {
    if (deliverNext()) continue;
    // Hold a gap open only while few complete samples wait behind it (bounded latency).
    if (complete_ahead_ > reorder_depth_) {
      giveUpNext();
      continue;
    }
    return;
  }
}

void SampleAssembler::flush() {
  if (started_) deliverUpTo(newest_ + 1);
}

std::optional<est::ImuSample> SampleAssembler::pop() {
  return numbering_.pop(integrity_);
}

}  // namespace nf::hal::can
