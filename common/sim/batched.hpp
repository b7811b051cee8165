#pragma once
/// Many converters in structure-of-arrays form, one fixed-step kernel over all of them.
///
/// This is the training simulator: each lane is one environment with its own L, C, Vin, R,
/// series resistance, CPL power and duty. Inputs change only at period boundaries (load steps
/// of training episodes are drawn on the period grid). Switched fidelity integrates the on
/// interval d T and the off interval (1 - d) T with the same number of steps in every lane,
/// each lane with its own step size, so edges are exact and the loop vectorizes. No allocation
/// in `step`. Two integrators (`BatchedIntegrator`):
///
/// - kRk4 (the built-in default): classical RK4. The diode topology clamps iL at 0 per
///   substep (no event location: use the scalar integrators for DCM studies). The dead time
///   starting each interval is one explicit step (its body diode chosen by iL at its start, as
///   the scalar simulator does), exact to second order in td.
/// - kTaylor5 (deploy/configs/default.toml's): each step a fifth-order Taylor series of the
///   interval's solution. Within an interval eq. (1) has constant inputs, so its Taylor
///   coefficients follow from a recurrence, 1 / vc's by the reciprocal's convolution, with one
///   division per step where RK4 divides in each of its four stages. Its error per step is
///   (w0 h)^6 / 720 (w0 = 1 / sqrt(LC)) against two RK4 steps' (w0 h)^5 / 1920: one step
///   per interval ends 1000 periods nearer the true state than two RK4 steps do (tested). A
///   series holds only up to the model's next kink, so a lane whose step crosses the CPL's
///   Vmin or 0 V (a start-up, a collapse) or whose diode current would turn negative (DCM)
///   redoes that step with kKinkRk4Substeps RK4 steps, clamping a diode lane's iL at 0 after
///   each. The dead time changes only the switch-node voltage and the series resistance, so it
///   enters as a kick to the interval's start state, exact to second order in td
///   (`dead_kick`).

#include <Eigen/Core>

#include "sim/fidelity.hpp"
#include "sim/plant.hpp"

namespace buckrl::sim {

class BatchedBuck {
 public:
  using Array = Eigen::ArrayXd;

  /// How kRk4's stages run over the lanes; both compute the same values, bit for bit without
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
  /// kTaylor5's RK4 steps that redo a step across a kink of the model (the class comment).
  static constexpr int kKinkRk4Substeps = 8;

  /// `substeps` steps of `integrator` per interval (switched: per on and per off interval),
  /// at least 1; kRk4 runs its stages as `loops`.
  BatchedBuck(int num_envs, Fidelity fidelity, int substeps = 2,
              BatchedIntegrator integrator = BatchedIntegrator::kRk4, Loops loops = kDefaultLoops);

  int size() const { return static_cast<int>(il_.size()); }
  Fidelity fidelity() const { return fidelity_; }
  BatchedIntegrator integrator() const { return integrator_; }

  /// Sets lane `env`'s plant (all but switching frequency, which is shared: `period_s`).
  void set_plant(int env, const PlantParams& p);
  void set_load_w(int env, double p_cpl_w) { p_cpl_w_[env] = p_cpl_w; }
  void set_vin_v(int env, double vin_v);
  /// Sets lane `env`'s state; its sensor filters settle on it (output = input).
  void set_state(int env, double il_a, double vc_v);
  /// Gives lane `env` first-order anti-alias filters (time constants, s; 0 = none) on its
  /// output voltage, inductor current and input voltage, settled on the lane's state. They
  /// see each substep's signals (first-order hold; kTaylor5: each step as two segments, through
  /// its midpoint), so the iL ripple reaches them as it is.
  void set_sensor_filter(int env, double tau_vo_s, double tau_il_s, double tau_vin_s);
  void set_period_s(double period_s) { period_s_ = period_s; }
  double period_s() const { return period_s_; }

  const Array& il_a() const { return il_; }
  /// Capacitor voltages (V); the output voltages when every ESR is 0 (else sim::output_voltage).
  const Array& vc_v() const { return vc_; }
  const Array& load_w() const { return p_cpl_w_; }
  const Array& vin_v() const { return vin_v_; }
  /// The sensor filters' outputs (V, A, V); a lane's channel without a filter reads its true
  /// value there (vo computed by the kernel: read sim::output_voltage for bit identity) while
  /// any lane has one.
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
  /// kRk4: `substeps_` steps of every lane.
  void integrate(const Array& drive_v, const Array& r_ohm, const Array& h_s);
  /// One RK4 step of length hs (s) of lane i's (il, vc) with drive (V) and series resistance r
  /// (ohm): the scalar integrator's, shared by Loops::kFused and kTaylor5's kink redo.
  static void rk4_lane(const Lanes& x, Eigen::Index i, double drive, double r, double hs,
                       double& il, double& vc);
  /// One RK4 step of length h_s of every lane, Loops::kFused.
  void rk4_substep(const Array& drive_v, const Array& r_ohm, const Array& h_s);
  /// The same step, Loops::kEigen (the stages in k*_, t*_).
  void rk4_substep_eigen(const Array& drive_v, const Array& r_ohm, const Array& h_s);
  /// share_ = the length (s) of the dead time starting an interval `interval` periods long
  /// (d_ or off_): 0 in lanes that do not switch.
  void dead_length(const Array& interval);
  /// drive_, r_: the averaged model's inputs over a period with dead time.
  void averaged_dead_inputs();
  void step_averaged();
  /// kRk4: one step over the dead time starting an interval `interval` periods long (d_ or
  /// off_) of the lanes that switch; leaves its length (s) in share_.
  void dead_step(const Array& interval);

