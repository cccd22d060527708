#pragma once
// Hexadecimal digits of CAN IDs and data bytes, shared by the two text forms of a frame: candump
// log lines and SLCAN (Lawicel) commands.
#include <cstddef>
#include <cstdint>
#include <string>

namespace nf::hal::can::detail {

inline constexpr char kHexDigits[] = "0123456789ABCDEF";

/// The value of one hex digit (either case), -1 for any other character.
inline int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

/// Appends the low `digits` nibbles of `value`, most significant first, in upper case.
inline void appendHex(std::string& s, std::uint32_t value, int digits) {
  for (int nib = digits - 1; nib >= 0; --nib) s += kHexDigits[(value >> (4 * nib)) & 0xF];
}

/// Appends `len` bytes as two upper-case digits each.
inline void appendHexBytes(std::string& s, const std::uint8_t* data, unsigned len) {
  for (unsigned i = 0; i < len; ++i) appendHex(s, data[i], 2);
}

/// Reads `digits` hex digits of `line` from `pos` (the caller has checked the length) into `out`;
/// false with "bad hex digit 'C' at position N (FIELD)" in `error` otherwise.
inline bool parseHex(const std::string& line, std::size_t pos, std::size_t digits, const char* field,
                     std::uint32_t& out, std::string& error) {
  out = 0;
  for (std::size_t i = pos; i < pos + digits; ++i) {
    const int v = hexValue(line[i]);
    if (v < 0) {
      error = std::string("bad hex digit '") + line[i] + "' at position " + std::to_string(i) + " (" + field + ")";
      return false;
    }
    out = out << 4 | static_cast<std::uint32_t>(v);
  }
  return true;
}

}  // namespace nf::hal::can::detail
