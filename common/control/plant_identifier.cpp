#include "control/plant_identifier.hpp"

#include <cmath>

namespace buckrl::control {

void PlantIdentifier::observe(const Measurement& before, const Measurement& after, double duty,
                              double loss_v, double model_inductance_h) {
  // A period that touches iL = 0 may have been cut short by a diode (or clamped): its
  // volt-second balance does not hold.
  if (before.il_a < c_.min_current_a || after.il_a < c_.min_current_a) return;
  const double t = c_.period_s, vo = 0.5 * (before.vo_v + after.vo_v);
  const double drive_v_s = (duty * before.vin_v - vo - loss_v) * t;
  l_xx_ += drive_v_s * drive_v_s;
  l_xy_ += drive_v_s * (after.il_a - before.il_a);
  if (after.vo_v >= c_.linear_load_below_v) return;
  const double l_h = inductance_h().value_or(model_inductance_h);
  // The triangle's mean iL: charge_balance_load_a with C = 0 leaves it alone.
  const double a = charge_balance_load_a(before, after.vo_v, duty, l_h, 0.0, t, loss_v);
  const double b = -vo, y = (after.vo_v - before.vo_v) / t;
  c_aa_ += a * a;
  c_ab_ += a * b;
  c_bb_ += b * b;
  c_ay_ += a * y;
  c_by_ += b * y;
  ++c_count_;
}

std::optional<double> PlantIdentifier::inductance_h() const {
  if (!(std::sqrt(l_xx_) >= c_.min_drive_v_s) || !(l_xy_ > 0.0)) return std::nullopt;
  return l_xx_ / l_xy_;
}

std::optional<double> PlantIdentifier::capacitance_f() const {
  if (c_count_ < c_.min_c_samples) return std::nullopt;
  // Cramer's rule; a determinant this small against its terms leaves (1/C, g/C) unresolved.
  const double det = c_aa_ * c_bb_ - c_ab_ * c_ab_;
  if (!(det > 1e-9 * c_aa_ * c_bb_)) return std::nullopt;
  const double inv_c = (c_ay_ * c_bb_ - c_by_ * c_ab_) / det;
  if (!(inv_c > 0.0) || !std::isfinite(inv_c)) return std::nullopt;
  return 1.0 / inv_c;
}

}  // namespace buckrl::control
