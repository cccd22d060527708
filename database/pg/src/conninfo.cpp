// The one redaction of libpq connection strings (nf/database/pg/conninfo.h). libpq parses a
// connection string into values but says nothing of where in the text they were, so the spans to
// hide are found here, following libpq's grammar (the PostgreSQL 15 manual, "Connection Strings",
// sections 34.1.1.1 keyword/value and 34.1.1.2 URIs, and libpq's conninfo_parse and
// conninfo_uri_parse_options), and PQconninfoParse says whether libpq reads the string at all.
#include "nf/database/pg/conninfo.h"

#include <libpq-fe.h>

#include <algorithm>
#include <cctype>
#include <cstddef>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace nf::db::pg {
namespace {

struct Span {
  std::size_t begin = 0;
  std::size_t end = 0;  // one past
  std::string key;      // libpq's keyword ("password" for a URI's user:password@)
  std::string replacement = kRedacted;
  bool secret = true;  // false: a passfile, or a nested string's redaction that hides nothing
};

std::vector<Span> secretSpans(const std::string& s);

constexpr std::string_view kUriPrefixes[] = {"postgresql://", "postgres://"};

std::size_t libpqUriPrefix(const std::string& s) {
  for (const std::string_view p : kUriPrefixes) {
    if (s.compare(0, p.size(), p) == 0) return p.size();
  }
  return 0;
}

// Any RFC 3986 scheme followed by "://": a mistyped "postgresq://u:pw@h" is still hidden.
std::size_t anyUriPrefix(const std::string& s) {
  if (s.empty() || !std::isalpha(static_cast<unsigned char>(s[0]))) return 0;
  std::size_t i = 1;
  while (i < s.size() && (std::isalnum(static_cast<unsigned char>(s[i])) || s[i] == '+' || s[i] == '-' || s[i] == '.'))
    ++i;
  return s.compare(i, 3, "://") == 0 ? i + 3 : 0;
}

bool libpqParses(const std::string& s) {
  char* err = nullptr;
  PQconninfoOption* opts = PQconninfoParse(s.c_str(), &err);
  if (err) PQfreemem(err);
  if (!opts) return false;
  PQconninfoFree(opts);
  return true;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// libpq's secret keywords, and anything else named like one (a misspelt "Password=" that libpq
// refuses is still a password to the person who typed it).
bool isSecretKey(const std::string& key) {
  return key == "password" || key == "sslpassword" || key == "passfile" || lower(key).find("pass") != std::string::npos;
}

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// URI query keys are percent-decoded by libpq before it looks them up (conninfo_uri_decode), so
// "pass%77ord" is the password.
std::string percentDecoded(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      const int hi = hexValue(s[i + 1]);
      const int lo = hexValue(s[i + 2]);
      if (hi >= 0 && lo >= 0) {
        out += static_cast<char>(hi * 16 + lo);
        i += 2;
        continue;
      }
    }
    out += s[i];
  }
  return out;
}

bool isSpace(char c) {
  return std::isspace(static_cast<unsigned char>(c)) != 0;
}

// Whether a keyword/value pair ("ident =") starts at `i`.
bool pairStartsAt(const std::string& s, std::size_t i) {
  if (i >= s.size() || !(std::isalpha(static_cast<unsigned char>(s[i])) || s[i] == '_')) return false;
  while (i < s.size() && (std::isalnum(static_cast<unsigned char>(s[i])) || s[i] == '_')) ++i;
  while (i < s.size() && isSpace(s[i])) ++i;
  return i < s.size() && s[i] == '=';
}

// The end of a secret value that libpq ended at `end`: on to the white space before the next
// pair, so that a value libpq would cut short ("pa ss", "a'b") is hidden whole. When libpq parses
// the string, the next pair starts right after the white space, and this is libpq's end.
std::size_t secretEnd(const std::string& s, std::size_t end) {
  for (std::size_t i = end; i < s.size(); ++i) {
    if (isSpace(s[i])) {
      std::size_t j = i;
      while (j < s.size() && isSpace(s[j])) ++j;
      if (j >= s.size() || pairStartsAt(s, j)) return i;
      i = j - 1;
    }
  }
  return s.size();
}

// Keyword/value form: `key = value`, values unquoted (backslash escapes the next character) or in
// single quotes (backslash escapes the quote and itself).
std::vector<Span> keywordValueSpans(const std::string& s) {
  std::vector<Span> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && isSpace(s[i])) ++i;
    const std::size_t key_begin = i;
    while (i < s.size() && !isSpace(s[i]) && s[i] != '=') ++i;
    const std::string key = s.substr(key_begin, i - key_begin);
    std::size_t j = i;
    while (j < s.size() && isSpace(s[j])) ++j;
    if (j >= s.size() || s[j] != '=') {
      if (i == key_begin) ++i;  // a stray character: step over it
      continue;                 // a word without '=' (libpq refuses it); the next may be a pair
    }
    i = j + 1;
    while (i < s.size() && isSpace(s[i])) ++i;
    const std::size_t value_begin = i;
    if (i < s.size() && s[i] == '\'') {
      for (++i; i < s.size() && s[i] != '\''; ++i) {
        if (s[i] == '\\') ++i;
      }
      if (i < s.size()) ++i;  // the closing quote
    } else {
      for (; i < s.size() && !isSpace(s[i]); ++i) {
        if (s[i] == '\\') ++i;
      }
    }
    i = std::min(i, s.size());
    if (isSecretKey(key)) {
      const std::size_t end = secretEnd(s, i);
      if (end > value_begin) out.push_back({value_begin, end, key, kRedacted, key != "passfile"});
      i = end;
    } else if (s.find("://", value_begin) < i) {
      // A value that is itself a URI (dbname=postgresql://u:pw@h/db, which some tools expand):
      // its own secrets are hidden, the rest shown.
      const bool quoted = s[value_begin] == '\'' && i - value_begin >= 2 && s[i - 1] == '\'';
      const std::size_t inner_begin = quoted ? value_begin + 1 : value_begin;
      const std::size_t inner_end = quoted ? i - 1 : i;
      const std::string inner = s.substr(inner_begin, inner_end - inner_begin);
      const std::vector<Span> nested = secretSpans(inner);
      if (!nested.empty()) {
        bool secret = false;
        for (const Span& n : nested) secret = secret || n.secret;
        out.push_back({inner_begin, inner_end, key, redactConninfo(inner), secret});
      }
    }
  }
  return out;
}

