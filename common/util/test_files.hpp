#pragma once
/// Scratch files for GoogleTest tests (include from *_test.cpp only): a fresh folder per test
/// process under GoogleTest's TempDir (CTest points it at build/test-tmp), and whole-file reads.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace buckrl::util {

/// TempDir()/PID_NAME, created empty: distinct per test process, so parallel CTest cases
/// never share one.
inline std::string temp_dir(const std::string& name) {
  const std::filesystem::path p =
      std::filesystem::path(::testing::TempDir()) / (std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

/// The whole file (empty if it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

}  // namespace buckrl::util
