#include "codegen/firmware.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "codegen/c_export.hpp"
#include "codegen/pil_controller.hpp"
#include "codegen/test_checkpoint.hpp"
#include "util/test_files.hpp"

namespace buckrl::codegen {
namespace {

namespace fs = std::filesystem;
using util::temp_dir;

bool have_cross_tools() {
  return !find_program("arm-none-eabi-gcc").empty() && !find_program("arm-none-eabi-size").empty();
}

// An export of an untrained default policy in `dir`/c.
std::string exported(const std::string& dir) {
  const std::string ckpt = random_checkpoint(default_config(), dir, 7);
  export_controller(ckpt, dir + "/c", {"paper-startup"});
  return dir + "/c";
}

// `arm-none-eabi-size -A`'s sizes by section name: binutils' reading of the same ELF.
std::map<std::string, std::uint64_t> binutils_sizes(const std::string& elf) {
  std::string out;
  EXPECT_EQ(run_captured("arm-none-eabi-size -A '" + elf + "'", out), 0) << out;
  std::map<std::string, std::uint64_t> m;
  std::istringstream lines(out);
  for (std::string name, size, line; std::getline(lines, line);) {
    std::istringstream w(line);
    if (w >> name >> size && name[0] == '.') m[name] = std::stoull(size);
  }
  return m;
}

TEST(Firmware, TheImageBuildsAndItsSizesAreBinutilsOwn) {
  if (!have_cross_tools()) GTEST_SKIP() << "gcc-arm-none-eabi is not installed";
  const std::string dir = temp_dir("fw_sizes");
  const Image im = build_image(exported(dir), "f32", "O2", dir + "/m4");
  ASSERT_TRUE(fs::is_regular_file(im.elf));
  auto b = binutils_sizes(im.elf);
  EXPECT_EQ(im.image.text, b[".text"]);
  EXPECT_EQ(im.image.rodata, b[".isr_vector"] + b[".rodata"]);  // the table is data
  EXPECT_EQ(im.image.bss, b[".bss"]);
  EXPECT_EQ(im.image.stack, 8192u);
  EXPECT_EQ(im.image.flash(), im.image.text + im.image.rodata + im.image.data);
  // The controller is part of the image, which adds start-up, the loop and the NOP block.
  EXPECT_GT(im.controller.text, 500u);
  EXPECT_GT(im.image.text, im.controller.text + 2000u);
  EXPECT_GE(im.image.bss, 116u);  // the buckrl_state the loop keeps
}

TEST(Firmware, TheBuildScriptBesideTheImageRebuildsItWithoutBuckrl) {
  if (!have_cross_tools()) GTEST_SKIP() << "gcc-arm-none-eabi is not installed";
  const std::string dir = temp_dir("fw_script");
  const Image im = build_image(exported(dir), "q15", "Os", dir + "/m4");
  const std::uint64_t text = im.image.text;
  fs::remove(im.elf);
  std::string out;
  ASSERT_EQ(run_captured("sh '" + dir + "/m4/build.sh' q15 Os", out), 0) << out;
  EXPECT_EQ(elf_sizes(im.elf).text, text);
}

TEST(Firmware, AnImageThatDoesNotFitTheFlashIsRefusedNamingTheSizes) {
  if (!have_cross_tools()) GTEST_SKIP() << "gcc-arm-none-eabi is not installed";
  const std::string dir = temp_dir("fw_budget");
  CrossTarget small;
  small.flash_bytes = 4096;
  try {
    build_image(exported(dir), "f32", "O2", dir + "/m4", small);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("does not fit a cortex-m4f"), std::string::npos) << what;
    EXPECT_NE(what.find("of 4096 B"), std::string::npos) << what;
    EXPECT_NE(what.find(".text"), std::string::npos) << what;
  }
}

TEST(Firmware, NotAnElfIsRefusedNamingTheFile) {
  const std::string dir = temp_dir("fw_notelf");
  std::ofstream(dir + "/x.elf") << "this is text, not an ELF file, long enough to be read as one";
  try {
    elf_sizes(dir + "/x.elf");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("x.elf: not a 32-bit"), std::string::npos) << e.what();
  }
}

// With neither tool on PATH, each refusal names the Debian package to install.
TEST(Firmware, AMissingToolchainOrEmulatorNamesThePackage) {
  const std::string dir = temp_dir("fw_nopath");
  const std::string c = exported(dir);
  const std::string saved = std::getenv("PATH");
  ::setenv("PATH", (dir + "/empty").c_str(), 1);
  std::string build_error, qemu_error;
  try {
    build_image(c, "f32", "O2", dir + "/m4");
  } catch (const std::runtime_error& e) {
    build_error = e.what();
  }
  try {
    PilController p(c, "f32");
  } catch (const std::runtime_error& e) {
    qemu_error = e.what();
  }
  ::setenv("PATH", saved.c_str(), 1);
  EXPECT_NE(build_error.find("gcc-arm-none-eabi"), std::string::npos) << build_error;
  EXPECT_NE(build_error.find("libnewlib-arm-none-eabi"), std::string::npos) << build_error;
  EXPECT_NE(qemu_error.find("install"), std::string::npos) << qemu_error;
  EXPECT_NE(qemu_error.find("qemu-system-arm"), std::string::npos) << qemu_error;
}

TEST(Firmware, ABadVariantOrOptimizationIsRefused) {
  EXPECT_THROW(build_image("/nonexistent", "f64", "O2", "/tmp/x"), std::runtime_error);
  EXPECT_THROW(build_image("/nonexistent", "f32", "O3", "/tmp/x"), std::runtime_error);
}

}  // namespace
}  // namespace buckrl::codegen
