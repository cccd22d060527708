#pragma once
// The names of an enum's values, kept as one table that is read both ways: a name written to a
// file, a report or a message and the parse of that name cannot drift apart. Every name is a
// string literal, so a name's data() is a NUL-terminated C string (for the `const char*` APIs).
// This lives in estimation/ because it is the lowest library: hal/, bench/ and app/ all use it.
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace nf {

template <typename E>
struct EnumName {
  E value;
  std::string_view name;
};

/// A table of N {value, name} pairs; `EnumNames<Algorithm, 4> kNames = {{{..., "fixed"}, ...}};`
template <typename E, std::size_t N>
using EnumNames = std::array<EnumName<E>, N>;

/// The name of `value`, or `fallback` when the table does not list it (a value cast from an
/// out-of-range integer, or a code a device sent).
template <typename E, std::size_t N>
constexpr std::string_view nameOf(const EnumNames<E, N>& table, E value, std::string_view fallback = "unknown") {
  for (const EnumName<E>& e : table) {
    if (e.value == value) return e.name;
  }
  return fallback;
}

/// The value named exactly `name` (case-sensitive), or none.
template <typename E, std::size_t N>
constexpr std::optional<E> fromName(const EnumNames<E, N>& table, std::string_view name) {
  for (const EnumName<E>& e : table) {
    if (e.name == name) return e.value;
  }
  return std::nullopt;
}

/// The names in table order joined by `separator`, for "is not one of: a, b, c" messages.
template <typename E, std::size_t N>
std::string nameList(const EnumNames<E, N>& table, std::string_view separator = ", ") {
  std::string out;
  for (const EnumName<E>& e : table) {
    if (!out.empty()) out += separator;
    out += e.name;
  }
  return out;
}

/// For a static_assert beside each table: two equal names would make fromName ambiguous, two
/// equal values would make nameOf depend on the order.
template <typename E, std::size_t N>
constexpr bool namesAreUnique(const EnumNames<E, N>& table) {
  for (std::size_t i = 0; i < N; ++i) {
    for (std::size_t j = i + 1; j < N; ++j) {
      if (table[i].name == table[j].name || table[i].value == table[j].value) return false;
    }
  }
  return true;
}

}  // namespace nf
