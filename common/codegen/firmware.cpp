#include "codegen/firmware.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace buckrl::codegen {

namespace fs = std::filesystem;

namespace {

constexpr const char* kPackages = "gcc-arm-none-eabi and libnewlib-arm-none-eabi";

// The build script written beside the image: `sh build.sh VARIANT OPT` rebuilds it with the
// same commands buckrl ran. The controller is compiled alone first so its own size is known.
std::string build_script() {
  return fmt::format(
      "#!/bin/sh\n"
      "# Builds pil_$1_$2.elf (VARIANT f32 or q15, OPT O2 or Os) for QEMU's mps2-an386.\n"
      "set -e\n"
      "cd \"$(dirname \"$0\")\"\n"
      "FLAGS='{} -I.'\n"
      "arm-none-eabi-gcc $FLAGS -$2 -c -o controller_$1_$2.o buckrl_controller_$1.c\n"
      "arm-none-eabi-gcc $FLAGS -$2 -nostartfiles --specs=nano.specs -T mps2_an386.ld \\\n"
      "  -Wl,--gc-sections -o pil_$1_$2.elf startup_m4.c pil_main.c controller_$1_$2.o\n",
      kCortexM4fFlags);
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
  if (!f.flush()) throw std::runtime_error(fmt::format("cannot write {}", p.string()));
}

// Writes the firmware, the export's header and `variant` source, and build.sh into `out`.
void stage_sources(const fs::path& export_dir, const std::string& variant, const fs::path& out) {
  const std::string source = fmt::format("buckrl_controller_{}.c", variant);
  for (const char* name : {"buckrl_controller.h", source.c_str()})
    if (!fs::is_regular_file(export_dir / name))
      throw std::runtime_error(
          fmt::format("{}: no {} (write it with buckrl export --policy CKPT --out {})",
                      export_dir.string(), name, export_dir.string()));
  fs::create_directories(out);
  for (const auto& f : firmware_files()) write_file(out / f.name, f.text);
  for (const char* name : {"buckrl_controller.h", source.c_str()})
    if (fs::absolute(export_dir / name) != fs::absolute(out / name))
      fs::copy_file(export_dir / name, out / name, fs::copy_options::overwrite_existing);
  write_file(out / "build.sh", build_script());
}

void require_toolchain() {
  if (find_program("arm-none-eabi-gcc").empty())
    throw std::runtime_error(
        fmt::format("arm-none-eabi-gcc not found: the Cortex-M4F image needs Debian's {} "
                    "(./buckrl.sh deps mcu installs them)",
                    kPackages));
  std::string out;
  run_captured("arm-none-eabi-gcc -print-file-name=nano.specs", out);
  if (out.find('/') == std::string::npos)
    throw std::runtime_error(
        fmt::format("arm-none-eabi-gcc finds no newlib (nano.specs): install Debian's {} "
                    "(./buckrl.sh deps mcu installs them)",
                    kPackages));
}

void check_budget(const Image& im, const CrossTarget& t) {
  const SectionSizes& s = im.image;
  if (s.flash() <= t.flash_bytes && s.ram() <= t.ram_bytes) return;
  throw std::runtime_error(fmt::format(
      "{} does not fit a {}: flash {} B (.text {} + .rodata {} + .data {}) of {} B, RAM {} B "
      "(.data {} + .bss {} + stack {}) of {} B",
      im.elf, t.name, s.flash(), s.text, s.rodata, s.data, t.flash_bytes, s.ram(), s.data, s.bss,
      s.stack, t.ram_bytes));
}

template <typename T>
T read_le(const std::string& b, std::size_t at) {
  T v{};
  if (at + sizeof(T) > b.size()) throw std::out_of_range("ELF truncated");
  std::memcpy(&v, b.data() + at, sizeof(T));
  return v;
}

}  // namespace

int run_captured(const std::string& cmd, std::string& output) {
  output.clear();
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) {
    output = "cannot run: " + cmd;
    return -1;
  }
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) output += buf.data();
  return ::pclose(p);
}

std::string find_program(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "");
  for (std::string d; std::getline(dirs, d, ':');) {
    const fs::path p = fs::path(d.empty() ? "." : d) / name;
    if (::access(p.c_str(), X_OK) == 0) return p.string();
  }
  return {};
}

SectionSizes elf_sizes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  const std::string b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (b.size() < 52 ||
      b.compare(0, 4,
                "\x7f"
                "ELF") != 0 ||
      b[4] != 1 || b[5] != 1)
    throw std::runtime_error(path + ": not a 32-bit little-endian ELF file");
  SectionSizes s;
  try {
    const auto shoff = read_le<std::uint32_t>(b, 0x20);
    const auto shentsize = read_le<std::uint16_t>(b, 0x2E);
    const auto shnum = read_le<std::uint16_t>(b, 0x30);
    const auto shstrndx = read_le<std::uint16_t>(b, 0x32);
    const auto names = read_le<std::uint32_t>(b, shoff + shstrndx * shentsize + 16);
    for (std::uint32_t i = 0; i < shnum; ++i) {
      const std::size_t h = shoff + static_cast<std::size_t>(i) * shentsize;
      const auto flags = read_le<std::uint32_t>(b, h + 8);
      const auto size = read_le<std::uint32_t>(b, h + 20);
      if (!(flags & 0x2u)) continue;  // SHF_ALLOC: occupies the target's memory
      const bool nobits = read_le<std::uint32_t>(b, h + 4) == 8u;
      const std::string name = b.c_str() + names + read_le<std::uint32_t>(b, h);
      if (name == ".stack")
        s.stack += size;
      else if (nobits)
        s.bss += size;
      else if (flags & 0x4u)
        s.text += size;  // SHF_EXECINSTR
      else if (flags & 0x1u)
        s.data += size;  // SHF_WRITE
      else
        s.rodata += size;
    }
  } catch (const std::out_of_range&) {
    throw std::runtime_error(path + ": ELF section headers out of the file");
  }
  return s;
}

Image build_image(const std::string& export_dir, const std::string& variant, const std::string& opt,
                  const std::string& out_dir, const CrossTarget& target) {
  if (variant != "f32" && variant != "q15")
    throw std::runtime_error(fmt::format("variant must be f32 or q15, not \"{}\"", variant));
  if (opt != "O2" && opt != "Os")
    throw std::runtime_error(fmt::format("optimization must be O2 or Os, not \"{}\"", opt));
  require_toolchain();
  const fs::path out = out_dir;
  stage_sources(export_dir, variant, out);
  std::string log;
  const std::string cmd = fmt::format("sh '{}' {} {}", (out / "build.sh").string(), variant, opt);
  if (run_captured(cmd, log) != 0)
    throw std::runtime_error(fmt::format("{} failed:\n{}", cmd, log.empty() ? "no output" : log));
  Image im;
  im.elf = (out / fmt::format("pil_{}_{}.elf", variant, opt)).string();
  im.variant = variant;
  im.opt = opt;
  im.image = elf_sizes(im.elf);
  im.controller = elf_sizes((out / fmt::format("controller_{}_{}.o", variant, opt)).string());
  check_budget(im, target);
  return im;
}

}  // namespace buckrl::codegen
