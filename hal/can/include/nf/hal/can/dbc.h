#pragma once
// A small reader of DBC files, the CAN database format IMU vendors ship (docs/dbc.md): messages,
// signals with Intel or Motorola layout, scaling, IEEE float signals, 29-bit identifiers and
// simple multiplexing. Everything else a DBC may hold (attributes, environment variables, signal
// groups) is read past. No Qt, no Eigen: the library stands alone.
//
// Each signal's bit layout is reduced when the file is read to a first byte, a direction, a shift
// and a mask, so decoding a frame is a few byte loads per signal with no lookup.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace nf::hal::can::dbc {

/// A refused DBC: what() is one line "FILE:LINE: what is wrong" (or "FILE: ..." for what has no
/// line, such as an unreadable file).
class DbcError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Files above this are refused before they are read: the largest vehicle-wide DBCs are a few MB.
inline constexpr std::size_t kMaxDbcBytes = std::size_t{16} << 20;
/// CAN FD's largest payload; classic CAN frames have at most 8.
inline constexpr std::size_t kMaxPayloadBytes = 64;
/// DBC marks a 29-bit identifier by setting bit 31 of the message id it writes.
inline constexpr std::uint32_t kDbcExtendedFlag = 0x80000000u;

enum class ByteOrder {
  kIntel,     ///< @1: little-endian, start bit is the least significant bit
  kMotorola,  ///< @0: big-endian, start bit is the most significant bit (DBC's sawtooth numbering)
};

enum class ValueType {
  kInteger,  ///< raw * factor + offset
  kFloat32,  ///< SIG_VALTYPE_ 1: the raw bits are an IEEE 754 binary32
  kFloat64,  ///< SIG_VALTYPE_ 2: the raw bits are an IEEE 754 binary64
};

enum class MuxRole {
  kNone,         ///< always present
  kMultiplexor,  ///< M: its raw value selects which multiplexed signals the frame carries
  kMultiplexed,  ///< mN: present only when the multiplexor's raw value is N
};

class Signal {
 public:
  std::string name;
  unsigned start_bit = 0;  ///< as written in the DBC (LSB for Intel, MSB for Motorola)
  unsigned length = 0;     ///< bits, 1..64
  ByteOrder byte_order = ByteOrder::kIntel;
  bool is_signed = false;
  ValueType value_type = ValueType::kInteger;
  double factor = 1.0;
  double offset = 0.0;
  double minimum = 0.0;  ///< the DBC's stated physical range (often [0|0], meaning "not given")
  double maximum = 0.0;
  std::string unit;
  std::vector<std::string> receivers;
  MuxRole mux_role = MuxRole::kNone;
  std::uint64_t mux_value = 0;  ///< for kMultiplexed
  std::string comment;
  std::vector<std::pair<std::int64_t, std::string>> value_descriptions;  ///< VAL_
  int line = 0;                                                          ///< of its SG_

  /// Bytes a frame must have for this signal to be in it (its highest byte + 1).
  std::size_t bytesNeeded() const { return end_byte_; }
  /// The signal's raw bits, right-aligned and zero-extended. A frame shorter than bytesNeeded()
  /// reads its missing bytes as 0 (never outside `data[0..len)`).
  std::uint64_t extractRaw(const std::uint8_t* data, std::size_t len) const;
  /// Writes the low `length` bits of `raw` into the signal's bits, leaving every other bit as it
  /// was. Throws std::invalid_argument if `len` < bytesNeeded().
  void insertRaw(std::uint64_t raw, std::uint8_t* data, std::size_t len) const;
  /// Raw bits to the physical value: integer raw (sign-extended if signed) or the IEEE value,
  /// then * factor + offset.
  double rawToPhysical(std::uint64_t raw) const;
  /// The physical value the frame carries; NaN if the frame is shorter than bytesNeeded().
  double decode(const std::uint8_t* data, std::size_t len) const {
    if (len < end_byte_) return kNaN;
    return rawToPhysical(extractRaw(data, len));
  }
  /// Physical value to raw bits: (physical - offset) / factor, rounded to nearest (halves away
  /// from zero) and saturated to the raw range; NaN gives raw 0. Float signals take the nearest
  /// binary32 / binary64 (finite values beyond binary32's range its largest finite; infinities
  /// and NaN as they are).
  std::uint64_t encodeRaw(double physical) const;
  void encode(double physical, std::uint8_t* data, std::size_t len) const { insertRaw(encodeRaw(physical), data, len); }
  /// The raw range as a number: the integer range for integer signals, the finite range of the
  /// IEEE type for floats.
  double rawMin() const { return raw_min_; }
  double rawMax() const { return raw_max_; }

