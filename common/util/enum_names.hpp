#pragma once
/// Enum <-> name, one table per enum: the config files, the CLI, JSON and log lines all spell
/// an enum value through its table, so a value has one name everywhere.
///
/// A table is `constexpr std::array<util::EnumName<E>, N>` next to its enum; lookups are O(N)
/// over a handful of entries, allocation-free (except quoted_names) and thread-safe.

#include <array>
#include <cstddef>
#include <string>
#include <string_view>

namespace buckrl::util {

template <class E>
struct EnumName {
  E value;
  std::string_view name;
};

/// The name of `v`, or "?" for a value the table lacks.
template <class E, std::size_t N>
constexpr std::string_view name_of(const std::array<EnumName<E>, N>& names, E v) {
  for (const auto& n : names)
    if (n.value == v) return n.name;
  return "?";
}

/// Sets `out` to the value named `text` and returns true; false (`out` unchanged) otherwise.
template <class E, std::size_t N>
constexpr bool parse_name(const std::array<EnumName<E>, N>& names, std::string_view text, E& out) {
  for (const auto& n : names)
    if (n.name == text) {
      out = n.value;
      return true;
    }
  return false;
}

/// The names for an error message: "\"a\"", "\"a\" or \"b\"", "\"a\", \"b\" or \"c\"".
template <class E, std::size_t N>
std::string quoted_names(const std::array<EnumName<E>, N>& names) {
  std::string s;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) s += i + 1 == N ? " or " : ", ";
    s += '"';
    s += names[i].name;
    s += '"';
  }
  return s;
}

}  // namespace buckrl::util
