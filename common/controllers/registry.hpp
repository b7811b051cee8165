#pragma once
/// The one way to turn a controller spec (`-c NAME`) into a controller, shared by
/// `buckrl eval`, `buckrl robustness`, the paper report and the learner's final report:
///
///   pi, pi-tuned, pi-tuned-wide, pi:FILE, smc   the classical baselines (eval/baselines.hpp)
///   dqn:CHECKPOINT                              a trained policy, greedy
///   hold:A:CHECKPOINT                           the checkpoint's MDP with action A held (its law)
///   c:DIR, c:DIR:q15                            a `buckrl export` folder, compiled C (dlopen)
///   pil:DIR, pil:DIR:q15                        the same, on a Cortex-M4F emulated by QEMU
///   duty:D                                      open loop, D in [0, 1]
///
/// To add a kind: a row in kinds() and a branch in make_controller (registry.cpp).

#include <memory>
#include <string>
#include <vector>

#include "control/controller.hpp"
#include "eval/scenario.hpp"

namespace buckrl::controllers {

/// One kind of spec: its form and what it is, for help texts and error messages.
struct Kind {
  std::string form;
  std::string what;
};

/// Every kind of spec make_controller accepts, in the order above.
const std::vector<Kind>& kinds();

/// The controller `spec` names, for scenario `s` (which supplies Vref, the sample period and
/// the current rating a baseline uses). `label`, when set, names a policy in tables
/// ("dqn" by default). Throws config::ConfigError for an unknown or malformed spec (naming it
/// and the forms accepted) and what the policy loader and CController throw for a bad
/// checkpoint or export folder. Blocks to read files (and, for c:, to dlopen); no other state.
std::unique_ptr<control::Controller> make_controller(const std::string& spec,
                                                     const eval::Scenario& s,
                                                     const std::string& label = "");

}  // namespace buckrl::controllers
