// A DBC signal's bit layout and scaling, and the message and database look-ups: the decode path
// (per frame, hot), kept apart from the parser in dbc.cpp (per file, once).
#include "nf/hal/can/dbc.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>

namespace nf::hal::can::dbc {

// ---------------------------------------------------------------------------------------------
// Signal: layout and scaling

void Signal::prepare() {
  mask_ = length >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << length) - 1;
  sign_bit_ = is_signed ? std::uint64_t{1} << (length - 1) : 0;
  if (byte_order == ByteOrder::kIntel) {
    // Bit b of the frame is bit b % 8 of byte b / 8; the signal runs upward from its LSB.
    const unsigned last_bit = start_bit + length - 1;
    lsb_byte_ = start_bit / 8;
    shift_ = start_bit % 8;
    byte_step_ = 1;
    byte_count_ = last_bit / 8 - lsb_byte_ + 1;
    end_byte_ = last_bit / 8 + 1;
  } else {
    // Motorola: numbered as the bytes are sent, most significant bit first (position 0 = bit 7 of
    // byte 0, position 8 = bit 7 of byte 1), the signal's bits are consecutive, MSB first. The DBC
    // start bit names the MSB in the Intel numbering, hence the "sawtooth" 7, 6, .., 0, 15, 14, ..
    const unsigned msb_position = (start_bit / 8) * 8 + 7 - start_bit % 8;
    const unsigned lsb_position = msb_position + length - 1;
    lsb_byte_ = lsb_position / 8;
    shift_ = 7 - lsb_position % 8;
    byte_step_ = -1;
    byte_count_ = lsb_byte_ - start_bit / 8 + 1;
    end_byte_ = lsb_byte_ + 1;
  }
  switch (value_type) {
    case ValueType::kInteger:
      raw_min_ = is_signed ? -std::ldexp(1.0, int(length) - 1) : 0.0;
      raw_max_ = is_signed ? std::ldexp(1.0, int(length) - 1) - 1.0 : std::ldexp(1.0, int(length)) - 1.0;
      break;
    case ValueType::kFloat32:
      raw_min_ = -double(FLT_MAX);
      raw_max_ = double(FLT_MAX);
      break;
    case ValueType::kFloat64:
      raw_min_ = -DBL_MAX;
      raw_max_ = DBL_MAX;
      break;
  }
}

std::uint64_t Signal::extractRaw(const std::uint8_t* data, std::size_t len) const {
  if (len >= end_byte_) {
    // The fast path: every byte is there. `have` stays below 64: 9 bytes are only touched when
    // the LSB sits at shift >= 1.
    const std::uint8_t* p = data + lsb_byte_;
    std::uint64_t raw = *p >> shift_;
    unsigned have = 8 - shift_;
    for (unsigned i = 1; i < byte_count_; ++i) {
      p += byte_step_;
      raw |= std::uint64_t{*p} << have;
      have += 8;
    }
    return raw & mask_;
  }
  std::uint64_t raw = 0;
  long index = long(lsb_byte_);
  int have = -int(shift_);  // bit position of the current byte's bit 0 within raw
  for (unsigned i = 0; i < byte_count_; ++i, index += byte_step_, have += 8) {
    if (index < 0 || std::size_t(index) >= len) continue;
    const std::uint64_t byte = data[index];
    raw |= have < 0 ? byte >> -have : byte << have;
  }
  return raw & mask_;
}

void Signal::insertRaw(std::uint64_t raw, std::uint8_t* data, std::size_t len) const {
  if (len < end_byte_) {
    throw std::invalid_argument("a frame of " + std::to_string(len) + " bytes is too short for signal " + name +
                                " (needs " + std::to_string(end_byte_) + ")");
  }
  std::uint64_t value = raw & mask_;
  unsigned remaining = length;
  long index = long(lsb_byte_);
  unsigned shift = shift_;
  for (unsigned i = 0; i < byte_count_; ++i, index += byte_step_) {
    const unsigned bits = std::min(8 - shift, remaining);
    const auto byte_mask = static_cast<std::uint8_t>(((1u << bits) - 1) << shift);
    std::uint8_t& byte = data[index];
    byte = static_cast<std::uint8_t>((byte & ~byte_mask) | (static_cast<std::uint8_t>(value << shift) & byte_mask));
    value >>= bits;
    remaining -= bits;
    shift = 0;
  }
}

