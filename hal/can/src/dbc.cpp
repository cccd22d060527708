// The DBC parser (text -> Database): one short reader per statement of the DBC grammar it accepts
// (BO_, SG_ with multiplexing, SIG_VALTYPE_, VAL_, CM_, the attributes it reads or skips), every
// error naming its file and line. The cursor and the tokens are dbc_lexer.h, the checks that need
// a whole message dbc_checks.cpp, the signals' bit layout and the look-ups dbc_signal.cpp.
#include "nf/hal/can/dbc.h"

#include <algorithm>
#include <bitset>
#include <charconv>
#include <cmath>
#include <cstring>
#include <map>
#include <unordered_set>

#include "dbc_lexer.h"
#include "nf/input/input_file.h"

namespace nf::hal::can::dbc {

// ---------------------------------------------------------------------------------------------
// The parser: a cursor over the text that reads one statement at a time, so every error knows
// its line. Statements that end in ';' may span lines; BO_, SG_, BU_, BS_ and VERSION are one
// line each, as every DBC writer emits them, which lets a malformed SG_ be reported on its own
// line rather than on the next one.

namespace {

constexpr std::uint32_t kMaxStandardId = 0x7FF;
constexpr std::uint32_t kMaxExtendedId = 0x1FFFFFFF;
// Vector's CANdb++ parks signals that belong to no message in this pseudo-message.
constexpr std::uint32_t kIndependentSignalsId = 0xC0000000u;
// Payloads above 8 bytes come in these CAN FD sizes only; DBC writers give the byte count.
constexpr std::size_t kCanFdSizes[] = {12, 16, 20, 24, 32, 48, 64};

// Statements read past without interpretation (all end in ';').
const std::unordered_set<std::string>& skippedKeywords() {
  static const std::unordered_set<std::string> keywords = {
      "BA_DEF_",        "BA_DEF_DEF_", "BA_",         "BA_DEF_REL_",      "BA_REL_",     "BA_DEF_DEF_REL_",
      "BA_DEF_SGTYPE_", "BA_SGTYPE_",  "VAL_TABLE_",  "BO_TX_BU_",        "SIG_GROUP_",  "EV_",
      "ENVVAR_DATA_",   "SGTYPE_",     "SGTYPE_VAL_", "SIG_TYPE_REF_",    "SG_MUL_VAL_", "CAT_DEF_",
      "CAT_",           "FILTER",      "EV_DATA_",    "SIGTYPE_VALTYPE_", "BU_SG_REL_",  "BU_EV_REL_",
      "BU_BO_REL_",     "NS_DESC_",
  };
  return keywords;
}

bool isKeyword(const std::string& word) {
  static const std::unordered_set<std::string> own = {"VERSION", "NS_", "BS_",  "BU_",         "BO_",
                                                      "SG_",     "CM_", "VAL_", "SIG_VALTYPE_"};
  return own.count(word) != 0 || skippedKeywords().count(word) != 0;
}

std::string hexId(std::uint32_t id) {
  static const char* hex = "0123456789ABCDEF";
  std::string digits;
  do {
    digits.insert(digits.begin(), hex[id & 15]);
    id >>= 4;
  } while (id != 0);
  return "0x" + digits;
}

const char* orderName(ByteOrder order) {
  return order == ByteOrder::kIntel ? "Intel" : "Motorola";
}

}  // namespace

using namespace detail;

class Parser : detail::Lexer {
 public:
  Parser(const std::string& text, const std::string& source) : Lexer(text, source) {}

  Database run() {
    if (text_.size() > kMaxDbcBytes) {
      throw DbcError(source_ + ": size " + std::to_string(text_.size()) + " bytes exceeds the limit of " +
                     std::to_string(kMaxDbcBytes >> 20) + " MiB for a DBC file");
    }
    if (text_.compare(0, 3, "\xEF\xBB\xBF") == 0) pos_ = 3;  // a UTF-8 byte-order mark
    db_.standard_index_.assign(kMaxStandardId + 1, -1);
    for (;;) {
      skipSpace(true);
      if (atEnd()) break;
      statement_line_ = line_;
      if (!isIdentStart(peek())) fail("expected a keyword, found " + describeChar(peek()));
      const std::string keyword = word();
      statement(keyword);
    }
    finish();
    return std::move(db_);
  }

