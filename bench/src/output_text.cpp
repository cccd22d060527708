#include "nf/bench/output_text.h"

#include <charconv>
#include <cmath>

namespace nf::bench {
namespace {

// Bytes of a control character starting at text[i]: 1 for C0 and DEL, 2 for C1 in UTF-8, else 0.
std::size_t controlAt(std::string_view text, std::size_t i) {
  const auto c = static_cast<unsigned char>(text[i]);
  if (c < 0x20 || c == 0x7F) return 1;
  if (c == 0xC2 && i + 1 < text.size()) {
    const auto d = static_cast<unsigned char>(text[i + 1]);
    if (d >= 0x80 && d <= 0x9F) return 2;
  }
  return 0;
}

// Copies `text` with each control character replaced by `?`, except those `keep` accepts.
template <typename Keep>
std::string withoutControls(std::string_view text, Keep keep) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t n = controlAt(text, i);
    if (n == 0 || (n == 1 && keep(text[i]))) {
      out += text[i++];
    } else {
      out += '?';
      i += n;
    }
  }
  return out;
}

// A plain decimal number ("-1.5", "+2e-3"): a spreadsheet reads it as a value, not a formula, so
// it is written as it is.
bool isPlainNumber(std::string_view s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  std::size_t digits = 0;
  while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i, ++digits;
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t exponent = 0;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i, ++exponent;
    if (exponent == 0) return false;
  }
  return i == s.size();
}

}  // namespace

std::string csvNumber(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string csvField(std::string_view text) {
  const std::string s = withoutControls(text, [](char c) { return c == '\t' || c == '\n' || c == '\r'; });
  // OWASP "CSV Injection": these first characters make Excel, LibreOffice and Sheets evaluate the
  // cell (=HYPERLINK(...), +cmd|..., @SUM(...)); a leading tab or CR is skipped by some of them
  // before they look.
  const bool formula =
      !s.empty() && std::string_view("=+-@\t\r").find(s[0]) != std::string_view::npos && !isPlainNumber(s);
  if (!formula && s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = formula ? "\"'" : "\"";
  for (char c : s) out += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string markdownText(std::string_view text) {
  const std::string s = withoutControls(text, [](char c) { return c == '\n' || c == '\r'; });
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      // CommonMark lets any ASCII punctuation be escaped; these are the ones that open a construct
      // inside a line: links and images ([ ] ( ) !), emphasis, code, strikethrough, headings,
      // table cells, and the backslash itself.
      case '\\':
      case '`':
      case '*':
      case '_':
      case '[':
      case ']':
      case '(':
      case ')':
      case '!':
      case '#':
      case '~':
      case '|':
      case '{':
      case '}':
        out += '\\';
        out += c;
        break;
      // Raw HTML and character references are shown as the text they are.
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      // GitHub's autolinks make mailto: links of bare addresses whatever is escaped around them
      // (cmark-gfm 0.29); a WORD JOINER after the @ breaks the address and is invisible.
      case '@':
        out += "@\u2060";
        break;
      case '\n':
      case '\r':
        out += ' ';
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string terminalText(std::string_view text) {
  return withoutControls(text, [](char) { return false; });
}

std::size_t findControlCharacter(std::string_view text) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (controlAt(text, i) != 0) return i;
  }
  return std::string_view::npos;
}

}  // namespace nf::bench
