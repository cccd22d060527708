#pragma once
// The DBC parser's cursor over the text and its tokens (names, numbers, quoted strings), with the
// errors that name the file and the line; the statements are read in dbc.cpp.
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "nf/hal/can/dbc.h"
#include "nf/input/input_file.h"

namespace nf::hal::can::dbc::detail {

constexpr std::size_t kMaxNameChars = 256;

inline bool isIdentStart(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_';
}
inline bool isIdentChar(char c) {
  return isIdentStart(c) || (c >= '0' && c <= '9');
}
inline bool isDigit(char c) {
  return c >= '0' && c <= '9';
}

inline std::string describeChar(char c) {
  if (c >= 0x21 && c <= 0x7E) return std::string("'") + c + "'";
  static const char* hex = "0123456789abcdef";
  const auto u = static_cast<unsigned char>(c);
  return std::string("byte 0x") + hex[u >> 4] + hex[u & 15];
}

class Lexer {
 public:
  Lexer(const std::string& text, const std::string& source) : text_(text), source_(source) {}

 protected:
  // --- errors

  [[noreturn]] void failAt(int line, const std::string& what) const {
    throw DbcError(source_ + ":" + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void fail(const std::string& what) const { failAt(line_, what); }

  // --- the cursor

  bool atEnd() const { return pos_ >= text_.size(); }
  char peek() const { return atEnd() ? '\0' : text_[pos_]; }
  char peekAt(std::size_t ahead) const { return pos_ + ahead < text_.size() ? text_[pos_ + ahead] : '\0'; }
  void advance() {
    if (text_[pos_] == '\n') ++line_;
    ++pos_;
  }
  bool atComment() const { return peek() == '/' && peekAt(1) == '/'; }
  void skipToLineEnd() {
    while (!atEnd() && peek() != '\n') ++pos_;
  }

  // Spaces and `//` comments; newlines too when `newlines` (between statements, and inside the
  // ';'-terminated ones).
  void skipSpace(bool newlines) {
    while (!atEnd()) {
      const char c = peek();
      if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
        ++pos_;
      } else if (c == '\n' && newlines) {
        advance();
      } else if (atComment()) {
        skipToLineEnd();
      } else {
        break;
      }
    }
  }
  void skipSpace() { skipSpace(multiline_); }
  bool atLineEnd() {
    skipSpace(false);
    return atEnd() || peek() == '\n';
  }

  // --- tokens

  std::string found() {
    if (atEnd()) return "the end of the file";
    if (peek() == '\n') return "the end of the line";
    return describeChar(peek());
  }

  // An identifier at the cursor (no space skipped).
  std::string word() {
    const std::size_t start = pos_;
    while (!atEnd() && isIdentChar(peek())) ++pos_;
    if (pos_ - start > kMaxNameChars) {
      fail("a name of " + std::to_string(pos_ - start) + " characters (at most " + std::to_string(kMaxNameChars) + ")");
    }
    return text_.substr(start, pos_ - start);
  }

  std::string identifier(const char* what) {
    skipSpace();
    if (!isIdentStart(peek())) fail(std::string("expected ") + what + ", found " + found());
    return word();
  }

  void expect(char c, const char* context) {
    skipSpace();
    if (peek() != c) fail(std::string("expected '") + c + "' " + context + ", found " + found());
    advance();
  }

  bool accept(char c) {
    skipSpace();
    if (peek() != c) return false;
    advance();
    return true;
  }

  std::uint64_t unsignedInteger(const char* what) {
    skipSpace();
    const std::size_t start = pos_;
    while (!atEnd() && isDigit(peek())) ++pos_;
    if (start == pos_) fail(std::string("expected ") + what + " (an unsigned integer), found " + found());
    if (!atEnd() && (isIdentChar(peek()) || peek() == '.')) {
      fail(std::string("expected ") + what + " (an unsigned integer), found '" +
           input::excerpt(text_.substr(start, pos_ + 1 - start)) + "...'");
    }
    std::uint64_t value = 0;
    const auto [end, ec] = std::from_chars(text_.data() + start, text_.data() + pos_, value);
    if (ec != std::errc() || end != text_.data() + pos_) {
      fail(std::string(what) + " " + input::excerpt(text_.substr(start, pos_ - start)) + " is out of range");
    }
    return value;
  }

  std::int64_t signedInteger(const char* what) {
    skipSpace();
    const bool negative = peek() == '-';
    if (negative || peek() == '+') ++pos_;
    if (!isDigit(peek())) fail(std::string("expected ") + what + " (an integer), found " + found());
    const std::uint64_t magnitude = unsignedInteger(what);
    const std::uint64_t limit = negative ? std::uint64_t{1} << 63 : (std::uint64_t{1} << 63) - 1;
    if (magnitude > limit) fail(std::string(what) + " is out of the 64-bit range");
    return negative ? static_cast<std::int64_t>(0 - magnitude) : static_cast<std::int64_t>(magnitude);
  }

  double number(const char* what) {
    skipSpace();
    const std::size_t start = pos_;
    while (!atEnd()) {
      const char c = peek();
      const bool exponent_sign = (c == '+' || c == '-') && pos_ > start && (text_[pos_ - 1] | 0x20) == 'e';
      if (isDigit(c) || c == '.' || c == 'e' || c == 'E' || exponent_sign ||
          ((c == '+' || c == '-') && pos_ == start)) {
        ++pos_;
      } else {
        break;
      }
    }
    const char* first = text_.data() + start;
    const char* last = text_.data() + pos_;
    if (first != last && *first == '+') ++first;  // from_chars takes no '+'
    double value = 0.0;
    const auto [end, ec] = std::from_chars(first, last, value);
    if (start == pos_ || ec != std::errc() || end != last || !std::isfinite(value)) {
      if (start == pos_) fail(std::string("expected ") + what + " (a number), found " + found());
      fail(std::string("expected ") + what + " (a finite number), found '" +
           input::excerpt(text_.substr(start, pos_ - start)) + "'");
    }
    return value;
  }

  // A "..." string; may span lines. A backslash takes the next character as it is (CANdb++ and
  // cantools write \" for a quote inside a comment).
  std::string quoted(const char* what) {
    skipSpace();
    if (peek() != '"') fail(std::string("expected ") + what + " (a quoted string), found " + found());
    const int open_line = line_;
    advance();
    std::string value;
    while (!atEnd() && peek() != '"') {
      if (peek() == '\\' && pos_ + 1 < text_.size()) advance();
      value += peek();
      advance();
    }
    if (atEnd()) failAt(open_line, std::string("unterminated string (") + what + ")");
    advance();
    return value;
  }

  const std::string& text_;
  const std::string& source_;
  std::size_t pos_ = 0;
  int line_ = 1;
  bool multiline_ = false;  // the statement ends in ';' and may span lines
};

/// The checks that need a whole message (dbc_checks.cpp): every multiplexed signal has a
/// multiplexor that can hold its value, and no two signals of one frame share a bit.
void checkMultiplexing(const Message& m, const std::string& source);
void checkOverlaps(const Message& m, const std::string& source);

}  // namespace nf::hal::can::dbc::detail
