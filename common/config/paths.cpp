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

std::vector<std::string> toml_names(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().extension() == ".toml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace buckrl::config