 private:
  // --- statements

  void statement(const std::string& keyword) {
    multiline_ = false;
    if (keyword != "SG_") in_message_ = false;
    if (keyword == "VERSION") {
      db_.version_ = quoted("version");
      endOfLine("VERSION");
    } else if (keyword == "NS_") {
      namespaceBlock();
    } else if (keyword == "BS_") {
      expect(':', "after BS_");
      skipToLineEnd();  // the obsolete baud rate and BTR values
    } else if (keyword == "BU_") {
      expect(':', "after BU_");
      while (!atLineEnd()) {
        db_.nodes_.push_back(identifier("a node name"));
        accept(',');
      }
    } else if (keyword == "BO_") {
      message();
    } else if (keyword == "SG_") {
      signal();
    } else if (keyword == "CM_") {
      multiline_ = true;
      comment();
    } else if (keyword == "VAL_") {
      multiline_ = true;
      valueDescriptions();
    } else if (keyword == "SIG_VALTYPE_") {
      multiline_ = true;
      signalValueType();
    } else if (skippedKeywords().count(keyword) != 0) {
      skipStatement(keyword);
    } else {
      failAt(statement_line_, "unknown keyword '" + input::excerpt(keyword) + "'");
    }
  }

  void endOfLine(const char* statement) {
    if (!atLineEnd()) fail(std::string("unexpected ") + found() + " after " + statement);
  }

  // NS_ : lists the keywords the file may use, one per indented line. Its entries are keywords
  // themselves (CM_, BA_DEF_, ...), so the block ends at the first line that does not start with
  // a space or holds more than names.
  void namespaceBlock() {
    expect(':', "after NS_");
    while (!atLineEnd()) identifier("a keyword name");
    for (;;) {
      const std::size_t line_start = pos_;
      const int line_number = line_;
      if (atEnd()) return;
      advance();  // the '\n'
      const char first = peek();
      bool names_only = first == ' ' || first == '\t' || first == '\n' || first == '\r';
      while (names_only && !atLineEnd()) {
        if (isIdentStart(peek())) {
          word();
        } else {
          names_only = false;
        }
      }
      if (!names_only) {
        pos_ = line_start;
        line_ = line_number;
        return;
      }
    }
  }

  // Reads to the ';' that ends the statement. A line that starts with a keyword before it means
  // the ';' was forgotten: without this check the next statements would vanish silently.
  void skipStatement(const std::string& keyword) {
    while (!atEnd()) {
      const char c = peek();
      if (c == ';') {
        advance();
        return;
      }
      if (c == '"') {
        quoted("string");
      } else if (atComment()) {
        skipToLineEnd();
      } else if (c == '\n') {
        advance();
        std::size_t p = pos_;
        while (p < text_.size() && (text_[p] == ' ' || text_[p] == '\t' || text_[p] == '\r')) ++p;
        std::size_t q = p;
        while (q < text_.size() && isIdentChar(text_[q])) ++q;
        if (q > p && isKeyword(text_.substr(p, q - p))) {
          failAt(statement_line_,
                 keyword + " has no ';' before the " + text_.substr(p, q - p) + " on line " + std::to_string(line_));
        }
      } else {
        advance();
      }
    }
    failAt(statement_line_, keyword + " has no ';' before the end of the file");
  }

