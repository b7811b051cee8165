#include "config/toml_reader.hpp"

#include <fmt/format.h>

#include <cmath>
#include <sstream>

namespace buckrl::config {

const toml::table TableReader::kEmpty{};

namespace {
std::string type_name(const toml::node& n) {
  std::ostringstream os;
  os << n.type();
  return os.str();
}
}  // namespace

toml::table parse_file(const std::string& path) {
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw ConfigError(fmt::format("{}:{}:{}: {}", path, where.line, where.column, e.description()));
  }
}

TableReader::TableReader(const toml::table& table, std::string file, std::string prefix)
    : table_(&table), file_(std::move(file)), prefix_(std::move(prefix)) {}

std::string TableReader::path_of(std::string_view key) const {
  return prefix_.empty() ? std::string(key) : fmt::format("{}.{}", prefix_, key);
}

void TableReader::fail(std::string_view key, std::string_view reason) const {
  throw ConfigError(fmt::format("{}: {}: {}", file_, path_of(key), reason));
}

bool TableReader::has(std::string_view key) const { return table_->contains(key); }

const toml::node* TableReader::get(std::string_view key) {
  const toml::node* n = table_->get(key);
  if (n) used_.emplace(key);
  return n;
}

double TableReader::number(std::string_view key, double fallback) {
  const toml::node* n = get(key);
  if (!n) return fallback;
  double v;
  if (auto f = n->value_exact<double>())
    v = *f;
  else if (auto i = n->value_exact<std::int64_t>())
    v = static_cast<double>(*i);
  else
    fail(key, fmt::format("expected a number, got {}", type_name(*n)));
  if (std::isnan(v)) fail(key, "is NaN");
  return v;
}

double TableReader::required_number(std::string_view key) {
  if (!has(key)) fail(key, "is missing");
  return number(key, 0.0);
}

std::int64_t TableReader::integer(std::string_view key, std::int64_t fallback) {
  const toml::node* n = get(key);
  if (!n) return fallback;
  if (auto i = n->value_exact<std::int64_t>()) return *i;
  fail(key, "expected an integer");
}

bool TableReader::boolean(std::string_view key, bool fallback) {
  const toml::node* n = get(key);
  if (!n) return fallback;
  if (auto b = n->value_exact<bool>()) return *b;
  fail(key, "expected true or false");
}

std::string TableReader::string(std::string_view key, std::string fallback) {
  const toml::node* n = get(key);
  if (!n) return fallback;
  if (auto s = n->value_exact<std::string>()) return *s;
  fail(key, "expected a string");
}

std::string TableReader::required_string(std::string_view key) {
  if (!has(key)) fail(key, "is missing");
  return string(key, {});
}

TableReader TableReader::table(std::string_view key) {
  const toml::node* n = get(key);
  if (!n) return TableReader(kEmpty, file_, path_of(key));
  if (const toml::table* t = n->as_table()) return TableReader(*t, file_, path_of(key));
  fail(key, "expected a table");
}

std::vector<TableReader> TableReader::tables(std::string_view key) {
  std::vector<TableReader> out;
  const toml::node* n = get(key);
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) fail(key, "expected an array of tables ([[...]])");
  for (size_t i = 0; i < a->size(); ++i) {
    const toml::table* t = (*a)[i].as_table();
    if (!t) fail(key, fmt::format("element {} is not a table", i));
    out.emplace_back(*t, file_, fmt::format("{}[{}]", path_of(key), i));
  }
  return out;
}

std::pair<double, double> TableReader::range(std::string_view key,
                                             std::pair<double, double> fallback) {
  const toml::node* n = get(key);
  if (!n) return fallback;
  auto as_number = [&](const toml::node& e) -> double {
    if (auto f = e.value_exact<double>()) return *f;
    if (auto i = e.value_exact<std::int64_t>()) return static_cast<double>(*i);
    fail(key, "expected a number or a [low, high] pair of numbers");
  };
  if (const toml::array* a = n->as_array()) {
    if (a->size() != 2) fail(key, "expected a [low, high] pair");
    const double lo = as_number((*a)[0]), hi = as_number((*a)[1]);
    if (!std::isfinite(lo) || !std::isfinite(hi)) fail(key, "bounds must be finite");
    if (lo > hi) fail(key, fmt::format("low {} exceeds high {}", lo, hi));
    return {lo, hi};
  }
  const double v = as_number(*n);
  if (!std::isfinite(v)) fail(key, "must be finite");
  return {v, v};
}

std::vector<double> TableReader::number_list(std::string_view key, std::vector<double> fallback) {
  const toml::node* n = get(key);
  if (!n) return fallback;
  const toml::array* a = n->as_array();
  if (!a) fail(key, "expected an array of numbers");
  std::vector<double> out;
  for (size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = (*a)[i];
    if (auto f = e.value_exact<double>())
      out.push_back(*f);
    else if (auto v = e.value_exact<std::int64_t>())
      out.push_back(static_cast<double>(*v));
    else
      fail(key, fmt::format("element {} is not a number", i));
    if (!std::isfinite(out.back())) fail(key, fmt::format("element {} is not finite", i));
  }
  return out;
}

std::vector<std::string> TableReader::string_list(std::string_view key,
                                                  std::vector<std::string> fallback) {
  const toml::node* n = get(key);
  if (!n) return fallback;
  const toml::array* a = n->as_array();
  if (!a) fail(key, "expected an array of strings");
  std::vector<std::string> out;
  for (size_t i = 0; i < a->size(); ++i) {
    auto v = (*a)[i].value_exact<std::string>();
    if (!v) fail(key, fmt::format("element {} is not a string", i));
    out.push_back(*v);
  }
  return out;
}

void TableReader::refuse(const Status& status) const {
  if (status.ok()) return;
  const std::string& reason = status.message();
  const std::string key = reason.substr(0, reason.find_first_of(" :"));
  if (!key.empty() && has(key)) {
    std::string rest = reason.substr(key.size());
    rest.erase(0, rest.find_first_not_of(": "));
    fail(key, rest);
  }
  throw ConfigError(
      fmt::format("{}: {}: {}", file_, prefix_.empty() ? "(top level)" : prefix_, reason));
}

void TableReader::finish() const {
  for (auto&& [k, v] : *table_) {
    if (!used_.contains(k.str())) fail(k.str(), "unknown key");
  }
}

}  // namespace buckrl::config
