#include "sim/batched.hpp"

#include <algorithm>

namespace buckrl::sim {

BatchedBuck::BatchedBuck(int num_envs, Fidelity fidelity, int substeps,
                         BatchedIntegrator integrator, Loops loops)
    : fidelity_(fidelity),
      substeps_(std::max(substeps, 1)),
      integrator_(integrator),
      loops_(loops) {
  const Eigen::Index n = num_envs;
  for (Array* a :
       {&il_, &vc_,     &vin_v_, &p_cpl_w_, &inv_l_, &inv_c_, &inv_r_, &r_l_,   &ron_, &esr_, &td_,
        &vf_, &vmin_v_, &d_,     &drive_,   &zero_,  &r_,     &off_,   &share_, &h_,   &tv_})
    a->setZero(n);
  for (Array* a : {&inv_tau_vo_, &inv_tau_il_, &inv_tau_vin_, &fvo_, &fil_, &fvin_, &fx_vo_,
                   &fx_il_, &fz_, &fe_, &fx1_})
    a->setZero(n);
  for (Array* a : {&diode_mask_, &il_next_, &vc_next_, &kink_, &il_mid_, &vc_mid_, &dead_pos_on_,
                   &dead_pos_off_, &dead_jump_, &dead_dr_off_, &series_on_, &series_off_, &h_off_,
                   &share_off_})
    a->setZero(n);
  diode_.setConstant(n, false);
  const PlantParams nominal;
  for (int i = 0; i < num_envs; ++i) set_plant(i, nominal);
  period_s_ = nominal.period_s();
}

void BatchedBuck::set_plant(int env, const PlantParams& p) {
  // Counts, not a scan of every lane: setting n lanes costs O(n).
  num_diode_ += (p.topology == Topology::kDiode) - (diode_[env] ? 1 : 0);
  num_dead_time_ += (p.dead_time_s > 0.0) - (td_[env] > 0.0 ? 1 : 0);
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
  diode_mask_[env] = diode_[env] ? 1.0 : 0.0;
  any_diode_ = num_diode_ > 0;
  any_dead_time_ = num_dead_time_ > 0;
  set_dead_lanes(env);
}

void BatchedBuck::set_vin_v(int env, double vin_v) {
  vin_v_[env] = vin_v;
  set_dead_lanes(env);
}

void BatchedBuck::set_dead_lanes(int env) {
  // dead_time_node_voltage less the drive: the on interval's is Vin, the off one's 0.
  const double vin = vin_v_[env], vf = vf_[env];
  dead_pos_on_[env] = -vf - vin;
  dead_pos_off_[env] = -vf;
  dead_jump_[env] = vin + 2.0 * vf;  // iL < 0: the high-side diode conducts instead
  dead_dr_off_[env] = diode_[env] ? 0.0 : ron_[env];  // the on interval's: ron_
  series_on_[env] = r_l_[env] + ron_[env];
  series_off_[env] = diode_[env] ? r_l_[env] : series_on_[env];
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

void BatchedBuck::output_voltage(const Array& il, const Array& vc, Array& out) const {
  out = vc + esr_ * capacitor_current(il, vc, p_cpl_w_, inv_r_, vmin_v_);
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

void BatchedBuck::filter_step(const Array& h_s, const Array& il, const Array& vc) {
  output_voltage(il, vc, fx1_);
  hold(fvo_, fx_vo_, fx1_, h_s, inv_tau_vo_, fz_, fe_);
  fx_vo_ = fx1_;
  hold(fil_, fx_il_, il, h_s, inv_tau_il_, fz_, fe_);
  fx_il_ = il;
}

void BatchedBuck::filter_vin() {
  fe_ = (-period_s_ * inv_tau_vin_).exp();
  fvin_ = vin_v_ + (fvin_ - vin_v_) * fe_;
}

BatchedBuck::Lanes BatchedBuck::lanes() {
  return {il_.data(),    vc_.data(),     p_cpl_w_.data(), inv_l_.data(), inv_c_.data(),
          inv_r_.data(), vmin_v_.data(), esr_.data(),     il_.size()};
}

[[gnu::always_inline]] inline void BatchedBuck::rk4_lane(const Lanes& x, Eigen::Index i,
                                                         double drive, double r, double hs,
                                                         double& il, double& vc) {
  auto rhs = [&](double i_a, double v_v, double& dil, double& dvc) {
    buck_rhs(i_a, v_v, drive, x.p[i], x.inv_l[i], x.inv_c[i], x.inv_r[i], r, x.vmin[i], x.esr[i],
             dil, dvc);
  };
  const double i0 = il, v0 = vc;
  double k1i, k1v, k2i, k2v, k3i, k3v, k4i, k4v;
  rhs(i0, v0, k1i, k1v);
  rhs(i0 + 0.5 * hs * k1i, v0 + 0.5 * hs * k1v, k2i, k2v);
  rhs(i0 + 0.5 * hs * k2i, v0 + 0.5 * hs * k2v, k3i, k3v);
  rhs(i0 + hs * k3i, v0 + hs * k3v, k4i, k4v);
  il = i0 + hs / 6.0 * (k1i + 2.0 * k2i + 2.0 * k3i + k4i);
  vc = v0 + hs / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
}

void BatchedBuck::rk4_substep(const Array& drive_v, const Array& r_ohm, const Array& h_s) {
  const Lanes x = lanes();
  const double *drive = drive_v.data(), *r = r_ohm.data(), *h = h_s.data();
  // A lane's RK4 step is the scalar integrator's, in registers. GCC vectorizes the loop only
  // without trapping math (CMakeLists.txt): it will not if-convert the CPL's branches else.
#pragma GCC ivdep
  for (Eigen::Index i = 0; i < x.n; ++i) rk4_lane(x, i, drive[i], r[i], h[i], x.il[i], x.vc[i]);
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
    if (any_filter_) filter_step(h_s, il_, vc_);
  }
}

namespace {

/// The dead time at an edge of an interval `interval_s` long (s): min(td, interval) where the
/// period switches (0 < d < 1), else 0. `&`, not `&&`: GCC vectorizes the loops that call it.
[[gnu::always_inline]] inline double edge_dead_s(double d, double td_s, double interval_s) {
  return (d > 0.0) & (d < 1.0) ? std::min(td_s, interval_s) : 0.0;
}

constexpr int kOrder = 5;  // of the Taylor series
constexpr double kInverse[kOrder] = {1.0, 1.0 / 2, 1.0 / 3, 1.0 / 4, 1.0 / 5};
constexpr double kHalfPower[kOrder + 1] = {1.0, 1.0 / 2, 1.0 / 4, 1.0 / 8, 1.0 / 16, 1.0 / 32};

}  // namespace

BatchedBuck::DeadLanes BatchedBuck::dead_lanes(bool on) const {
  if (on) return {share_.data(), dead_pos_on_.data(), dead_jump_.data(), ron_.data()};
  return {share_off_.data(), dead_pos_off_.data(), dead_jump_.data(), dead_dr_off_.data()};
}

[[gnu::always_inline]] inline void BatchedBuck::dead_kick(const Lanes& x, const DeadLanes& d,
                                                          Eigen::Index i, double& il, double& vc) {
  // Over the dead time only the switch-node voltage and the series resistance differ from the
  // interval's own: iL's slope by a, constant over so short a time (td^2 / 2 |iL''| is 1e-7 A).
  // Dead time then the interval's dynamics end where these alone do from (il + a td,
  // vc - a td^2 / 2C), to second order in td.
  // (A load under ?: would not vectorize: `jump` is loaded apart.)
  const double td = d.td[i], jump = d.jump[i];
  const double node_v = d.pos[i] + (il < 0.0 ? jump : 0.0);  // less the interval's drive
  const double kick = (node_v + d.dr[i] * il) * (td * x.inv_l[i]);
  il += kick;
  vc -= kick * (0.5 * td) * x.inv_c[i];
}

template <bool kMidpoint, bool kDiode, bool kDead>
bool BatchedBuck::taylor_step(const Array& drive_v, const Array& r_ohm, const Array& h_s,
                              const DeadLanes& dl) {
  const Lanes x = lanes();
  double *il_mid = il_mid_.data(), *vc_mid = vc_mid_.data();
  const double *drive = drive_v.data(), *r = r_ohm.data(), *h = h_s.data();
  const double* diode = diode_mask_.data();
  double *il_next = il_next_.data(), *vc_next = vc_next_.data(), *kink = kink_.data();
  // Every load is unconditional and every branch a select, so GCC vectorizes the loop (it
  // will not if-convert the compares without -fno-trapping-math: CMakeLists.txt).
  auto lane = [&](Eigen::Index i) {
    // ik, vk[k]: the k-th Taylor coefficients of iL and vc about the step's start, each times
    // h^k, so the step's end is their sum and its midpoint the sum weighted by 2^-k; q[k]
    // those of the CPL's current above Vmin, P / vc (from vc q = P); below it q is 0 and the
    // CPL's slope joins the R load's conductance g. Each coefficient depends on the last:
    // terms off that chain are grouped apart, for the core to overlap lanes' chains.
    const double hs = h[i];
    double ik = x.il[i], vk[kOrder + 1], q[kOrder];
    vk[0] = x.vc[i];
    if constexpr (kDead) dead_kick(x, dl, i, ik, vk[0]);
    const double p = x.p[i], vmin = x.vmin[i];
    const bool above = vk[0] >= vmin;
    const double w0 = 1.0 / (above ? vk[0] : vmin), slope = p * w0 * w0;  // below: P / Vmin^2
    q[0] = above ? p * w0 : 0.0;
    const double g = x.inv_r[i] + ((above | (vk[0] <= 0.0)) ? 0.0 : slope);
    const double h_l = x.inv_l[i] * hs, h_c = x.inv_c[i] * hs, esr = x.esr[i], rs = r[i];
    const double u = drive[i];
    double il = ik, vc = vk[0], il_half = ik, vc_half = vk[0];
#pragma GCC unroll 8
    for (int k = 0; k < kOrder; ++k) {
      if (k > 0) {
        double conv = 0.0;  // sum of vk[j] q[k - j], j = 1..k: vk[k], the newest, last
#pragma GCC unroll 8
        for (int j = 1; j <= k; ++j) conv += vk[j] * q[k - j];
        q[k] = -w0 * conv;
      }
      const double ic = (ik - vk[k] * g) - q[k];
      const double drive_k = ((k == 0 ? u : 0.0) - vk[k]) - rs * ik;
      ik = (drive_k - esr * ic) * (h_l * kInverse[k]);
      vk[k + 1] = ic * (h_c * kInverse[k]);
      il += ik;
      vc += vk[k + 1];
      if constexpr (kMidpoint) {
        il_half += ik * kHalfPower[k + 1];
        vc_half += vk[k + 1] * kHalfPower[k + 1];
      }
    }
    if constexpr (kMidpoint) {
      il_mid[i] = il_half;
      vc_mid[i] = vc_half;
    }
    bool crossed = ((vc >= vmin) != above) | ((vc > 0.0) != (vk[0] > 0.0));  // no branch
    if constexpr (kDiode) crossed = crossed | ((diode[i] > 0.0) & (il < 0.0));
    kink[i] = crossed ? 1.0 : 0.0;
    il_next[i] = il;  // apart from the start, which a lane to redo steps from
    vc_next[i] = vc;
  };
#pragma GCC ivdep
  for (Eigen::Index i = 0; i < x.n; ++i) lane(i);
  return (kink_ != 0.0).any();  // a pass of its own: a sum in the loop would not vectorize
}

void BatchedBuck::redo_kinks(const Array& drive_v, const Array& r_ohm, const Array& h_s,
                             const DeadLanes* dead) {
  const Lanes x = lanes();
  for (Eigen::Index i = 0; i < x.n; ++i) {
    if (kink_[i] == 0.0) continue;
    const double hs = h_s[i] / kKinkRk4Substeps;
    double il = x.il[i], vc = x.vc[i];
    if (dead) dead_kick(x, *dead, i, il, vc);
    for (int s = 0; s < kKinkRk4Substeps; ++s) {
      if (2 * s == kKinkRk4Substeps) {  // the midpoint, for the sensor filters
        il_mid_[i] = il;
        vc_mid_[i] = vc;
      }
      rk4_lane(x, i, drive_v[i], r_ohm[i], hs, il, vc);
      if (diode_[i]) il = std::max(il, 0.0);
    }
    il_next_[i] = il;
    vc_next_[i] = vc;
  }
}

bool BatchedBuck::taylor_step(const Array& drive_v, const Array& r_ohm, const Array& h_s,
                              const DeadLanes* dead) {
  // The form this batch needs: index bits (midpoint, diode, dead) as the template's.
  using Step = bool (BatchedBuck::*)(const Array&, const Array&, const Array&, const DeadLanes&);
  static constexpr Step kForms[8] = {
      &BatchedBuck::taylor_step<false, false, false>, &BatchedBuck::taylor_step<false, false, true>,
      &BatchedBuck::taylor_step<false, true, false>,  &BatchedBuck::taylor_step<false, true, true>,
      &BatchedBuck::taylor_step<true, false, false>,  &BatchedBuck::taylor_step<true, false, true>,
      &BatchedBuck::taylor_step<true, true, false>,   &BatchedBuck::taylor_step<true, true, true>};
  const int form = (any_filter_ ? 4 : 0) + (any_diode_ ? 2 : 0) + (dead ? 1 : 0);
  return (this->*kForms[form])(drive_v, r_ohm, h_s, dead ? *dead : DeadLanes{});
}

void BatchedBuck::integrate_taylor(const Array& drive_v, const Array& r_ohm, const Array& h_s,
                                   const DeadLanes* dead) {
  // The sensor filters see each step as two straight segments, through its midpoint: vc is
  // a parabola within an interval, whose bulge a single chord would leave out of their input.
  for (int s = 0; s < substeps_; ++s) {
    const DeadLanes* first_dead = s == 0 ? dead : nullptr;
    if (taylor_step(drive_v, r_ohm, h_s, first_dead)) redo_kinks(drive_v, r_ohm, h_s, first_dead);
    il_.swap(il_next_);  // O(1): the arrays trade their buffers
    vc_.swap(vc_next_);
    if (any_filter_) {
      tv_ = 0.5 * h_s;
      filter_step(tv_, il_mid_, vc_mid_);
      filter_step(tv_, il_, vc_);
    }
  }
}

void BatchedBuck::taylor_lengths(const Eigen::Ref<const Array>& duty) {
  // Each interval's step (h_, h_off_) and dead time (share_, share_off_) in one loop GCC
  // vectorizes; nothing on this path reads d_ and off_.
  const double *u = duty.data(), *td = td_.data();
  double *h_on = h_.data(), *h_off = h_off_.data();
  double *share_on = share_.data(), *share_off = share_off_.data();
  const double period = period_s_, step_s = period_s_ / substeps_;
  const bool dead = any_dead_time_;
#pragma GCC ivdep
  for (Eigen::Index i = 0; i < d_.size(); ++i) {
    const double di = std::min(std::max(u[i], 0.0), 1.0), offi = 1.0 - di;
    h_on[i] = di * step_s;
    h_off[i] = offi * step_s;
    if (dead) {
      share_on[i] = edge_dead_s(di, td[i], di * period);
      share_off[i] = edge_dead_s(di, td[i], offi * period);
    }
  }
}

void BatchedBuck::step_switched_taylor() {
  const DeadLanes on = dead_lanes(true), off = dead_lanes(false);
  // On interval: the high-side switch, after the dead time starting it (if any: dead_kick).
  integrate_taylor(vin_v_, series_on_, h_, any_dead_time_ ? &on : nullptr);
  // Off interval: the low-side switch (or the diode, without Ron), after its dead time.
  integrate_taylor(zero_, series_off_, h_off_, any_dead_time_ ? &off : nullptr);
}

void BatchedBuck::dead_length(const Array& interval) {
  // A loop GCC vectorizes (Eigen's && of two comparisons is not).
  const double *d = d_.data(), *td = td_.data(), *length = interval.data();
  double* share = share_.data();
#pragma GCC ivdep
  for (Eigen::Index i = 0; i < share_.size(); ++i)
    share[i] = edge_dead_s(d[i], td[i], length[i] * period_s_);
}

void BatchedBuck::step_averaged() {
  const double inv_n = 1.0 / substeps_;
  h_.setConstant(period_s_ * inv_n);
  auto run = [this] {
    if (integrator_ == BatchedIntegrator::kTaylor5)
      integrate_taylor(drive_, r_, h_, nullptr);
    else
      integrate(drive_, r_, h_);
  };
  if (!any_dead_time_) {
    drive_ = d_ * vin_v_;
    r_ = r_l_ + ron_ * diode_.select(d_, 1.0);
    run();
    return;
  }
  averaged_dead_inputs();
  run();
}

void BatchedBuck::averaged_dead_inputs() {
  // The period's average node voltage and switch conduction, as the scalar averaged_input:
  // one loop GCC vectorizes (as Eigen passes, six).
  const double *d = d_.data(), *off = off_.data(), *td = td_.data(), *il = il_.data();
  const double *vin = vin_v_.data(), *vf = vf_.data(), *r_l = r_l_.data(), *ron = ron_.data();
  const double* diode = diode_mask_.data();
  double *drive = drive_.data(), *r = r_.data();
  const double period = period_s_;
#pragma GCC ivdep
  for (Eigen::Index i = 0; i < d_.size(); ++i) {
    const double di = d[i], tdi = td[i], vini = vin[i], vfi = vf[i], ili = il[i];
    const double offi = off[i];  // loaded apart: a load under ?: would not vectorize
    const double rise_s = edge_dead_s(di, tdi, di * period);
    const double dead_s = edge_dead_s(di, tdi, offi * period) + rise_s;
    const double node_v = dead_time_node_voltage(ili, vini, vfi);
    drive[i] = vini * (di - rise_s / period) + node_v * (dead_s / period);
    const double conducts = diode[i] > 0.0 ? di : 1.0 - dead_s / period;  // the diode: while on
    r[i] = r_l[i] + ron[i] * conducts;
  }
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
  if (any_filter_) filter_step(share_, il_, vc_);
}

void BatchedBuck::step(const Eigen::Ref<const Array>& duty) {
  const bool taylor_switched =
      fidelity_ == Fidelity::kSwitched && integrator_ == BatchedIntegrator::kTaylor5;
  if (taylor_switched) {
    taylor_lengths(duty);
  } else {
    d_ = duty.max(0.0).min(1.0);
    off_ = 1.0 - d_;
  }
  if (any_filter_) {  // the period's signals start here (after any load step's ESR jump)
    output_voltage(il_, vc_, fx_vo_);
    fx_il_ = il_;
    filter_vin();
  }
  if (fidelity_ == Fidelity::kAveraged) {
    step_averaged();
    return;
  }
  if (taylor_switched) {
    step_switched_taylor();
    return;
  }
  const double inv_n = 1.0 / substeps_;
  // On interval, after the dead time at its start (if any): the high-side switch.
  if (any_dead_time_) {
    dead_step(d_);
    h_ = (d_ * period_s_ - share_) * inv_n;
  } else {
    h_ = d_ * (period_s_ * inv_n);
  }
  integrate(vin_v_, series_on_, h_);
  // Off interval, after its dead time: the low-side switch (or the diode, without Ron).
  if (any_dead_time_) {
    dead_step(off_);
    h_ = (off_ * period_s_ - share_) * inv_n;
  } else {
    h_ = off_ * (period_s_ * inv_n);
  }
  integrate(zero_, series_off_, h_);
}

}  // namespace buckrl::sim
