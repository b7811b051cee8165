#include "config/overrides.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cstdint>
#include <optional>

#include "config/toml_reader.hpp"

namespace buckrl::config {
namespace {

std::optional<std::int64_t> whole_integer(const std::string& v) {
  std::int64_t x = 0;
  const char* end = v.data() + v.size();
  const auto [p, ec] = std::from_chars(v.data(), end, x);
  if (v.empty() || ec != std::errc() || p != end) return std::nullopt;
  return x;
}

std::optional<double> whole_number(const std::string& v) {
  double x = 0.0;
  const char* end = v.data() + v.size();
  const auto [p, ec] = std::from_chars(v.data(), end, x);
  if (v.empty() || ec != std::errc() || p != end) return std::nullopt;
  return x;
}

}  // namespace

std::string split_override(std::string_view text, std::string& key, std::string& value) {
  const auto eq = text.find('=');
  if (eq == std::string_view::npos || eq == 0) return "expected KEY=VALUE";
  key = std::string(text.substr(0, eq));
  value = std::string(text.substr(eq + 1));
  return {};
}

void apply_override(toml::table& doc, const std::string& kv) {
  std::string path, value;
  const auto dot = kv.find('.');
  if (!split_override(kv, path, value).empty() || dot == std::string::npos || dot >= path.size() ||
      dot == 0 || dot + 1 == path.size())
    throw ConfigError(fmt::format("--set {}: expected SECTION.KEY=VALUE", kv));
  const std::string section = path.substr(0, dot), key = path.substr(dot + 1);
  if (!doc.contains(section)) doc.insert(section, toml::table{});
  toml::table* t = doc[section].as_table();
  if (!t) throw ConfigError(fmt::format("--set {}: {} is not a table", kv, section));
  if (const auto i = whole_integer(value))
    t->insert_or_assign(key, *i);
  else if (const auto x = whole_number(value))
    t->insert_or_assign(key, *x);
  else if (value == "true" || value == "false")
    t->insert_or_assign(key, value == "true");
  else if (!value.empty() && value.front() == '[') {
    try {
      toml::table tmp = toml::parse("v = " + value);
      t->insert_or_assign(key, *tmp["v"].as_array());
    } catch (const toml::parse_error& e) {
      throw ConfigError(fmt::format("--set {}: bad array: {}", kv, e.description()));
    }
  } else {
    t->insert_or_assign(key, value);  // the config's reader refuses a string where it wants more
  }
}

std::string parse_number_override(std::string_view text, std::pair<std::string, double>& out) {
  std::string value;
  if (auto e = split_override(text, out.first, value); !e.empty()) return e;
  const auto x = whole_number(value);
  if (!x) return fmt::format("value of {} is not a number: \"{}\"", out.first, value);
  out.second = *x;
  return {};
}

}  // namespace buckrl::config