double Signal::rawToPhysical(std::uint64_t raw) const {
  switch (value_type) {
    case ValueType::kInteger:
      if (sign_bit_ != 0) {
        // Two's complement sign extension without shifting a negative number.
        const auto value = static_cast<std::int64_t>((raw ^ sign_bit_) - sign_bit_);
        return double(value) * factor + offset;
      }
      return double(raw) * factor + offset;
    case ValueType::kFloat32: {
      const auto bits = static_cast<std::uint32_t>(raw);
      float value;
      std::memcpy(&value, &bits, sizeof value);
      return double(value) * factor + offset;
    }
    case ValueType::kFloat64: {
      double value;
      std::memcpy(&value, &raw, sizeof value);
      return value * factor + offset;
    }
  }
  return kNaN;
}

std::uint64_t Signal::encodeRaw(double physical) const {
  const double raw = (physical - offset) / factor;
  if (value_type == ValueType::kFloat32) {
    // A finite double beyond binary32's range has no defined conversion: it saturates.
    const auto value = static_cast<float>(std::isfinite(raw) ? std::clamp(raw, raw_min_, raw_max_) : raw);
    std::uint32_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    return bits;
  }
  if (value_type == ValueType::kFloat64) {
    std::uint64_t bits;
    std::memcpy(&bits, &raw, sizeof bits);
    return bits;
  }
  if (std::isnan(raw)) return 0;
  // raw_min_ and raw_max_ are exact up to 53 bits; above, they round to the next power of two,
  // which is still a safe bound: a double below 2^63 (2^64) converts to int64 (uint64).
  if (raw <= raw_min_) return is_signed ? sign_bit_ : 0;
  if (raw >= raw_max_) return is_signed ? sign_bit_ - 1 : mask_;
  const double rounded = std::round(raw);
  if (is_signed) return static_cast<std::uint64_t>(static_cast<std::int64_t>(rounded)) & mask_;
  return static_cast<std::uint64_t>(rounded) & mask_;
}

// ---------------------------------------------------------------------------------------------
// Message and Database lookups

const Signal* Message::findSignal(const std::string& signal_name) const {
  for (const Signal& s : signal_list) {
    if (s.name == signal_name) return &s;
  }
  return nullptr;
}

bool Message::isPresent(const Signal& signal, const std::uint8_t* data, std::size_t len) const {
  if (signal.mux_role != MuxRole::kMultiplexed) return true;
  const Signal* mux = multiplexor();
  return mux != nullptr && len >= mux->bytesNeeded() && mux->extractRaw(data, len) == signal.mux_value;
}

std::size_t Message::decodeAll(const std::uint8_t* data, std::size_t len, double* physical) const {
  const Signal* mux = multiplexor();
  const bool mux_readable = mux != nullptr && len >= mux->bytesNeeded();
  const std::uint64_t mux_raw = mux_readable ? mux->extractRaw(data, len) : 0;
  std::size_t decoded = 0;
  for (std::size_t i = 0; i < signal_list.size(); ++i) {
    const Signal& s = signal_list[i];
    if (s.mux_role == MuxRole::kMultiplexed && (!mux_readable || mux_raw != s.mux_value)) {
      physical[i] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    physical[i] = s.decode(data, len);
    if (len >= s.bytesNeeded()) ++decoded;
  }
  return decoded;
}

const Message* Database::find(std::uint32_t id, bool extended) const {
  if (!extended) {
    if (id >= standard_index_.size() || standard_index_[id] < 0) return nullptr;
    return &messages_[std::size_t(standard_index_[id])];
  }
  const auto it = extended_index_.find(id);
  return it == extended_index_.end() ? nullptr : &messages_[it->second];
}

const Message* Database::findByName(const std::string& message_name) const {
  const auto it = name_index_.find(message_name);
  return it == name_index_.end() ? nullptr : &messages_[it->second];
}

}  // namespace nf::hal::can::dbc
