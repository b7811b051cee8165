// buckrl export --policy CKPT --out DIR: the policy as C99 (codegen::export_controller), each
// variant compiled back and checked in closed loop against the C++ policy
// (codegen::verify_export), and DIR/EXPORT.md with the resources and the checks.

#include <fmt/format.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "codegen/c_controller.hpp"
#include "codegen/c_export.hpp"
#include "codegen/firmware.hpp"
#include "codegen/verify.hpp"
#include "config/run_config.hpp"
#include "config/toml_reader.hpp"
#include "tools/commands.hpp"
#include "train/policy_io.hpp"
#include "train/trainer.hpp"

namespace buckrl::tools {

namespace fs = std::filesystem;

namespace {

constexpr double kM4ClockHz = 168e6;  // an STM32F4-class Cortex-M4F

struct ExportArgs {
  std::string policy;
  std::string out;
  bool verify = true;                     // compile and run both variants on the paper scenarios
  std::string target;                     // "cortex-m4f": also images for it, checked in QEMU
  double flash_kib = 0.0, ram_kib = 0.0;  // the target's budget when set
};

constexpr std::array<const char*, 4> kImages{"f32 O2", "q15 O2", "f32 Os", "q15 Os"};

// The PIL variant (codegen::make_exported) of an image "f32 O2".
std::string pil_variant(const std::string& image) {
  const std::string v = image.substr(0, 3), o = image.substr(4);
  return o == "O2" ? "pil-" + v : "pil-" + v + "-" + o;
}

codegen::CrossTarget cross_target(const ExportArgs& a) {
  codegen::CrossTarget t;
  if (a.flash_kib > 0) t.flash_bytes = static_cast<std::uint64_t>(a.flash_kib * 1024.0);
  if (a.ram_kib > 0) t.ram_bytes = static_cast<std::uint64_t>(a.ram_kib * 1024.0);
  return t;
}

// Builds the four images into DIR/cortex-m4f (refused when one does not fit the target).
std::vector<codegen::Image> build_images(const ExportArgs& a) {
  std::vector<codegen::Image> images;
  const std::string out = (fs::path(a.out) / a.target).string();
  for (const std::string image : kImages) {
    images.push_back(
        codegen::build_image(a.out, image.substr(0, 3), image.substr(4), out, cross_target(a)));
    fmt::print("wrote {}\n", images.back().elf);
  }
  return images;
}

// The measured section of EXPORT.md: sizes from the ELFs, instructions and stack from QEMU.
std::string target_section(const ExportArgs& a, const std::vector<codegen::Image>& images,
                           const std::vector<codegen::VariantCheck>& checks, double period_s) {
  const codegen::CrossTarget t = cross_target(a);
  const double budget = period_s * t.clock_hz;
  std::string md = fmt::format(
      "## On a Cortex-M4F (measured)\n\nEach variant cross-compiled (`{}`) into a bare-metal "
      "image for QEMU's {} and run processor-in-the-loop: the simulator on the host, every duty "
      "computed by the emulated MCU (`buckrl eval -c pil:DIR`). Sizes from the linked ELF (the "
      "controller's own object in brackets; the image adds start-up, the exchange loop and a "
      "2000-byte calibration block); instructions per step counted by QEMU (`-icount shift=10`, "
      "the SysTick read before and after buckrl_step, calibrated on 1000 NOPs); stack by "
      "painting. Cycles and time are estimates: instructions x {:.1f}-{:.1f} cycles per "
      "instruction, at {:.0f} MHz; the period holds {:.0f} cycles.\n\n"
      "| image | flash B | RAM B (+ {} B stack reserved) | step stack B | scenario | "
      "instructions per step min / median / max | cycles of the longest step (estimate) | its "
      "share of the period |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- |\n",
      codegen::kCortexM4fFlags, t.board, t.cpi_low, t.cpi_high, t.clock_hz / 1e6, budget,
      images.empty() ? 0 : images.front().image.stack);
  for (std::size_t i = 0; i < images.size(); ++i) {
    const auto& im = images[i];
    if (checks.empty())  // --no-verify: the sizes only
      md += fmt::format("| {} | {} ({}) | {} ({}) | not run | | | | |\n", kImages[i],
                        im.image.flash(), im.controller.flash(), im.image.data + im.image.bss,
                        im.controller.data + im.controller.bss);
    for (const auto& c : checks) {
      if (c.variant != pil_variant(kImages[i])) continue;
      const auto& n = c.instructions;
      md += fmt::format(
          "| {} | {} ({}) | {} ({}) | {} | {} | {} / {} / {} | {:.0f}-{:.0f} | {:.0f}-{:.0f} % "
          "|\n",
          kImages[i], im.image.flash(), im.controller.flash(), im.image.data + im.image.bss,
          im.controller.data + im.controller.bss, c.stack.step_bytes, c.scenario, n.min, n.median,
          n.max, n.max * t.cpi_low, n.max * t.cpi_high, 100.0 * n.max * t.cpi_low / budget,
          100.0 * n.max * t.cpi_high / budget);
    }
  }
  return md + "\n";
}

// The .text bytes of `source` compiled for this host with -Os, or -1 without a compiler: an
// indication of code size (Thumb-2 code is usually smaller than x86-64's).
long host_text_bytes(const std::string& source) {
  const fs::path obj = fs::temp_directory_path() / fmt::format("buckrl-size-{}.o", ::getpid());
  const std::string cmd = fmt::format("cc {} -Os -c -o '{}' '{}' 2>/dev/null && size -A '{}'",
                                      codegen::kCFlags, obj.string(), source, obj.string());
  std::string out;
  const int status = codegen::run_captured(cmd, out);
  long text = -1;
  std::istringstream lines(out);
  for (std::string line; status == 0 && std::getline(lines, line);) {
    std::istringstream row(line);
    std::string name;
    long bytes = 0;
    if (row >> name >> bytes && name == ".text") text = bytes;
  }
  std::error_code ec;
  fs::remove(obj, ec);
  return text;
}

std::string figures_row(const codegen::Figures& f, long text) {
  const double us = f.cycles_m4 / kM4ClockHz * 1e6;
  return fmt::format(
      "| {} | {} B | {} | {} B + {} B stack | {} | {} | {} | {:.0f} (~{:.1f} us at "
      "168 MHz) |\n",
      f.variant, f.const_bytes, text >= 0 ? fmt::format("{} B", text) : "n/a", f.state_bytes,
      f.stack_bytes, f.macs, f.divisions, f.other_ops, f.cycles_m4, us);
}

double period_s(const std::string& ckpt) { return train::checkpoint_config(ckpt).plant.period_s(); }

// 3 when a float32 build (for this host or the emulated MCU) misses the 99.9 % agreement on the
// steps whose action decides the duty or a metric, or a step on the MCU needs more cycles than
// the period at the high CPI; else 0.
int export_exit_code(const std::vector<codegen::VariantCheck>& checks,
                     const codegen::CrossTarget& t, double period_s) {
  int rc = 0;
  for (const auto& c : checks) {
    const bool f32 = c.variant == "f32" || c.variant.starts_with("pil-f32");
    if (f32 && (c.decided_agreement() < 0.999 || !c.metrics_equal())) rc = 3;
    if (c.instructions.max * t.cpi_high > period_s * t.clock_hz) {
      fmt::print(
          "{} on {}: {} instructions in a step, more than a {:.0f}-cycle period at {} "
          "cycles per instruction\n",
          c.variant, c.scenario, c.instructions.max, period_s * t.clock_hz, t.cpi_high);
      rc = 3;
    }
  }
  return rc;
}

// Exit 0, or 3 when the float32 build misses the 99.9 % agreement or a metric.
int run_export(const ExportArgs& a) {
  if (a.policy.empty()) throw config::ConfigError("export: --policy CHECKPOINT is required");
  if (a.out.empty()) throw config::ConfigError("export: --out DIR is required");
  const codegen::ExportResult r =
      codegen::export_controller(a.policy, a.out, codegen::default_calibration());
  for (const auto& f : r.files) fmt::print("wrote {}\n", f);
  for (const auto& n : r.notes) fmt::print("note: {}\n", n);

  std::vector<codegen::Image> images;
  std::vector<std::string> variants{"f32", "q15"};
  if (!a.target.empty()) {
    images = build_images(a);
    for (const char* im : kImages) variants.push_back(pil_variant(im));
  }
  std::vector<codegen::VariantCheck> checks;
  if (a.verify)
    checks = codegen::verify_export(a.policy, a.out, train::paper_scenarios(), variants);
  const std::string verdict = codegen::format_checks(checks);
  fmt::print("{}", verdict);
  const int rc = export_exit_code(checks, cross_target(a), period_s(a.policy));

  const fs::path dir(a.out);
  std::ostringstream md;
  md << fmt::format(
      "# Exported controller\n\nFrom `{}` ({} updates), written by `buckrl export`. One switching "
      "period per call:\n\n```c\n#include \"buckrl_controller.h\"\nstatic buckrl_state s;\n"
      "buckrl_init(&s);                          /* once */\n"
      "duty = buckrl_step(&s, vo_v, il_a, vin_v); /* every PWM period, from its samples */\n"
      "```\n\nCompile exactly one of `buckrl_controller_f32.c` (float32 throughout) and "
      "`buckrl_controller_q15.c` (the critic in Q15, the observation and the law in float32) with "
      "the header; both are C99 with no allocation, no stdio and no library call (`-std=c99 -Wall "
      "-Wextra -Werror -pedantic` clean).\n\n",
      a.policy, r.updates);
  md << "## Resources per agent step\n\n"
        "| variant | flash: tables | code (x86-64 -Os, an indication) | RAM | critic MACs | "
        "divisions | other ops | Cortex-M4F cycles (a model) |\n| --- | --- | --- | --- | --- | "
        "--- | --- | --- |\n";
  md << figures_row(r.f32, host_text_bytes((dir / "buckrl_controller_f32.c").string()));
  md << figures_row(r.q15, host_text_bytes((dir / "buckrl_controller_q15.c").string()));
  md << "\nThe cycle figures are a model, not a measurement: 4 cycles per float32 MAC (two loads "
        "and a VMLA), 3 per Q15 MAC (two LDRSH and an SMLABB), 14 per VDIV.F32, 2 per other "
        "operation, 80 of call and loop overhead. `buckrl export --target cortex-m4f` counts the "
        "instructions on an emulated Cortex-M4F instead (the model has been below the count).\n\n";
  md << "## Q15 formats\n\nPower-of-two scales (value = integer / 2^exp), chosen from "
     << r.ranges.samples
     << " observations the C++ policy met in closed loop on the paper and validation scenarios: "
        "the largest exponent whose int16 range holds 1.25 x the recorded maximum; a layer's "
        "weight exponent is the largest for which no int32 accumulator can overflow for any "
        "int16 input. The paper critic's inputs are int32 (within 2^30 at 1.25 x the recorded "
        "maximum) into a first layer summed in 64 bits, its int16 weights with one exponent per "
        "input column, and its output layer has int32 weights on int32 z, summed in 64 "
        "bits.\n\n```\n"
     << r.formats << "```\n\n";
  if (!images.empty()) md << target_section(a, images, checks, period_s(a.policy));
  if (a.verify)
    md << "## Checked in closed loop (the C build drives the simulated converter; the C++ policy "
          "sees the same samples)\n\n```\n"
       << verdict << "```\n";
  for (const auto& n : r.notes) md << "\nNote: " << n << "\n";
  std::ofstream(dir / "EXPORT.md") << md.str();
  fmt::print("wrote {}\n", (dir / "EXPORT.md").string());
  return rc;
}

}  // namespace

Handler add_export(CLI::App& xp) {
  auto a = std::make_shared<ExportArgs>();
  xp.add_option("--policy", a->policy, "checkpoint to export")->required();
  xp.add_option("-o,--out", a->out, "output folder")->required();
  xp.add_flag("!--no-verify", a->verify,
              "skip compiling both variants and checking them on the paper scenarios");
  xp.add_option("--target", a->target,
                "also build bare-metal images for this MCU and check them processor-in-the-loop "
                "in QEMU (needs gcc-arm-none-eabi, qemu-system-arm)")
      ->check(CLI::IsMember({"cortex-m4f"}));
  xp.add_option("--flash-kib", a->flash_kib, "the target's flash budget in KiB (default 1024)")
      ->check(CLI::Range(1.0, 1e6));
  xp.add_option("--ram-kib", a->ram_kib, "the target's RAM budget in KiB (default 128)")
      ->check(CLI::Range(1.0, 1e6));
  return [a] { return run_export(*a); };
}

}  // namespace buckrl::tools
