#pragma once
/// The classical baselines by name, and the controller files `buckrl tune` writes.
///
///   pi         the scenario's double-loop PI ([pi]; Table II unless the scenario says otherwise)
///   pi-tuned   deploy/controllers/pi-tuned.toml: `buckrl tune` on the default plant space
///   pi:FILE    a controller file (below)
///   smc        sliding-mode control with a saturated surface (control/smc.hpp)
///   toc        deploy/controllers/toc.toml: near-time-optimal boundary control (control/toc.hpp)
///              handing over to pi-tuned; toc-mcu the same for the MCU setup's delay;
///              toc-margin landing 0.07 V low; toc-identify toc-margin on L and C identified
///              online (TocConfig::identify)
///
/// Every learned policy is scored against "pi" (the paper's baseline) and against
/// kStrongestBaseline, the strongest classical controller the project has (README "Results").

#include <memory>
#include <string>
#include <vector>

#include "control/controller.hpp"
#include "control/pi.hpp"
#include "control/toc.hpp"
#include "eval/report.hpp"
#include "eval/scenario.hpp"

namespace buckrl::eval {

/// A controller file:
///   kind = "pi"                  # or "toc"
///   name = "pi-tuned"            # label in tables (default: the file's stem)
///   description = "..."
///   [pi]                         # kind pi: kvp, kvi, kcp, kci, current_max_a, current_min_a
///   handover = "pi-tuned"        # kind toc: the shipped PI it hands over to
///   [toc]                        # kind toc: its model and hand-over (config::toc_keys())
/// What a file does not set comes from the scenario: Vref, the period, the current rating.
struct ControllerFile {
  std::string file;
  std::string kind = "pi";
  std::string name;
  std::string description;
  control::PiConfig pi;    ///< kind pi: the law; kind toc: the hand-over PI's.
  control::TocConfig toc;  ///< kind toc.
};

/// Reads `path` strictly; `s` supplies Vref, the sample period and the current rating that the
/// file does not set. Throws config::ConfigError naming the file, key and reason.
ControllerFile load_controller_file(const std::string& path, const Scenario& s);
/// Writes `f` in the format above, with `comment` lines (each prefixed "# ") at the top.
/// Throws std::runtime_error on I/O failure.
void write_controller_file(const std::string& path, const ControllerFile& f,
                           const std::vector<std::string>& comment);
/// The shipped controller files' names (config::controller_dir()/NAME.toml), sorted: pi-tuned, ...
std::vector<std::string> named_controllers();
/// True when `spec` names a classical baseline: pi (Table II), smc, pi:FILE, or a shipped
/// controller by name (named_controllers()).
bool is_baseline(const std::string& spec);
/// The baseline `spec` for scenario `s`. Throws config::ConfigError for an unknown name or a
/// bad controller file.
std::unique_ptr<control::Controller> make_baseline(const std::string& spec, const Scenario& s);
/// make_baseline + evaluate.
Evaluated evaluate_baseline(const std::string& spec, const Scenario& s,
                            const sim::SimulatorOptions& options);

}  // namespace buckrl::eval
