#pragma once
/// Scalar integrators of one converter over a segment with constant inputs.
///
/// Every discontinuity (switch edge, duty change, load or input step) lies on a segment
/// boundary: callers split time there, and each integrator restarts (CVodeReInit, ERKStepReset)
/// at every call, so no method integrates across a jump. The diode topology's discontinuous
/// conduction is a state event found inside a segment (root finding or interpolation).

#include <array>
#include <memory>
#include <string>
#include <string_view>

#include "sim/plant.hpp"
#include "util/enum_names.hpp"
#include "util/status.hpp"

namespace buckrl::sim {

enum class IntegratorKind {
  kCvode,  ///< SUNDIALS CVODE (Adams, fixed-point), the accuracy reference.
  kErk,    ///< SUNDIALS ARKODE ERKStep, adaptive explicit Runge-Kutta.
  kRk4,    ///< Fixed-step classical RK4 with a fixed number of substeps per segment.
};

inline constexpr std::array<util::EnumName<IntegratorKind>, 3> kIntegratorNames{
    {{IntegratorKind::kCvode, "cvode"},
     {IntegratorKind::kErk, "erk"},
     {IntegratorKind::kRk4, "rk4"}}};
/// Parses "cvode", "erk", "rk4"; returns false on anything else.
inline bool parse_integrator_kind(std::string_view text, IntegratorKind& out) {
  return util::parse_name(kIntegratorNames, text, out);
}
inline std::string_view to_string(IntegratorKind kind) {
  return util::name_of(kIntegratorNames, kind);
}

struct IntegratorOptions {
  double rtol = 1e-10;      ///< Relative tolerance (CVODE, ERK).
  double atol_il_a = 1e-9;  ///< Absolute tolerance on iL (A).
  double atol_vc_v = 1e-8;  ///< Absolute tolerance on vc (V).
  int rk4_substeps = 2;     ///< RK4 steps per segment.
};

/// Contract: `advance` integrates `x` from local time 0 to `duration_s` with `u` constant.
/// Not thread-safe per instance (each holds its own SUNContext); instances are independent.
/// No heap allocation per call after construction.
class Integrator {
 public:
  virtual ~Integrator() = default;
  /// Returns an error status carrying the solver's message when the integration fails.
  virtual Status advance(const PlantParams& p, const SegmentInput& u, double duration_s,
                         PlantState& x) = 0;
  virtual IntegratorKind kind() const = 0;
};

std::unique_ptr<Integrator> make_integrator(IntegratorKind kind, const IntegratorOptions& options);

namespace detail {
/// Diode topology: the event function whose zero crossing switches conduction mode. While
/// conducting it is iL (falls to 0); in DCM it is the inductor voltage (rises above 0).
double conduction_event(const PlantParams& p, const SegmentInput& u, const PlantState& x);
/// Puts `x` into the mode its values imply at a segment start or right after an event.
void settle_conduction_mode(const PlantParams& p, const SegmentInput& u, PlantState& x);
}  // namespace detail

}  // namespace buckrl::sim
