#include "controllers/registry.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <charconv>
#include <cstdlib>
#include <stdexcept>

#include "codegen/c_controller.hpp"
#include "codegen/pil_controller.hpp"
#include "config/toml_reader.hpp"
#include "eval/baselines.hpp"
#include "train/policy_io.hpp"

namespace buckrl::controllers {

namespace {

std::string forms() {
  std::string f;
  for (const Kind& k : kinds()) f += (f.empty() ? "" : ", ") + k.form;
  return f;
}

// hold:A:CHECKPOINT, the checkpoint's MDP with action A held: its carrier law alone.
std::unique_ptr<control::Controller> make_hold(const std::string& spec) {
  const std::string rest = spec.substr(5);
  const auto colon = rest.find(':');
  int a = -1;
  const auto [end, ec] =
      std::from_chars(rest.data(), rest.data() + std::min(colon, rest.size()), a);
  if (colon == std::string::npos || ec != std::errc() || end != rest.data() + colon || a < 0)
    throw config::ConfigError(
        fmt::format("--controller {}: expected hold:ACTION:CHECKPOINT, ACTION an index", spec));
  try {
    return train::held_policy(rest.substr(colon + 1), a);
  } catch (const std::out_of_range& e) {
    throw config::ConfigError(fmt::format("--controller {}: {}", spec, e.what()));
  }
}

std::unique_ptr<control::Controller> make_duty(const std::string& spec) {
  const std::string v = spec.substr(5);
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || end != v.c_str() + v.size() || !(d >= 0.0 && d <= 1.0))
    throw config::ConfigError(
        fmt::format("--controller {}: duty must be a number in [0, 1]", spec));
  return std::make_unique<control::ConstantDuty>(d);
}

}  // namespace

const std::vector<Kind>& kinds() {
  static const std::vector<Kind> k{
      {"pi", "the scenario's double-loop PI (Table II unless the scenario sets [pi])"},
      {"NAME", "a shipped controller file, deploy/controllers/NAME.toml (pi-tuned, ...)"},
      {"pi:FILE", "a controller file, as `buckrl tune` writes"},
      {"smc", "sliding-mode control under the same current limit"},
      {"duty:D", "open loop at duty D in [0, 1]"},
      {"dqn:CHECKPOINT", "a trained policy, greedy"},
      {"hold:A:CHECKPOINT", "the checkpoint's MDP with action A always taken: its law alone"},
      {"c:DIR[:q15]", "a `buckrl export` folder compiled as C (float32, or the Q15 critic)"},
      {"pil:DIR[:q15]",
       "the same C cross-compiled for a Cortex-M4F and run in QEMU, one "
       "exchange per period"},
  };
  return k;
}

std::unique_ptr<control::Controller> make_controller(const std::string& spec,
                                                     const eval::Scenario& s,
                                                     const std::string& label) {
  if (eval::is_baseline(spec)) return eval::make_baseline(spec, s);
  if (spec.starts_with("dqn:"))
    return train::load_policy(spec.substr(4), label.empty() ? "dqn" : label);
  if (auto c = codegen::make_c_controller(spec)) return c;
  if (auto c = codegen::make_pil_controller(spec)) return c;
  if (spec.starts_with("hold:")) return make_hold(spec);
  if (spec.starts_with("duty:")) return make_duty(spec);
  throw config::ConfigError(
      fmt::format("--controller {}: unknown controller (expected {}; NAME one of {})", spec,
                  forms(), fmt::join(eval::named_controllers(), ", ")));
}

}  // namespace buckrl::controllers