 private:
  friend class Parser;
  void prepare();  // computes the fields below from start_bit, length, byte_order, is_signed

  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  unsigned lsb_byte_ = 0;  // the byte that holds the least significant bit
  int byte_step_ = 1;      // toward more significant bytes: +1 Intel, -1 Motorola
  unsigned shift_ = 0;     // position of the least significant bit in lsb_byte_
  unsigned byte_count_ = 1;
  std::size_t end_byte_ = 1;
  std::uint64_t mask_ = 1;      // `length` low bits
  std::uint64_t sign_bit_ = 0;  // 1 << (length - 1) for signed integers, else 0
  double raw_min_ = 0.0;
  double raw_max_ = 1.0;
};

class Message {
 public:
  std::uint32_t id = 0;   ///< without the DBC's bit 31: 11 or 29 bits
  bool extended = false;  ///< a 29-bit identifier
  std::string name;
  std::size_t dlc = 0;  ///< payload bytes, 0..64
  std::string transmitter;
  std::string comment;
  std::vector<Signal> signal_list;  ///< not "signals": Qt defines that word as a macro
  int line = 0;                     ///< of its BO_

  const Signal* findSignal(const std::string& signal_name) const;
  /// The M signal, or nullptr when the message is not multiplexed.
  const Signal* multiplexor() const { return mux_index_ < 0 ? nullptr : &signal_list[std::size_t(mux_index_)]; }
  /// Whether `signal` (one of this message's) is carried by this frame: always for a signal that
  /// is not multiplexed, else when the multiplexor's raw value equals its mux_value.
  bool isPresent(const Signal& signal, const std::uint8_t* data, std::size_t len) const;
  /// Decodes every signal into `physical[i]` (signals.size() entries); a multiplexed signal this
  /// frame does not carry, or any signal the frame is too short for, gets NaN. Returns how many
  /// got a value.
  std::size_t decodeAll(const std::uint8_t* data, std::size_t len, double* physical) const;

 private:
  friend class Parser;
  int mux_index_ = -1;
};

/// What a DBC file describes. Only const access: each signal's layout is derived once, when the
/// file is read, from the fields it was read with.
class Database {
 public:
  const std::string& version() const { return version_; }
  const std::vector<std::string>& nodes() const { return nodes_; }    ///< BU_
  const std::vector<Message>& messages() const { return messages_; }  ///< in file order

  /// The message with this identifier (11-bit when !extended, 29-bit when extended), or nullptr.
  const Message* find(std::uint32_t id, bool extended) const;
  const Message* findByName(const std::string& message_name) const;

 private:
  friend class Parser;
  std::string version_;
  std::vector<std::string> nodes_;
  std::vector<Message> messages_;
  std::vector<std::int32_t> standard_index_;  // by 11-bit id, -1 where no message
  std::unordered_map<std::uint32_t, std::size_t> extended_index_;
  std::unordered_map<std::string, std::size_t> name_index_;
};

/// Reads DBC text; `source_name` stands for the file in error messages. Throws DbcError.
Database parseDbc(const std::string& text, const std::string& source_name);
/// Reads a DBC file through nf::input's file guard (a regular file of at most kMaxDbcBytes).
Database loadDbcFile(const std::string& path);

}  // namespace nf::hal::can::dbc
