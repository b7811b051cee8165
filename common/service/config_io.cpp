#include "service/config_io.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>

#include "config/toml_reader.hpp"

namespace buckrl::service {

void apply_override(toml::table& doc, const std::string& kv) {
  const auto eq = kv.find('=');
  const auto dot = kv.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq)
    throw config::ConfigError(fmt::format("--set {}: expected SECTION.KEY=VALUE", kv));
  const std::string section = kv.substr(0, dot), key = kv.substr(dot + 1, eq - dot - 1),
                    value = kv.substr(eq + 1);
  if (!doc.contains(section)) doc.insert(section, toml::table{});
  toml::table* t = doc[section].as_table();
  if (!t) throw config::ConfigError(fmt::format("--set {}: {} is not a table", kv, section));
  char* end = nullptr;
  const double num = std::strtod(value.c_str(), &end);
  const bool is_int = !value.empty() && value.find_first_not_of("-0123456789") == std::string::npos;
  if (is_int)
    t->insert_or_assign(key, static_cast<std::int64_t>(std::stoll(value)));
  else if (!value.empty() && end == value.c_str() + value.size())
    t->insert_or_assign(key, num);
  else if (value == "true" || value == "false")
    t->insert_or_assign(key, value == "true");
  else if (!value.empty() && value.front() == '[') {
    try {
      toml::table tmp = toml::parse("v = " + value);
      t->insert_or_assign(key, *tmp["v"].as_array());
    } catch (const toml::parse_error& e) {
      throw config::ConfigError(fmt::format("--set {}: bad array: {}", kv, e.description()));
    }
  } else
    t->insert_or_assign(key, value);
}

config::RunConfig load_config(const std::string& path_in, const std::vector<std::string>& sets) {
  const std::string path = path_in.empty() ? config::default_config_path() : path_in;
  if (!std::filesystem::exists(path)) throw config::ConfigError(path + ": no such file");
  toml::table doc = config::parse_file(path);
  for (const auto& kv : sets) apply_override(doc, kv);
  return config::parse_run_config(doc, path);
}

}  // namespace buckrl::service
