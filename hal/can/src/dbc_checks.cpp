// The DBC checks that need a whole message, run after the last statement: multiplexing and
// overlapping signals, each refusal naming the line of the signal at fault.
#include <bitset>
#include <map>
#include <string>
#include <vector>

#include "dbc_lexer.h"

namespace nf::hal::can::dbc::detail {
namespace {

[[noreturn]] void failAt(const std::string& source, int line, const std::string& what) {
  throw DbcError(source + ":" + std::to_string(line) + ": " + what);
}

// The frame bits a signal occupies, in the DBC's numbering (bit b = bit b % 8 of byte b / 8).
std::bitset<kMaxPayloadBytes * 8> occupiedBits(const Signal& s) {
  std::bitset<kMaxPayloadBytes * 8> bits;
  if (s.byte_order == ByteOrder::kIntel) {
    for (unsigned i = 0; i < s.length; ++i) bits.set(s.start_bit + i);
  } else {
    const unsigned msb_position = (s.start_bit / 8) * 8 + 7 - s.start_bit % 8;
    for (unsigned i = 0; i < s.length; ++i) {
      const unsigned position = msb_position + i;
      bits.set((position / 8) * 8 + 7 - position % 8);
    }
  }
  return bits;
}

[[noreturn]] void reportOverlap(const Message& m, const std::vector<std::bitset<kMaxPayloadBytes * 8>>& bits,
                                std::size_t i, const std::string& source) {
  const Signal& s = m.signal_list[i];
  for (std::size_t j = 0; j < m.signal_list.size(); ++j) {
    const Signal& t = m.signal_list[j];
    if (j == i || !(bits[i] & bits[j]).any()) continue;
    if (s.mux_role == MuxRole::kMultiplexed && t.mux_role == MuxRole::kMultiplexed && s.mux_value != t.mux_value) {
      continue;
    }
    const Signal& later = s.line >= t.line ? s : t;
    const Signal& earlier = s.line >= t.line ? t : s;
    std::size_t first_shared = 0;
    const auto shared = bits[i] & bits[j];
    while (!shared.test(first_shared)) ++first_shared;
    failAt(source, later.line,
           "signal " + later.name + " overlaps signal " + earlier.name + " (line " + std::to_string(earlier.line) +
               ") in message " + m.name + " at bit " + std::to_string(first_shared));
  }
  failAt(source, s.line, "signal " + s.name + " overlaps another signal in message " + m.name);
}

}  // namespace

void checkMultiplexing(const Message& m, const std::string& source) {
  const Signal* mux = m.multiplexor();
  for (const Signal& s : m.signal_list) {
    if (s.mux_role != MuxRole::kMultiplexed) continue;
    if (mux == nullptr) {
      failAt(source, s.line,
             "signal " + s.name + " is multiplexed (m" + std::to_string(s.mux_value) + ") but message " + m.name +
                 " has no multiplexor (M)");
    }
    if (mux->length < 64 && s.mux_value >> mux->length != 0) {
      failAt(source, s.line,
             "signal " + s.name + " is selected by multiplexor value " + std::to_string(s.mux_value) + ", which the " +
                 std::to_string(mux->length) + "-bit multiplexor " + mux->name + " cannot hold");
    }
  }
}

// Signals that are always present must not share bits with any other; multiplexed signals
// only with those of the same multiplexor value (different values are different frames).
void checkOverlaps(const Message& m, const std::string& source) {
  using Bits = std::bitset<kMaxPayloadBytes * 8>;
  std::vector<Bits> bits;
  bits.reserve(m.signal_list.size());
  for (const Signal& s : m.signal_list) bits.push_back(occupiedBits(s));
  Bits always;
  std::map<std::uint64_t, Bits> by_mux_value;
  // First the signals that are always present, then each multiplexed one against those and
  // its own value's.
  for (int pass = 0; pass < 2; ++pass) {
    for (std::size_t i = 0; i < m.signal_list.size(); ++i) {
      const Signal& s = m.signal_list[i];
      const bool multiplexed = s.mux_role == MuxRole::kMultiplexed;
      if (multiplexed != (pass == 1)) continue;
      Bits* group = multiplexed ? &by_mux_value[s.mux_value] : nullptr;
      if ((bits[i] & always).any() || (group != nullptr && (bits[i] & *group).any())) reportOverlap(m, bits, i, source);
      (group != nullptr ? *group : always) |= bits[i];
    }
  }
}

}  // namespace nf::hal::can::dbc::detail
