#pragma once
/// The two plant models a converter can be simulated with apart from the simulator so the batched
/// kernel needs only this.

#include <array>
#include <string_view>

#include "util/enum_names.hpp"

namespace buckrl::sim {

enum class Fidelity {
  kSwitched,  ///< The switch is on for d T from each period start (trailing-edge carrier PWM).
  kAveraged,  ///< mu = d over the period (state-space averaged model).
};
inline constexpr std::array<util::EnumName<Fidelity>, 2> kFidelityNames{
    {{Fidelity::kSwitched, "switched"}, {Fidelity::kAveraged, "averaged"}}};
/// "switched" or "averaged"; false (and `out` unchanged) otherwise.
inline bool parse_fidelity(std::string_view text, Fidelity& out) {
  return util::parse_name(kFidelityNames, text, out);
}
inline std::string_view to_string(Fidelity f) { return util::name_of(kFidelityNames, f); }

/// The batched training kernel's integrator (sim::BatchedBuck).
enum class BatchedIntegrator {
  kRk4,      ///< Classical RK4, `substeps` per interval (2 by default).
  kTaylor5,  ///< A fifth-order Taylor series; 1 step per interval beats RK4's 2 in accuracy.
};
inline constexpr std::array<util::EnumName<BatchedIntegrator>, 2> kBatchedIntegratorNames{
    {{BatchedIntegrator::kRk4, "rk4"}, {BatchedIntegrator::kTaylor5, "taylor5"}}};
inline std::string_view to_string(BatchedIntegrator k) {
  return util::name_of(kBatchedIntegratorNames, k);
}
/// Steps per on / off interval an integrator needs by default: rk4 2, taylor5 1 (more accurate
/// than rk4's 2, BatchedFidelity.IsMoreAccurateThanTwoRk4StepsPerInterval).
constexpr int default_substeps(BatchedIntegrator k) {
  return k == BatchedIntegrator::kTaylor5 ? 1 : 2;
}

}  // namespace buckrl::sim