  void message() {
    const std::uint64_t dbc_id = unsignedInteger("a message id");
    if (dbc_id > 0xFFFFFFFFu) fail("message id " + std::to_string(dbc_id) + " exceeds 32 bits");
    Message m;
    m.line = statement_line_;
    m.name = identifier("a message name");
    expect(':', "after the message name");
    const std::uint64_t dlc = unsignedInteger("the message length (DLC)");
    if (!atLineEnd()) m.transmitter = identifier("the transmitting node");
    endOfLine("BO_");
    in_message_ = true;
    const auto id32 = static_cast<std::uint32_t>(dbc_id);
    if (id32 == kIndependentSignalsId) {
      independent_signals_ = true;  // its signals are read and dropped: no frame carries them
      return;
    }
    independent_signals_ = false;
    if (dlc > 8 && std::find(std::begin(kCanFdSizes), std::end(kCanFdSizes), dlc) == std::end(kCanFdSizes)) {
      fail("message " + m.name + " has length " + std::to_string(dlc) +
           " bytes: CAN carries 0-8, CAN FD 12, 16, 20, 24, 32, 48 or 64");
    }
    m.dlc = std::size_t(dlc);
    m.extended = (id32 & kDbcExtendedFlag) != 0;
    m.id = id32 & ~kDbcExtendedFlag;
    if (m.extended && m.id > kMaxExtendedId) {
      fail("message id " + std::to_string(dbc_id) + " (" + hexId(m.id) + " with bit 31) exceeds 29 bits");
    }
    if (!m.extended && m.id > kMaxStandardId) {
      fail("message id " + std::to_string(dbc_id) + " (" + hexId(m.id) +
           ") exceeds 11 bits and lacks bit 31, DBC's mark of a 29-bit id");
    }
    const std::uint32_t key = m.id | (m.extended ? kDbcExtendedFlag : 0);
    if (const auto it = id_index_.find(key); it != id_index_.end()) {
      const Message& other = db_.messages_[it->second];
      fail("message id " + hexId(m.id) + (m.extended ? " (extended)" : "") + " of " + m.name + " is already used by " +
           other.name + " (line " + std::to_string(other.line) + ")");
    }
    if (const auto it = db_.name_index_.find(m.name); it != db_.name_index_.end()) {
      fail("message name " + m.name + " is already used on line " + std::to_string(db_.messages_[it->second].line));
    }
    id_index_.emplace(key, db_.messages_.size());
    db_.name_index_.emplace(m.name, db_.messages_.size());
    db_.messages_.push_back(std::move(m));
    signal_index_.emplace_back();
  }

