#include "config/paths.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#ifndef BUCKRL_DATA_DIR
#define BUCKRL_DATA_DIR "deploy"
#endif

namespace buckrl::config {

std::string data_dir() {
  if (const char* d = std::getenv("BUCKRL_DATA_DIR"); d && *d) return d;
  return BUCKRL_DATA_DIR;
}

std::string default_config_path() { return data_dir() + "/configs/default.toml"; }

std::string scenario_dir() { return data_dir() + "/scenarios"; }

std::string scenario_path(const std::string& name_or_path) {
  const std::string path = name_or_path.ends_with(".toml")
                               ? name_or_path
                               : scenario_dir() + "/" + name_or_path + ".toml";
  return std::filesystem::is_regular_file(path) ? path : std::string{};
}

std::string controller_dir() { return data_dir() + "/controllers"; }

std::string named_controller_path(const std::string& name) {
  if (name.empty() || name.find('/') != std::string::npos || name.front() == '.') return {};
  const std::string path = controller_dir() + "/" + name + ".toml";
  return std::filesystem::is_regular_file(path) ? path : std::string{};
}

std::vector<std::string> toml_names(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().extension() == ".toml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace buckrl::config
