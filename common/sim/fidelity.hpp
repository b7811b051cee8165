#pragma once
/// The two plant models a converter can be simulated with (simulator.cpp implements the
/// parsing), apart from the simulator so the batched kernel needs only this.

#include <string_view>

namespace buckrl::sim {

enum class Fidelity {
  kSwitched,  ///< The switch is on for d T from each period start (trailing-edge carrier PWM).
  kAveraged,  ///< mu = d over the period (state-space averaged model).
};
/// "switched" or "averaged"; false (and `out` unchanged) otherwise.
bool parse_fidelity(std::string_view text, Fidelity& out);
std::string_view to_string(Fidelity f);

}  // namespace buckrl::sim