  void signal() {
    if (!in_message_) failAt(statement_line_, "SG_ outside a message: it must follow its BO_ line");
    Signal s;
    s.line = statement_line_;
    s.name = identifier("a signal name");
    skipSpace();
    if (peek() != ':') {
      const std::string indicator = identifier("a multiplexer indicator (M or mN) or ':'");
      if (indicator == "M") {
        s.mux_role = MuxRole::kMultiplexor;
      } else if (indicator.size() >= 2 && indicator[0] == 'm' && isDigit(indicator[1])) {
        std::size_t digits = 1;
        while (digits < indicator.size() && isDigit(indicator[digits])) ++digits;
        if (digits < indicator.size()) {
          fail("multiplexer indicator " + indicator +
               ": multiplexors inside multiplexed signals (extended multiplexing) are not supported");
        }
        const auto [end, ec] = std::from_chars(indicator.data() + 1, indicator.data() + digits, s.mux_value);
        if (ec != std::errc()) fail("multiplexer value in " + indicator + " is out of range");
        (void)end;
        s.mux_role = MuxRole::kMultiplexed;
      } else {
        fail("'" + indicator + "' is not a multiplexer indicator (M or mN)");
      }
    }
    expect(':', "after the signal name");
    const std::uint64_t start = unsignedInteger("the start bit");
    expect('|', "after the start bit");
    const std::uint64_t length = unsignedInteger("the signal length");
    expect('@', "after the signal length");
    const char order = peek();
    if (order != '0' && order != '1') fail("expected byte order 0 (Motorola) or 1 (Intel) after '@', found " + found());
    advance();
    const char sign = peek();
    if (sign != '+' && sign != '-')
      fail("expected '+' (unsigned) or '-' (signed) after the byte order, found " + found());
    advance();
    expect('(', "before the factor");
    s.factor = number("the factor");
    expect(',', "after the factor");
    s.offset = number("the offset");
    expect(')', "after the offset");
    expect('[', "before the minimum");
    s.minimum = number("the minimum");
    expect('|', "after the minimum");
    s.maximum = number("the maximum");
    expect(']', "after the maximum");
    s.unit = quoted("the unit");
    while (!atLineEnd()) {
      s.receivers.push_back(identifier("a receiving node"));
      accept(',');
    }
    if (length < 1 || length > 64)
      fail("signal " + s.name + " has length " + std::to_string(length) + " (1 to 64 bits)");
    if (start >= kMaxPayloadBytes * 8) {
      fail("signal " + s.name + " starts at bit " + std::to_string(start) + ", beyond any frame (at most 511)");
    }
    if (s.factor == 0.0) fail("signal " + s.name + " has factor 0: no physical value could be encoded");
    s.start_bit = unsigned(start);
    s.length = unsigned(length);
    s.byte_order = order == '1' ? ByteOrder::kIntel : ByteOrder::kMotorola;
    s.is_signed = sign == '-';
    s.prepare();
    if (independent_signals_) return;
    Message& m = db_.messages_.back();
    if (s.bytesNeeded() > m.dlc) {
      fail("signal " + s.name + " (start bit " + std::to_string(s.start_bit) + ", " + std::to_string(s.length) +
           " bits, " + orderName(s.byte_order) + ") needs " + std::to_string(s.bytesNeeded()) + " bytes, beyond the " +
           std::to_string(m.dlc) + "-byte message " + m.name);
    }
    auto& names = signal_index_.back();
    if (const auto it = names.find(s.name); it != names.end()) {
      fail("signal " + s.name + " is already defined in message " + m.name + " (line " +
           std::to_string(m.signal_list[it->second].line) + ")");
    }
    if (s.mux_role == MuxRole::kMultiplexor && m.mux_index_ >= 0) {
      fail("signal " + s.name + " is a second multiplexor in message " + m.name + " (the first is " +
           m.signal_list[std::size_t(m.mux_index_)].name + ")");
    }
    if (s.mux_role == MuxRole::kMultiplexor) m.mux_index_ = int(m.signal_list.size());
    names.emplace(s.name, m.signal_list.size());
    m.signal_list.push_back(std::move(s));
  }

  // The message a statement names by its DBC id (bit 31 for extended), or nullptr.
  Message* messageByDbcId(std::uint64_t dbc_id) {
    if (dbc_id > 0xFFFFFFFFu) return nullptr;
    const auto it = id_index_.find(static_cast<std::uint32_t>(dbc_id));
    return it == id_index_.end() ? nullptr : &db_.messages_[it->second];
  }
  Signal* signalOf(Message* m, const std::string& name) {
    if (m == nullptr) return nullptr;
    const auto& names = signal_index_[std::size_t(m - db_.messages_.data())];
    const auto it = names.find(name);
    return it == names.end() ? nullptr : &m->signal_list[it->second];
  }

  // CM_ [BU_ node | BO_ id | SG_ id signal | EV_ variable] "text" ; Comments on objects the file
  // does not define are dropped: stale comments are common in hand-edited files and harmless.
  void comment() {
    skipSpace();
    if (peek() == '"') {
      quoted("the comment");
    } else {
      const std::string object = identifier("an object type (BU_, BO_, SG_ or EV_) or a string");
      if (object == "BU_" || object == "EV_") {
        identifier("a name");
        quoted("the comment");
      } else if (object == "BO_") {
        Message* m = messageByDbcId(unsignedInteger("a message id"));
        std::string text = quoted("the comment");
        if (m != nullptr) m->comment = std::move(text);
      } else if (object == "SG_") {
        Message* m = messageByDbcId(unsignedInteger("a message id"));
        Signal* s = signalOf(m, identifier("a signal name"));
        std::string text = quoted("the comment");
        if (s != nullptr) s->comment = std::move(text);
      } else {
        fail("CM_ for '" + input::excerpt(object) + "': expected BU_, BO_, SG_, EV_ or a string");
      }
    }
    expect(';', "at the end of CM_");
  }

