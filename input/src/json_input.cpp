#include "nf/input/json_input.h"

#include <algorithm>
#include <iterator>
#include <map>
#include <vector>

namespace nf::input {
namespace {

using nlohmann::json;

// A char iterator that publishes how far the parser has read: nlohmann's SAX events carry no
// position, so the handler looks here to put a line number on a duplicate key or a deep '['.
class CountingIterator {
 public:
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;

  CountingIterator(const char* p, const char** consumed) : p_(p), consumed_(consumed) {}
  reference operator*() const { return *p_; }
  CountingIterator& operator++() {
    *consumed_ = ++p_;
    return *this;
  }
  CountingIterator operator++(int) {
    CountingIterator old = *this;
    ++*this;
    return old;
  }
  bool operator==(const CountingIterator& o) const { return p_ == o.p_; }
  bool operator!=(const CountingIterator& o) const { return p_ != o.p_; }

 private:
  const char* p_;
  const char** consumed_;
};

struct Position {
  std::size_t line = 1;
  std::size_t column = 1;
};

Position positionAt(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  Position pos;
  const auto end = text.begin() + static_cast<std::ptrdiff_t>(offset);
  pos.line = 1 + static_cast<std::size_t>(std::count(text.begin(), end, '\n'));
  const std::size_t line_start = offset == 0 ? std::string::npos : text.rfind('\n', offset - 1);
  pos.column = line_start == std::string::npos ? offset + 1 : offset - line_start;
  return pos;
}

// Validates without building anything: depth, duplicate keys, numbers in range, syntax.
class Validator : public nlohmann::json_sax<json> {
 public:
  Validator(const std::string& text, const std::string& source, const char** consumed)
      : text_(text), source_(source), consumed_(consumed) {}

  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }

  bool start_object(std::size_t) override { return open(false); }
  bool start_array(std::size_t) override { return open(true); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }

  bool key(string_t& name) override {
    Level& level = stack_.back();
    const std::size_t line = here().line;
    const auto [it, inserted] = level.key_lines.emplace(name, line);
    level.key = name;
    if (!inserted) {
      fail(line, "duplicate key '" + excerpt(path()) + "' (first at line " + std::to_string(it->second) +
                     "; the second would silently replace the first)");
    }
    return true;
  }

  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception& ex) override {
    const Position pos = positionAt(text_, position == 0 ? 0 : position - 1);
    const std::string field = path();
    if (ex.id == 406) {
      fail(pos.line, (field.empty() ? "" : excerpt(field) + ": ") + "number " + excerpt(last_token) +
                         " is beyond the range of a double");
    }
    if (text_.find_first_not_of(" \t\r\n") == std::string::npos) throw InputError(source_ + ": empty, not JSON");
    throw InputError(source_ + ":" + std::to_string(pos.line) + ":" + std::to_string(pos.column) + ": invalid JSON" +
                     (field.empty() ? std::string() : " (in " + excerpt(field) + ")"));
  }

 private:
  struct Level {
    bool array = false;
    std::size_t index = 0;  // arrays: the element being read
    std::string key;        // objects: the key just read
    std::map<std::string, std::size_t> key_lines;
  };

  Position here() const { return positionAt(text_, static_cast<std::size_t>(*consumed_ - text_.data())); }

  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw InputError(source_ + ":" + std::to_string(line) + ": " + what);
  }

  // The dotted path of the value being read, spelled as the readers' own messages name fields.
  std::string path() const {
    std::string p;
    for (std::size_t i = 0; i < stack_.size(); ++i) {
      const Level& level = stack_[i];
      if (level.array) {
        p += "[" + std::to_string(level.index) + "]";
      } else if (!level.key_lines.empty()) {
        p += (p.empty() ? "" : ".") + level.key;
      }
    }
    return p;
  }

  bool value() {
    if (!stack_.empty() && stack_.back().array) ++stack_.back().index;
    return true;
  }

  bool open(bool array) {
    if (stack_.size() >= static_cast<std::size_t>(kMaxJsonDepth)) {
      const std::string field = path();
      fail(here().line, "nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels" +
                            (field.empty() ? std::string() : " (at " + excerpt(field) + ")"));
    }
    stack_.push_back(Level{array, 0, {}, {}});
    return true;
  }

  bool close() {
    stack_.pop_back();
    return value();
  }

  const std::string& text_;
  const std::string& source_;
  const char** consumed_;
  std::vector<Level> stack_;
};

}  // namespace

json parseJson(const std::string& text, const std::string& source) {
  const char* consumed = text.data();
  Validator validator(text, source, &consumed);
  json::sax_parse(CountingIterator(text.data(), &consumed), CountingIterator(text.data() + text.size(), &consumed),
                  &validator);
  // Validated: the DOM parse below cannot fail, nor nest deeper than kMaxJsonDepth.
  return json::parse(text);
}

json readJsonFile(const std::string& path, const std::string& what) {
  return parseJson(readInputFile(path, what, kMaxConfigFileBytes), path);
}

std::string jsonExcerpt(const json& value, std::size_t max_chars) {
  // Replace, not throw, on invalid UTF-8: building a message must never fail.
  return excerpt(value.dump(-1, ' ', false, json::error_handler_t::replace), max_chars);
}

}  // namespace nf::input
