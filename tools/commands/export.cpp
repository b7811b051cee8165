// buckrl export --policy CKPT --out DIR: the policy as C99 (codegen::export_controller), each
// variant compiled back and checked in closed loop against the C++ policy
// (codegen::verify_export), and DIR/EXPORT.md with the resources and the checks.

#include <fmt/format.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "codegen/c_controller.hpp"
#include "codegen/c_export.hpp"
#include "codegen/verify.hpp"
#include "config/run_config.hpp"
#include "config/toml_reader.hpp"
#include "tools/commands.hpp"
#include "train/trainer.hpp"

namespace buckrl::tools {

namespace fs = std::filesystem;

namespace {

constexpr double kM4ClockHz = 168e6;  // an STM32F4-class Cortex-M4F

struct ExportArgs {
  std::string policy;
  std::string out;
  bool verify = true;  // compile and run both variants on the paper scenarios
};

// The .text bytes of `source` compiled for this host with -Os, or -1 without a compiler: an
// indication of code size (Thumb-2 code is usually smaller than x86-64's).
long host_text_bytes(const std::string& source) {
  const fs::path obj = fs::temp_directory_path() / fmt::format("buckrl-size-{}.o", ::getpid());
  const std::string cmd = fmt::format("cc {} -Os -c -o '{}' '{}' 2>/dev/null && size -A '{}'",
                                      codegen::kCFlags, obj.string(), source, obj.string());
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return -1;
  long text = -1;
  std::array<char, 256> line{};
  while (std::fgets(line.data(), line.size(), p)) {
    char name[64];
    long bytes = 0;
    if (std::sscanf(line.data(), "%63s %ld", name, &bytes) == 2 && std::string(name) == ".text")
      text = bytes;
  }
  ::pclose(p);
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

// Exit 0, or 3 when the float32 build misses the 99.9 % agreement or a metric.
int run_export(const ExportArgs& a) {
  if (a.policy.empty()) throw config::ConfigError("export: --policy CHECKPOINT is required");
  if (a.out.empty()) throw config::ConfigError("export: --out DIR is required");
  const codegen::ExportResult r =
      codegen::export_controller(a.policy, a.out, codegen::default_calibration());
  for (const auto& f : r.files) fmt::print("wrote {}\n", f);
  for (const auto& n : r.notes) fmt::print("note: {}\n", n);

  std::vector<codegen::VariantCheck> checks;
  if (a.verify) checks = codegen::verify_export(a.policy, a.out, train::paper_scenarios());
  const std::string verdict = codegen::format_checks(checks);
  fmt::print("{}", verdict);
  int rc = 0;
  for (const auto& c : checks)
    if (c.variant == "f32" && (c.agreement() < 0.999 || !c.metrics_equal())) rc = 3;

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
        "divisions | other ops | Cortex-M4F cycles (estimate) |\n| --- | --- | --- | --- | --- | "
        "--- | --- | --- |\n";
  md << figures_row(r.f32, host_text_bytes((dir / "buckrl_controller_f32.c").string()));
  md << figures_row(r.q15, host_text_bytes((dir / "buckrl_controller_q15.c").string()));
  md << "\nThe cycle figures are a model, not a measurement: 4 cycles per float32 MAC (two loads "
        "and a VMLA), 3 per Q15 MAC (two LDRSH and an SMLABB), 14 per VDIV.F32, 2 per other "
        "operation, 80 of call and loop overhead.\n\n";
  md << "## Q15 formats\n\nPower-of-two scales (value = integer / 2^exp), chosen from "
     << r.ranges.samples
     << " observations the C++ policy met in closed loop on the paper and validation scenarios: "
        "the largest exponent whose int16 range holds 1.25 x the recorded maximum; a layer's "
        "weight exponent is the largest for which no int32 accumulator can overflow for any "
        "int16 input.\n\n```\n"
     << r.formats << "```\n\n";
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
  return [a] { return run_export(*a); };
}

}  // namespace buckrl::tools