  // VAL_ id signal (value "text")* ;  or the same for an environment variable (no id), skipped.
  void valueDescriptions() {
    skipSpace();
    if (!isDigit(peek())) {
      skipStatement("VAL_");
      return;
    }
    Message* m = messageByDbcId(unsignedInteger("a message id"));
    Signal* s = signalOf(m, identifier("a signal name"));
    std::vector<std::pair<std::int64_t, std::string>> values;
    while (!accept(';')) {
      if (atEnd()) failAt(statement_line_, "VAL_ has no ';' before the end of the file");
      const std::int64_t value = signedInteger("a value");
      values.emplace_back(value, quoted("the value's description"));
    }
    if (s != nullptr) s->value_descriptions = std::move(values);
  }

  // SIG_VALTYPE_ id signal : 0|1|2 ;  1 = IEEE float (32 bits), 2 = IEEE double (64 bits).
  void signalValueType() {
    const std::uint64_t dbc_id = unsignedInteger("a message id");
    const std::string name = identifier("a signal name");
    expect(':', "after the signal name");
    const std::uint64_t type = unsignedInteger("the value type");
    expect(';', "at the end of SIG_VALTYPE_");
    if (static_cast<std::uint32_t>(dbc_id) == kIndependentSignalsId) return;
    Message* m = messageByDbcId(dbc_id);
    if (m == nullptr)
      failAt(statement_line_, "SIG_VALTYPE_ names message id " + std::to_string(dbc_id) + ", which no BO_ defines");
    Signal* s = signalOf(m, name);
    if (s == nullptr)
      failAt(statement_line_, "SIG_VALTYPE_ names signal " + name + ", which message " + m->name + " has not");
    if (type > 2)
      failAt(statement_line_,
             "SIG_VALTYPE_ of " + name + " is " + std::to_string(type) + " (0 integer, 1 float, 2 double)");
    const unsigned needed = type == 1 ? 32 : 64;
    if (type != 0 && s->length != needed) {
      failAt(statement_line_, "SIG_VALTYPE_ " + std::to_string(type) + " makes " + name + " an IEEE " +
                                  (type == 1 ? "float" : "double") + ", which needs " + std::to_string(needed) +
                                  " bits, not " + std::to_string(s->length));
    }
    if (type != 0 && s->mux_role == MuxRole::kMultiplexor) {
      failAt(statement_line_, "SIG_VALTYPE_ makes the multiplexor " + name + " a float; it must be an integer");
    }
    s->value_type = type == 0 ? ValueType::kInteger : type == 1 ? ValueType::kFloat32 : ValueType::kFloat64;
    s->prepare();
  }

  // --- after the last statement: what needs the whole file

  void finish() {
    for (Message& m : db_.messages_) {
      detail::checkMultiplexing(m, source_);
      detail::checkOverlaps(m, source_);
    }
    for (std::size_t i = 0; i < db_.messages_.size(); ++i) {
      const Message& m = db_.messages_[i];
      if (m.extended) {
        db_.extended_index_.emplace(m.id, i);
      } else {
        db_.standard_index_[m.id] = std::int32_t(i);
      }
    }
  }

  int statement_line_ = 1;
  bool in_message_ = false;           // an SG_ may come: the last statement was BO_ or SG_
  bool independent_signals_ = false;  // the current BO_ is Vector's pseudo-message
  Database db_;
  std::unordered_map<std::uint32_t, std::size_t> id_index_;                 // by DBC id (bit 31 kept)
  std::vector<std::unordered_map<std::string, std::size_t>> signal_index_;  // per message, by name
};

Database parseDbc(const std::string& text, const std::string& source_name) {
  return Parser(text, source_name).run();
}

Database loadDbcFile(const std::string& path) {
  std::string text;
  try {
    text = input::readInputFile(path, "DBC file", kMaxDbcBytes);
  } catch (const input::InputError& e) {
    throw DbcError(e.what());
  }
  return parseDbc(text, path);
}

}  // namespace nf::hal::can::dbc
