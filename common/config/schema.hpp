#pragma once
/// Config sections described once. A section is an array of `Key<S>`: the TOML key, the member
/// of struct S it fills, its unit and the values it may take. Reading (with the range checks),
/// writing and the key reference (`buckrl config keys`) are all driven from that array, so a key
/// cannot be read under one name and written under another, or checked in one place only.
///
/// Checks that relate several keys stay in the component's own `validate()` (TableReader::refuse
/// turns its message into a ConfigError naming the key).
///
/// Contract: read_keys and write_keys are O(keys); not thread-safe on the same TableReader.

#include <fmt/format.h>
#include <toml++/toml.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "config/toml_reader.hpp"
#include "util/enum_names.hpp"

namespace buckrl::config {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// An enum member spelt through its util::EnumName table.
template <class S>
struct EnumMember {
  std::string_view (*get)(const S&);
  bool (*set)(S&, std::string_view);
  std::string (*choices)();  ///< "\"a\" or \"b\"", for the error message
};

/// `enum_member<S, &S::loss, kLossNames>()`: the EnumMember of an enum data member.
template <class S, auto Member, const auto& Names>
constexpr EnumMember<S> enum_member() {
  return {[](const S& s) { return util::name_of(Names, s.*Member); },
          [](S& s, std::string_view text) { return util::parse_name(Names, text, s.*Member); },
          [] { return util::quoted_names(Names); }};
}

template <class S>
struct Key {
  using Member = std::variant<double S::*, int S::*, std::uint64_t S::*, bool S::*,
                              std::vector<double> S::*, std::vector<int> S::*,
                              std::vector<std::string> S::*, std::string S::*, EnumMember<S>>;
  enum class Write {
    kAlways,
    kIfSet,  ///< Only when nonzero (numbers) or true: older files keep their fingerprint.
  };

