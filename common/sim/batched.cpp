#include "sim/batched.hpp"

namespace buckrl::sim {

BatchedBuck::BatchedBuck(int num_envs, Fidelity fidelity, int substeps, Loops loops)
    : fidelity_(fidelity), substeps_(substeps), loops_(loops) {
  const Eigen::Index n = num_envs;
  for (Array* a :
       {&il_, &vc_,     &vin_v_, &p_cpl_w_, &inv_l_, &inv_c_, &inv_r_, &r_l_,   &ron_, &esr_, &td_,
        &vf_, &vmin_v_, &d_,     &drive_,   &zero_,  &r_,     &off_,   &share_, &h_,   &tv_})
    a->setZero(n);
  for (Array* a : {&inv_tau_vo_, &inv_tau_il_, &inv_tau_vin_, &fvo_, &fil_, &fvin_, &fx_vo_,
                   &fx_il_, &fz_, &fe_, &fx1_})
    a->setZero(n);
  diode_.setConstant(n, false);
  const PlantParams nominal;
  for (int i = 0; i < num_envs; ++i) set_plant(i, nominal);
  period_s_ = nominal.period_s();
}

void BatchedBuck::set_plant(int env, const PlantParams& p) {
  inv_l_[env] = 1.0 / p.inductance_h;
  inv_c_[env] = 1.0 / p.capacitance_f;
  inv_r_[env] = 1.0 / p.load_resistance_ohm;
  r_l_[env] = p.inductor_resistance_ohm;
  ron_[env] = p.switch_resistance_ohm;
  esr_[env] = p.capacitor_esr_ohm;
  td_[env] = p.dead_time_s;
  vf_[env] = p.body_diode_drop_v;
  vmin_v_[env] = p.cpl_vmin_v;
  vin_v_[env] = p.vin_v;
  diode_[env] = p.topology == Topology::kDiode;
  any_diode_ = diode_.any();
  any_dead_time_ = (td_ > 0.0).any();
}

void BatchedBuck::set_state(int env, double il_a, double vc_v) {
  il_[env] = il_a;
  vc_[env] = vc_v;
  fil_[env] = il_a;
  fvo_[env] =
      vc_v + esr_[env] * capacitor_current(il_a, vc_v, p_cpl_w_[env], inv_r_[env], vmin_v_[env]);
  fvin_[env] = vin_v_[env];
}

void BatchedBuck::set_sensor_filter(int env, double tau_vo_s, double tau_il_s, double tau_vin_s) {
  auto inverse = [](double tau) { return tau > 0.0 ? 1.0 / tau : 0.0; };
  inv_tau_vo_[env] = inverse(tau_vo_s);
  inv_tau_il_[env] = inverse(tau_il_s);
  inv_tau_vin_[env] = inverse(tau_vin_s);
  any_filter_ =
      (inv_tau_vo_ > 0.0).any() || (inv_tau_il_ > 0.0).any() || (inv_tau_vin_ > 0.0).any();
  set_state(env, il_[env], vc_[env]);
}

void BatchedBuck::output_voltage(Array& out) const {
  out = vc_ + esr_ * capacitor_current(il_, vc_, p_cpl_w_, inv_r_, vmin_v_);
}

namespace {

/// first_order_hold (platform.hpp) over lanes: y from y0 after z = h / tau time constants
/// while the input moved linearly from x0 to x1; lanes with inv_tau 0 read x1 (no filter).
void hold(Eigen::ArrayXd& y, const Eigen::ArrayXd& x0, const Eigen::ArrayXd& x1,
          const Eigen::ArrayXd& h_s, const Eigen::ArrayXd& inv_tau, Eigen::ArrayXd& z,
          Eigen::ArrayXd& e) {
  z = h_s * inv_tau;
  e = (-z).exp();
  y = (z > 1e-12).select(x1 + (y - x0) * e - (x1 - x0) * (1.0 - e) / z, y + (x1 - x0));
  y = (inv_tau > 0.0).select(y, x1);
}

}  // namespace

void BatchedBuck::filter_step(const Array& h_s) {
  output_voltage(fx1_);
  hold(fvo_, fx_vo_, fx1_, h_s, inv_tau_vo_, fz_, fe_);
  fx_vo_ = fx1_;
  hold(fil_, fx_il_, il_, h_s, inv_tau_il_, fz_, fe_);
  fx_il_ = il_;
}

void BatchedBuck::filter_vin() {
  fe_ = (-period_s_ * inv_tau_vin_).exp();
  fvin_ = vin_v_ + (fvin_ - vin_v_) * fe_;
}

BatchedBuck::Lanes BatchedBuck::lanes() {
  return {il_.data(),    vc_.data(),     p_cpl_w_.data(), inv_l_.data(), inv_c_.data(),
          inv_r_.data(), vmin_v_.data(), esr_.data(),     il_.size()};
}

void BatchedBuck::rk4_substep(const Array& drive_v, const Array& r_ohm, const Array& h_s) {
  const Lanes x = lanes();
  const double *drive = drive_v.data(), *r = r_ohm.data(), *h = h_s.data();
  // A lane's RK4 step is the scalar integrator's, in registers. GCC vectorizes the loop only
  // without trapping math (CMakeLists.txt): it will not if-convert the CPL's branches else.
#pragma GCC ivdep
  for (Eigen::Index i = 0; i < x.n; ++i) {
    auto rhs = [&](double il, double vc, double& dil, double& dvc) {
      buck_rhs(il, vc, drive[i], x.p[i], x.inv_l[i], x.inv_c[i], x.inv_r[i], r[i], x.vmin[i],
               x.esr[i], dil, dvc);
    };
    const double i0 = x.il[i], v0 = x.vc[i], hs = h[i];
    double k1i, k1v, k2i, k2v, k3i, k3v, k4i, k4v;
    rhs(i0, v0, k1i, k1v);
    rhs(i0 + 0.5 * hs * k1i, v0 + 0.5 * hs * k1v, k2i, k2v);
    rhs(i0 + 0.5 * hs * k2i, v0 + 0.5 * hs * k2v, k3i, k3v);
    rhs(i0 + hs * k3i, v0 + hs * k3v, k4i, k4v);
    x.il[i] = i0 + hs / 6.0 * (k1i + 2.0 * k2i + 2.0 * k3i + k4i);
    x.vc[i] = v0 + hs / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
  }
}

void BatchedBuck::rk4_substep_eigen(const Array& drive_v, const Array& r_ohm, const Array& h_s) {
  auto rhs = [&](const Array& il, const Array& vc, Array& dil, Array& dvc) {
    buck_rhs(il, vc, drive_v, p_cpl_w_, inv_l_, inv_c_, inv_r_, r_ohm, vmin_v_, esr_, dil, dvc);
  };
  rhs(il_, vc_, k1i_, k1v_);
  ti_ = il_ + 0.5 * h_s * k1i_;
  tv_ = vc_ + 0.5 * h_s * k1v_;
  rhs(ti_, tv_, k2i_, k2v_);
  ti_ = il_ + 0.5 * h_s * k2i_;
  tv_ = vc_ + 0.5 * h_s * k2v_;
  rhs(ti_, tv_, k3i_, k3v_);
  ti_ = il_ + h_s * k3i_;
  tv_ = vc_ + h_s * k3v_;
  rhs(ti_, tv_, k4i_, k4v_);
  il_ += h_s / 6.0 * (k1i_ + 2.0 * k2i_ + 2.0 * k3i_ + k4i_);
  vc_ += h_s / 6.0 * (k1v_ + 2.0 * k2v_ + 2.0 * k3v_ + k4v_);
}

void BatchedBuck::integrate(const Array& drive_v, const Array& r_ohm, const Array& h_s) {
  for (int s = 0; s < substeps_; ++s) {
    if (loops_ == Loops::kFused)
      rk4_substep(drive_v, r_ohm, h_s);
    else
      rk4_substep_eigen(drive_v, r_ohm, h_s);
    if (any_diode_) il_ = diode_.select(il_.max(0.0), il_);
    if (any_filter_) filter_step(h_s);
  }
}

void BatchedBuck::dead_length(const Array& interval) {
  // min(td, interval T) where the period switches (0 < d < 1), else 0.
  share_ = ((d_ > 0.0) && (d_ < 1.0)).select(td_.min(interval * period_s_), 0.0);
}

void BatchedBuck::step_averaged() {
  const double inv_n = 1.0 / substeps_;
  h_.setConstant(period_s_ * inv_n);
  if (!any_dead_time_) {
    drive_ = d_ * vin_v_;
    r_ = r_l_ + ron_ * diode_.select(d_, 1.0);
    integrate(drive_, r_, h_);
    return;
  }
  // The period's average node voltage and switch conduction, as the scalar averaged_input.
  dead_length(d_);
  tv_ = share_;  // after the rising edge (s)
  dead_length(off_);
  share_ += tv_;  // after both edges (s)
  drive_ = vin_v_ * (d_ - tv_ / period_s_) +
           dead_time_node_voltage(il_, vin_v_, vf_) * (share_ / period_s_);
  r_ = r_l_ + ron_ * diode_.select(d_, 1.0 - share_ / period_s_);  // the diode: Ron while on
  integrate(drive_, r_, h_);
}

void BatchedBuck::dead_step(const Array& interval) {
  // The dead time at the start of an interval `interval` periods long, of lanes that switch.
  // iL is linear in time over so short a step (td^2 / 2 |iL''| is 1e-7 A); vc integrates it.
  dead_length(interval);
  if (loops_ == Loops::kEigen) {
    drive_ = dead_time_node_voltage(il_, vin_v_, vf_);
    buck_rhs(il_, vc_, drive_, p_cpl_w_, inv_l_, inv_c_, inv_r_, r_l_, vmin_v_, esr_, k1i_, k1v_);
    vc_ += share_ * (k1v_ + 0.5 * share_ * k1i_ * inv_c_);
    il_ += share_ * k1i_;
  } else {
    const Lanes x = lanes();
    const double *vin = vin_v_.data(), *vf = vf_.data(), *r_l = r_l_.data(), *td = share_.data();
#pragma GCC ivdep
    for (Eigen::Index i = 0; i < x.n; ++i) {
      double dil, dvc;
      buck_rhs(x.il[i], x.vc[i], dead_time_node_voltage(x.il[i], vin[i], vf[i]), x.p[i], x.inv_l[i],
               x.inv_c[i], x.inv_r[i], r_l[i], x.vmin[i], x.esr[i], dil, dvc);
      x.vc[i] += td[i] * (dvc + 0.5 * td[i] * dil * x.inv_c[i]);
      x.il[i] += td[i] * dil;
    }
  }
  if (any_filter_) filter_step(share_);
}

void BatchedBuck::step(const Eigen::Ref<const Array>& duty) {
  d_ = duty.max(0.0).min(1.0);
  off_ = 1.0 - d_;
  if (any_filter_) {  // the period's signals start here (after any load step's ESR jump)
    output_voltage(fx_vo_);
    fx_il_ = il_;
    filter_vin();
  }
  if (fidelity_ == Fidelity::kAveraged) {
    step_averaged();
    return;
  }
  const double inv_n = 1.0 / substeps_;
  r_ = r_l_ + ron_;
  // On interval, after the dead time at its start (if any): the high-side switch.
  if (any_dead_time_) {
    dead_step(d_);
    h_ = (d_ * period_s_ - share_) * inv_n;
  } else {
    h_ = d_ * (period_s_ * inv_n);
  }
  integrate(vin_v_, r_, h_);
  // Off interval, after its dead time: the low-side switch (or the diode, without Ron).
  if (any_dead_time_) {
    dead_step(off_);
    h_ = (off_ * period_s_ - share_) * inv_n;
  } else {
    h_ = off_ * (period_s_ * inv_n);
  }
  r_ = diode_.select(r_l_, r_);
  integrate(zero_, r_, h_);
}

}  // namespace buckrl::sim
