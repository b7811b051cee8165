#include "sim/batched.hpp"

namespace buckrl::sim {

BatchedBuck::BatchedBuck(int num_envs, Fidelity fidelity, int substeps)
    : fidelity_(fidelity), substeps_(substeps) {
  const Eigen::Index n = num_envs;
  for (Array* a : {&il_,     &vo_,  &vin_v_, &p_cpl_w_, &inv_l_, &inv_c_, &inv_r_, &r_l_,
                   &vmin_v_, &d_,   &drive_, &zero_,    &h_,     &k1i_,   &k1v_,   &k2i_,
                   &k2v_,    &k3i_, &k3v_,   &k4i_,     &k4v_,   &ti_,    &tv_})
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
  vmin_v_[env] = p.cpl_vmin_v;
  vin_v_[env] = p.vin_v;
  diode_[env] = p.topology == Topology::kDiode;
  any_diode_ = diode_.any();
}

void BatchedBuck::integrate(const Array& drive_v, const Array& h_s) {
  auto rhs = [&](const Array& il, const Array& vo, Array& dil, Array& dvo) {
    buck_rhs(il, vo, drive_v, p_cpl_w_, inv_l_, inv_c_, inv_r_, r_l_, vmin_v_, dil, dvo);
  };
  for (int s = 0; s < substeps_; ++s) {
    rhs(il_, vo_, k1i_, k1v_);
    ti_ = il_ + 0.5 * h_s * k1i_;
    tv_ = vo_ + 0.5 * h_s * k1v_;
    rhs(ti_, tv_, k2i_, k2v_);
    ti_ = il_ + 0.5 * h_s * k2i_;
    tv_ = vo_ + 0.5 * h_s * k2v_;
    rhs(ti_, tv_, k3i_, k3v_);
    ti_ = il_ + h_s * k3i_;
    tv_ = vo_ + h_s * k3v_;
    rhs(ti_, tv_, k4i_, k4v_);
    il_ += h_s / 6.0 * (k1i_ + 2.0 * k2i_ + 2.0 * k3i_ + k4i_);
    vo_ += h_s / 6.0 * (k1v_ + 2.0 * k2v_ + 2.0 * k3v_ + k4v_);
    if (any_diode_) il_ = diode_.select(il_.max(0.0), il_);
  }
}

void BatchedBuck::step(const Eigen::Ref<const Array>& duty) {
  d_ = duty.max(0.0).min(1.0);
  const double inv_n = 1.0 / substeps_;
  if (fidelity_ == Fidelity::kAveraged) {
    drive_ = d_ * vin_v_;
    h_.setConstant(period_s_ * inv_n);
    integrate(drive_, h_);
    return;
  }
  h_ = d_ * (period_s_ * inv_n);
  integrate(vin_v_, h_);
  h_ = (1.0 - d_) * (period_s_ * inv_n);
  integrate(zero_, h_);
}

}  // namespace buckrl::sim