  const char* name;
  Member member;
  const char* unit = "";  ///< SI unit of the value ("V", "s", "H"); empty when dimensionless
  double lo = -kInf;      ///< Allowed values (numbers, counts, each element of a list).
  double hi = kInf;
  bool lo_open = false;  ///< lo itself excluded
  bool hi_open = false;  ///< hi itself excluded
  Write write = Write::kAlways;
  /// The key is read only when this holds (keys of one mode); null = always.
  bool (*applies)(const S&) = nullptr;
  /// The key is written only when this holds too (keys that mean something in fewer modes than
  /// they are accepted in); null = whenever it applies.
  bool (*written)(const S&) = nullptr;
  const char* doc = "";  ///< One line for the key reference.
};

/// A closed, open or half-open interval of allowed values.
struct Interval {
  double lo = -kInf, hi = kInf;
  bool lo_open = false, hi_open = false;
  bool contains(double v) const {
    return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  bool bounded() const { return lo > -kInf || hi < kInf; }
  /// "in [0, 1)", "> 0", ">= 1", "<= 1e+08".
  std::string text() const;
};

namespace detail {

template <class S>
Interval interval(const Key<S>& k) {
  return {k.lo, k.hi, k.lo_open, k.hi_open};
}

template <class S>
[[noreturn]] void refuse_value(TableReader& t, std::string_view name, const Key<S>& k,
                               const Interval& r, double v) {
  (void)k;  // the unit is in the key's name
  t.fail(name, fmt::format("must be {}, got {}", r.text(), v));
}

template <class S>
void check(TableReader& t, std::string_view name, const Key<S>& k, double v) {
  if (const Interval r = interval(k); !r.contains(v)) refuse_value(t, name, k, r, v);
}

/// An integer key, also held to the range of its C++ type [type_lo, type_hi].
template <class S>
std::int64_t integer_in(TableReader& t, std::string_view name, const Key<S>& k,
                        std::int64_t fallback, double type_lo, double type_hi) {
  const std::int64_t v = t.integer(name, fallback);
  Interval r = interval(k);
  if (r.lo < type_lo) r.lo = type_lo, r.lo_open = false;
  if (r.hi > type_hi) r.hi = type_hi, r.hi_open = false;
  if (!r.contains(static_cast<double>(v))) refuse_value(t, name, k, r, static_cast<double>(v));
  return v;
}

}  // namespace detail

/// Reads every key of `keys` that applies to `s` (as `s` stands when the key comes up: a
/// mode key listed first decides which later keys exist), keeping `s`'s value where the file
/// has none. `prefix` goes before every key name (a struct nested under a name stem).
/// Throws ConfigError naming the key, its range and the value it refused.
template <class S>
void read_keys(TableReader& t, S& s, std::span<const Key<S>> keys, std::string_view prefix = {}) {
  for (const Key<S>& k : keys) {
    if (k.applies && !k.applies(s)) continue;
    const std::string name = std::string(prefix) + k.name;
    std::visit(
        [&](auto m) {
          using M = decltype(m);
          if constexpr (std::is_same_v<M, double S::*>) {
            s.*m = t.number(name, s.*m);
            detail::check(t, name, k, s.*m);
          } else if constexpr (std::is_same_v<M, int S::*>) {
            s.*m = static_cast<int>(detail::integer_in(t, name, k, s.*m,
                                                       std::numeric_limits<int>::min(),
                                                       std::numeric_limits<int>::max()));
          } else if constexpr (std::is_same_v<M, std::uint64_t S::*>) {
            s.*m = static_cast<std::uint64_t>(
                detail::integer_in(t, name, k, static_cast<std::int64_t>(s.*m), 0.0, kInf));
          } else if constexpr (std::is_same_v<M, bool S::*>) {
            s.*m = t.boolean(name, s.*m);
          } else if constexpr (std::is_same_v<M, std::vector<double> S::*>) {
            s.*m = t.number_list(name, s.*m);
            for (double v : s.*m) detail::check(t, name, k, v);
          } else if constexpr (std::is_same_v<M, std::vector<int> S::*>) {
            std::vector<double> fallback((s.*m).begin(), (s.*m).end());
            (s.*m).clear();
            for (double v : t.number_list(name, fallback)) {
              if (v != std::floor(v)) t.fail(name, fmt::format("{} is not an integer", v));
              detail::check(t, name, k, v);
              (s.*m).push_back(static_cast<int>(v));
            }
          } else if constexpr (std::is_same_v<M, std::vector<std::string> S::*>) {
            s.*m = t.string_list(name, s.*m);
          } else if constexpr (std::is_same_v<M, std::string S::*>) {
            s.*m = t.string(name, s.*m);
          } else {
            const std::string text = t.string(name, std::string(m.get(s)));
            if (!m.set(s, text))
              t.fail(name, fmt::format("expected {}, got \"{}\"", m.choices(), text));
          }
        },
        k.member);
  }
}

/// Writes every key of `keys` that is written for `s` into `out` (Write::kIfSet keys only when
/// set), each name after `prefix`.
template <class S>
void write_keys(toml::table& out, const S& s, std::span<const Key<S>> keys,
                std::string_view prefix = {}) {
  for (const Key<S>& k : keys) {
    if ((k.applies && !k.applies(s)) || (k.written && !k.written(s))) continue;
    const std::string name = std::string(prefix) + k.name;
    std::visit(
        [&](auto m) {
          using M = decltype(m);
          if constexpr (std::is_same_v<M, EnumMember<S>>) {
            out.insert(name, std::string(m.get(s)));
          } else {
            const auto& v = s.*m;
            using V = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<V, std::string>) {
              out.insert(name, v);
            } else if constexpr (std::is_arithmetic_v<V>) {
              if (k.write == Key<S>::Write::kIfSet && v == V{}) return;
              if constexpr (std::is_same_v<V, bool> || std::is_same_v<V, double>)
                out.insert(name, v);
              else
                out.insert(name, static_cast<std::int64_t>(v));
            } else {
              toml::array a;
              for (const auto& x : v) a.push_back(x);
              out.insert(name, std::move(a));
            }
          }
        },
        k.member);
  }
}

/// One line per key: "section.key  unit  range  doc", for the key reference.
template <class S>
std::string describe_keys(std::string_view section, std::span<const Key<S>> keys,
                          std::string_view prefix = {}) {
  std::string text;
  for (const Key<S>& k : keys) {
    std::string range;
    if (const auto* e = std::get_if<EnumMember<S>>(&k.member))
      range = e->choices();
    else if (std::holds_alternative<bool S::*>(k.member))
      range = "true or false";
    else if (!std::holds_alternative<std::vector<std::string> S::*>(k.member) &&
             !std::holds_alternative<std::string S::*>(k.member) && detail::interval(k).bounded())
      range = detail::interval(k).text();
    text += fmt::format("{:<36} {:<8} {:<22} {}\n", fmt::format("{}.{}{}", section, prefix, k.name),
                        k.unit, range, k.doc);
  }
  return text;
}

}  // namespace buckrl::config