  /// What kTaylor5's dead time at the start of an interval reads besides Lanes: its length
  /// (share_), the switch-node voltage less the interval's drive with iL >= 0 (V), what it
  /// rises by with iL < 0 (V), and the interval's series resistance less the dead time's (ohm).
  struct DeadLanes {
    const double *td, *pos, *jump, *dr;
  };
  /// `on`: the on interval's, else the off interval's.
  DeadLanes dead_lanes(bool on) const;
  /// Lane env's dead-time arrays (DeadLanes) from its plant and Vin.
  void set_dead_lanes(int env);
  /// Lane i's state (il, vc) at the start of an interval that opens with the dead time `d`,
  /// moved so that the interval's own dynamics from there end where the dead time's and then
  /// its own would.
  static void dead_kick(const Lanes& x, const DeadLanes& d, Eigen::Index i, double& il, double& vc);
  /// kTaylor5: `substeps_` steps of every lane; the first starts with the dead time `dead`
  /// (dead_lanes: the on interval's or the off one's), unless it is null.
  void integrate_taylor(const Array& drive_v, const Array& r_ohm, const Array& h_s,
                        const DeadLanes* dead);
  /// One Taylor step of length h_s of every lane (its dead time kicked in first, with `dead`
  /// or kDead); flags in kink_ (1) the lanes whose step crossed a kink and returns whether
  /// there are any; the new state into *_next_. kMidpoint: the state at h_s / 2 into *_mid_
  /// (for the sensor filters); kDiode: some lanes are diode lanes. The untemplated form picks
  /// the one this batch needs.
  bool taylor_step(const Array& drive_v, const Array& r_ohm, const Array& h_s,
                   const DeadLanes* dead);
  template <bool kMidpoint, bool kDiode, bool kDead>
  bool taylor_step(const Array& drive_v, const Array& r_ohm, const Array& h_s,
                   const DeadLanes& dead);
  /// Redoes the flagged lanes' step (and midpoint) from their start with RK4, into *_next_.
  void redo_kinks(const Array& drive_v, const Array& r_ohm, const Array& h_s,
                  const DeadLanes* dead);
  /// kTaylor5, switched: from `duty`, the on and off intervals' steps (h_, h_off_) and dead
  /// times (share_, share_off_); d_ and off_ are rk4's and the averaged model's.
  void taylor_lengths(const Eigen::Ref<const Array>& duty);
  /// The switched period, kTaylor5, after taylor_lengths.
  void step_switched_taylor();

  /// The output voltage of every lane at state (il, vc) into `out`.
  void output_voltage(const Array& il, const Array& vc, Array& out) const;
  /// Advances the vo and iL filters over the last `h_s` seconds, from fx_vo_, fx_il_ to the
  /// state (il, vc), where the next segment starts.
  void filter_step(const Array& h_s, const Array& il, const Array& vc);
  /// The Vin filters over one period (Vin is constant within it).
  void filter_vin();

  Fidelity fidelity_;
  int substeps_;
  BatchedIntegrator integrator_;
  Loops loops_;
  double period_s_ = 50e-6;
  Array il_, vc_;                                                     // state
  Array vin_v_, p_cpl_w_;                                             // inputs
  Array inv_l_, inv_c_, inv_r_, r_l_, ron_, esr_, td_, vf_, vmin_v_;  // plant
  Eigen::Array<bool, Eigen::Dynamic, 1> diode_;                       // topology per lane
  Array diode_mask_;                              // the same, 1.0 or 0.0, for the lane loop
  Array d_, off_, drive_, zero_, r_, share_, h_;  // per-period scratch
  Array k1i_, k1v_, k2i_, k2v_, k3i_, k3v_, k4i_, k4v_, ti_, tv_;  // RK4 scratch (kEigen)
  Array il_next_, vc_next_, kink_, il_mid_, vc_mid_;  // kTaylor5: a step's end, kinks, midpoint
  Array inv_tau_vo_, inv_tau_il_, inv_tau_vin_;       // filters (1/s, 0 = none)
  Array fvo_, fil_, fvin_, fx_vo_, fx_il_, fz_, fe_, fx1_;  // filter state, scratch
  // kTaylor5's dead time (DeadLanes) per interval: on, off
  Array dead_pos_on_, dead_pos_off_, dead_jump_, dead_dr_off_;
  Array series_on_, series_off_;  // switched: the on and off intervals' series resistance
  Array h_off_, share_off_;       // kTaylor5, switched: the off interval's step, dead time
  Eigen::Index num_diode_ = 0, num_dead_time_ = 0;  // lanes of each
  bool any_diode_ = false;
  bool any_dead_time_ = false;
  bool any_filter_ = false;
};

}  // namespace buckrl::sim
