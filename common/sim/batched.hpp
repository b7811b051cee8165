#pragma once
/// Many converters in structure-of-arrays form, one fixed-step RK4 kernel over all of them.
///
/// This is the training simulator: each lane is one environment with its own L, C, Vin, R,
/// series resistance, CPL power and duty. Inputs change only at period boundaries (load steps
/// of training episodes are drawn on the period grid). Switched fidelity integrates the on
/// interval d T and the off interval (1 - d) T with the same number of substeps in every lane,
/// each lane with its own step size, so edges are exact and the loop vectorizes. The diode
/// topology clamps iL at 0 per substep (no event location: use the scalar integrators for DCM
/// studies). The dead time starting each interval is one explicit step (its body diode chosen
/// by iL at its start, as the scalar simulator does), exact to second order in td. No
/// allocation in `step`.

#include <Eigen/Core>

#include "sim/fidelity.hpp"
#include "sim/plant.hpp"

namespace buckrl::sim {

class BatchedBuck {
 public:
  using Array = Eigen::ArrayXd;

  /// How the RK4 stages run over the lanes; both compute the same values, bit for bit without
  /// FMA (with it GCC contracts each its own way: within 1e-9).
  enum class Loops {
    kEigen,  ///< One Eigen expression per operation over all lanes: Eigen's own SIMD packets.
    kFused,  ///< One loop per substep, each lane's stages in registers, vectorized by GCC.
  };
  /// The faster of the two for this build (measured, docs/results.md): the fused loop where
  /// the compiler has AVX2 or wider, Eigen's passes on baseline x86-64 (SSE2).
#if defined(__AVX2__)
  static constexpr Loops kDefaultLoops = Loops::kFused;
#else
  static constexpr Loops kDefaultLoops = Loops::kEigen;
#endif

  /// `substeps` RK4 steps per interval (switched: per on and per off interval).
  BatchedBuck(int num_envs, Fidelity fidelity, int substeps = 2, Loops loops = kDefaultLoops);

  int size() const { return static_cast<int>(il_.size()); }
  Fidelity fidelity() const { return fidelity_; }

  /// Sets lane `env`'s plant (all but switching frequency, which is shared: `period_s`).
  void set_plant(int env, const PlantParams& p);
  void set_load_w(int env, double p_cpl_w) { p_cpl_w_[env] = p_cpl_w; }
  void set_vin_v(int env, double vin_v) { vin_v_[env] = vin_v; }
  /// Sets lane `env`'s state; its sensor filters settle on it (output = input).
  void set_state(int env, double il_a, double vc_v);
  /// Gives lane `env` first-order anti-alias filters (time constants, s; 0 = none) on its
  /// output voltage, inductor current and input voltage, settled on the lane's state. They
  /// see each substep's signals (first-order hold), so the iL ripple reaches them as it is.
  void set_sensor_filter(int env, double tau_vo_s, double tau_il_s, double tau_vin_s);
  void set_period_s(double period_s) { period_s_ = period_s; }
  double period_s() const { return period_s_; }

  const Array& il_a() const { return il_; }
  /// Capacitor voltages (V); the output voltages when every ESR is 0 (else sim::output_voltage).
  const Array& vc_v() const { return vc_; }
  const Array& load_w() const { return p_cpl_w_; }
  const Array& vin_v() const { return vin_v_; }
  /// The sensor filters' outputs (V, A, V); a lane's channel without a filter reads its true
  /// value there (vo computed by the kernel: read sim::output_voltage for bit identity).
  const Array& sensed_vo_v() const { return fvo_; }
  const Array& sensed_il_a() const { return fil_; }
  const Array& sensed_vin_v() const { return fvin_; }

  /// Advances every lane by one period; `duty` has size() entries, clamped to [0, 1].
  void step(const Eigen::Ref<const Array>& duty);

 private:
  /// The state and the plant arrays a fused loop over the lanes reads, as raw pointers: each
  /// is its own allocation, which the loops' `#pragma GCC ivdep` relies on.
  struct Lanes {
    double *il, *vc;
    const double *p, *inv_l, *inv_c, *inv_r, *vmin, *esr;
    Eigen::Index n;
  };
  Lanes lanes();
  void integrate(const Array& drive_v, const Array& r_ohm, const Array& h_s);
  /// One RK4 step of length h_s of every lane, Loops::kFused.
  void rk4_substep(const Array& drive_v, const Array& r_ohm, const Array& h_s);
  /// The same step, Loops::kEigen (the stages in k*_, t*_).
  void rk4_substep_eigen(const Array& drive_v, const Array& r_ohm, const Array& h_s);
  /// share_ = the length (s) of the dead time starting an interval `interval` periods long
  /// (d_ or off_): 0 in lanes that do not switch.
  void dead_length(const Array& interval);
  void step_averaged();
  /// One step over the dead time starting an interval `interval` periods long (d_ or off_) of
  /// the lanes that switch; leaves its length (s) in share_.
  void dead_step(const Array& interval);
  /// The output voltage of every lane at the present state into `out`.
  void output_voltage(Array& out) const;
  /// Advances the vo and iL filters over the last `h_s` seconds (from fx_vo_, fx_il_ to the
  /// present state); the next interval starts from here.
  void filter_step(const Array& h_s);
  /// The Vin filters over one period (Vin is constant within it).
  void filter_vin();

  Fidelity fidelity_;
  int substeps_;
  Loops loops_;
  double period_s_ = 50e-6;
  Array il_, vc_;                                                     // state
  Array vin_v_, p_cpl_w_;                                             // inputs
  Array inv_l_, inv_c_, inv_r_, r_l_, ron_, esr_, td_, vf_, vmin_v_;  // plant
  Eigen::Array<bool, Eigen::Dynamic, 1> diode_;                       // topology per lane
  Array d_, off_, drive_, zero_, r_, share_, h_;                      // per-period scratch
  Array k1i_, k1v_, k2i_, k2v_, k3i_, k3v_, k4i_, k4v_, ti_, tv_;     // RK4 scratch (kEigen)
  Array inv_tau_vo_, inv_tau_il_, inv_tau_vin_;                       // filters (1/s, 0 = none)
  Array fvo_, fil_, fvin_, fx_vo_, fx_il_, fz_, fe_, fx1_;            // filter state, scratch
  bool any_diode_ = false;
  bool any_dead_time_ = false;
  bool any_filter_ = false;
};

}  // namespace buckrl::sim