// URI form: scheme://[user[:password]@][netloc][/dbname][?param=value&...].
std::vector<Span> uriSpans(const std::string& s, std::size_t prefix, bool parses) {
  std::vector<Span> out;
  // Where the user information ends. libpq's rule: the first '@' before any '/'. Also the last '@'
  // before the first '?' (a '/' in an unencoded password makes libpq read "user:pa" as host and
  // port, but the person meant a password), and on a string libpq refuses, the last '@' of all.
  std::size_t at = std::string::npos;
  for (std::size_t i = prefix; i < s.size() && s[i] != '/'; ++i) {
    if (s[i] == '@') {
      at = i;
      break;
    }
  }
  const std::size_t first_query = s.find('?', prefix);
  const std::size_t before_query = s.rfind('@', first_query == std::string::npos ? std::string::npos : first_query);
  auto later = [&at](std::size_t candidate) {
    if (candidate != std::string::npos && (at == std::string::npos || candidate > at)) at = candidate;
  };
  if (before_query != std::string::npos && before_query >= prefix) later(before_query);
  if (!parses) {
    const std::size_t last = s.rfind('@');
    if (last != std::string::npos && last >= prefix) later(last);
  }
  std::size_t rest = prefix;
  if (at != std::string::npos) {
    const std::size_t colon = s.find(':', prefix);
    if (colon < at && colon + 1 < at) out.push_back({colon + 1, at, "password"});
    rest = at + 1;
  }
  const std::size_t query = s.find('?', rest);
  if (query == std::string::npos) return out;
  std::size_t i = query + 1;
  while (i <= s.size()) {
    std::size_t amp = s.find('&', i);
    if (amp == std::string::npos) amp = s.size();
    const std::size_t eq = s.find('=', i);
    if (eq < amp) {
      const std::string key = percentDecoded(std::string_view(s).substr(i, eq - i));
      if (isSecretKey(key)) {
        // On to the next '&' that starts a key=value pair: an unencoded '&' inside a password
        // makes libpq refuse the string, and the part after it is still the password.
        std::size_t end = amp;
        while (end < s.size()) {
          const std::size_t next_amp = s.find('&', end + 1);
          const std::size_t next_eq = s.find('=', end + 1);
          if (next_eq != std::string::npos && next_eq < (next_amp == std::string::npos ? s.size() : next_amp)) break;
          end = next_amp == std::string::npos ? s.size() : next_amp;
        }
        if (end > eq + 1) out.push_back({eq + 1, end, key, kRedacted, key != "passfile"});
        amp = end;
      }
    }
    i = amp + 1;
  }
  return out;
}

std::vector<Span> secretSpans(const std::string& s) {
  const bool parses = libpqParses(s);
  if (const std::size_t p = libpqUriPrefix(s)) return uriSpans(s, p, parses);
  if (const std::size_t p = anyUriPrefix(s)) return uriSpans(s, p, false);
  if (s.find('=') != std::string::npos) return keywordValueSpans(s);
  return {};
}

}  // namespace

bool isLabConnection(const std::string& db) {
  return libpqUriPrefix(db) != 0 || db.find('=') != std::string::npos;
}

std::string redactConninfo(const std::string& conninfo) {
  std::vector<Span> spans = secretSpans(conninfo);
  std::sort(spans.begin(), spans.end(), [](const Span& a, const Span& b) { return a.begin > b.begin; });
  std::string out = conninfo;
  std::size_t limit = out.size();
  for (const Span& s : spans) {
    if (s.end > limit) continue;  // overlapping spans cannot occur; be safe if they did
    out.replace(s.begin, s.end - s.begin, s.replacement);
    limit = s.begin;
  }
  return out;
}

bool holdsSecret(const std::string& conninfo) {
  const std::vector<Span> spans = secretSpans(conninfo);
  return std::any_of(spans.begin(), spans.end(), [](const Span& s) { return s.secret; });
}

std::string redactPlanJson(const std::string& plan_json) {
  nlohmann::json doc = nlohmann::json::parse(plan_json, nullptr, false);
  if (!doc.is_object()) return plan_json;
  const auto it = doc.find("publish_to");
  if (it == doc.end() || !it->is_string()) return plan_json;
  const std::string given = it->get<std::string>();
  const std::string shown = redactConninfo(given);
  if (shown == given) return plan_json;
  *it = shown;
  return doc.dump(2);
}

}  // namespace nf::db::pg
