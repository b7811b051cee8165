#pragma once
/// Strict reading of TOML files into typed config structs: every key is either consumed or
/// refused, every value type-checked, and every error names the file, the key and the reason.

#include <toml++/toml.h>

#include <functional>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "util/status.hpp"

namespace buckrl::config {

/// A refused config; `what()` reads "FILE: KEY: REASON". Fatal input: the CLI exits with 2.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses a whole file; syntax errors become ConfigError with line and column.
toml::table parse_file(const std::string& path);

/// Read-only cursor over one table that remembers which keys were read.
/// Contract: call `finish()` after reading; it refuses any key that was never read.
class TableReader {
 public:
  TableReader(const toml::table& table, std::string file, std::string prefix);

  bool has(std::string_view key) const;
  double number(std::string_view key, double fallback);
  double required_number(std::string_view key);
  std::int64_t integer(std::string_view key, std::int64_t fallback);
  bool boolean(std::string_view key, bool fallback);
  std::string string(std::string_view key, std::string fallback);
  std::string required_string(std::string_view key);
  /// Sub-table; an absent key yields an empty table.
  TableReader table(std::string_view key);
  /// Array of tables (`[[key]]`); absent yields none.
  std::vector<TableReader> tables(std::string_view key);
  /// Array of numbers; absent yields `fallback`.
  std::vector<double> number_list(std::string_view key, std::vector<double> fallback);
  /// Array of strings; absent yields `fallback`.
  std::vector<std::string> string_list(std::string_view key, std::vector<std::string> fallback);
  /// [lo, hi] pair or single number (fixed value).
  std::pair<double, double> range(std::string_view key, std::pair<double, double> fallback);

  /// Turns a component's validate() error into a ConfigError: when its message starts with a
  /// key of this table ("kvp must be >= 0", "vin_v: lower bound ..."), the error names that key
  /// and the rest of the message; otherwise it names the table and the whole message. No-op for
  /// an ok status.
  void refuse(const Status& status) const;
  /// Throws ConfigError naming `key` and `reason`.
  [[noreturn]] void fail(std::string_view key, std::string_view reason) const;
  void finish() const;
  const std::string& file() const { return file_; }

 private:
  const toml::node* get(std::string_view key);
  std::string path_of(std::string_view key) const;

  const toml::table* table_;
  std::string file_;
  std::string prefix_;
  std::set<std::string, std::less<>> used_;
  static const toml::table kEmpty;
};

}  // namespace buckrl::config
