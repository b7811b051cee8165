#pragma once
/// An exported controller cross-compiled for a Cortex-M4F: a minimal bare-metal image for
/// QEMU's mps2-an386 board (vector table, start-up, the controller, a loop that exchanges each
/// period's samples and duty with the host over semihosting; firmware/), built with Debian's
/// gcc-arm-none-eabi and newlib, its sizes read from the linked ELF.

#include <cstdint>
#include <string>
#include <vector>

namespace buckrl::codegen {

/// The part the image stands for. The emulated board has 4 MiB of each memory; the budget is
/// a 168 MHz STM32F405/407-class part's (1 MiB flash, 128 KiB SRAM). The cycles-per-instruction
/// range turns measured instructions into an estimate of cycles: 1.0 when every instruction
/// issues in one cycle from zero-wait memory; 2.0 allows two-cycle loads and stores, taken
/// branches refilling the pipeline (2-4 cycles), VDIV (14 cycles) and flash wait states the
/// ART accelerator does not hide (Cortex-M4 TRM, chapter 3 and 7 timings).
struct CrossTarget {
  std::string name = "cortex-m4f";
  std::string board = "mps2-an386";
  std::uint64_t flash_bytes = 1024u * 1024u;
  std::uint64_t ram_bytes = 128u * 1024u;
  double clock_hz = 168e6;
  double cpi_low = 1.0, cpi_high = 2.0;
};

/// The compiler flags of every object in the image (C99, every warning an error).
inline constexpr const char* kCortexM4fFlags =
    "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -std=c99 -Wall -Wextra -Werror "
    "-ffunction-sections -fdata-sections";

/// Bytes of an ELF's allocated sections by kind (from the section flags): code (.text and the
/// vector table), read-only data, initialized data (in flash and copied to RAM), zeroed data,
/// and the image's reserved stack (.stack).
struct SectionSizes {
  std::uint64_t text = 0, rodata = 0, data = 0, bss = 0, stack = 0;
  std::uint64_t flash() const { return text + rodata + data; }
  std::uint64_t ram() const { return data + bss + stack; }
};
/// Reads a 32-bit little-endian ELF's section headers (an image or an object). Throws
/// std::runtime_error naming the file when it is not one. O(sections).
SectionSizes elf_sizes(const std::string& path);

/// One source of firmware/ as embedded at build time.
struct FirmwareFile {
  std::string name, text;
};
/// startup_m4.c, pil_main.c, pil_link.h and mps2_an386.ld.
const std::vector<FirmwareFile>& firmware_files();

/// A linked image and what it takes.
struct Image {
  std::string elf;          ///< Path of the linked image.
  std::string variant;      ///< "f32" or "q15".
  std::string opt;          ///< "O2" or "Os".
  SectionSizes image;       ///< The whole image.
  SectionSizes controller;  ///< The exported controller's object alone.
};

/// Runs `cmd` with sh, its stdout and stderr into `output`; returns pclose's status (0 on
/// success). Blocks until the command ends.
int run_captured(const std::string& cmd, std::string& output);

/// The program `name` on PATH, or empty.
std::string find_program(const std::string& name);

/// Builds `variant` of the export in `export_dir` at `opt` ("O2" or "Os") into `out_dir`
/// (firmware sources written beside the ELF, so the folder rebuilds without buckrl):
/// out_dir/pil_<variant>_<opt>.elf. Throws std::runtime_error naming the package when
/// arm-none-eabi-gcc or newlib is missing, with the compiler's output when it fails, and
/// naming the sizes when the image does not fit `target`'s flash or RAM. Blocks for the
/// compile (about 0.5 s).
Image build_image(const std::string& export_dir, const std::string& variant, const std::string& opt,
                  const std::string& out_dir, const CrossTarget& target = {});

}  // namespace buckrl::codegen
