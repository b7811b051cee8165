#pragma once
/// A vector of buck-converter environments on the batched simulator (EnvPool style).
///
/// Each lane runs episodes of a randomized plant and digital platform (PlantSampler, seed =
/// base seed + lane id; the platform's noise seed = its seed + lane + N x episode)
/// with random CPL steps on the period grid. `step` advances every lane by one agent step
/// (`periods_per_step` switching periods at the chosen duty) and auto-resets lanes whose
/// episode ended, returning the final observation of the ended episode separately so a
/// truncated episode can be bootstrapped. Buffers are preallocated; `step` does not allocate.
/// Not thread-safe.

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

#include "rl/mdp.hpp"
#include "sim/batched.hpp"
#include "sim/plant_sampler.hpp"
#include "sim/platform.hpp"
#include "util/status.hpp"

namespace buckrl::rl {

struct EnvConfig {
  int num_envs = 16;
  int periods_per_step = 1;        ///< Agent sample time in switching periods.
  double episode_s = 0.4;          ///< Time limit (a truncation, not a termination).
  int load_steps_per_episode = 2;  ///< CPL steps at uniform random times in the episode.
  double start_rest_prob = 0.25;   ///< Chance of starting from 0 V (start-up); else at Vref.
  sim::Fidelity fidelity = sim::Fidelity::kSwitched;
  /// Integration steps per on / off interval; 0: the integrator's own (sim::default_substeps).
  int substeps = 0;
  sim::BatchedIntegrator integrator = sim::BatchedIntegrator::kRk4;  ///< sim::BatchedBuck's
};
Status validate(const EnvConfig& c);
/// c.substeps, or the integrator's own when it is 0. O(1).
inline int resolved_substeps(const EnvConfig& c) {
  return c.substeps > 0 ? c.substeps : sim::default_substeps(c.integrator);
}

/// Per-step outputs, one entry per lane, valid until the next `step`.
struct EnvStep {
  Eigen::MatrixXf obs;        ///< obs_dim x N: observation to act on next (after auto-reset).
  Eigen::MatrixXf final_obs;  ///< obs_dim x N: observation after this step, before any reset.
  Eigen::VectorXf reward;
  std::vector<std::uint8_t> terminated;  ///< Under/over-voltage: do not bootstrap.
  std::vector<std::uint8_t> truncated;   ///< Time limit: bootstrap from final_obs.
};

/// Episode summary for logging.
struct EpisodeEnd {
  int lane;
  double return_sum;
  int length;
  bool terminated;
};

/// `c` with its noise seed set to `seed` (each process's environments get their own streams).
inline sim::PlatformConfig with_seed(sim::PlatformConfig c, std::uint64_t seed) {
  c.seed = seed;
  return c;
}

class ConverterEnv {
 public:
  ConverterEnv(const EnvConfig& env, const ObservationConfig& obs, const RewardConfig& reward,
               const ActionSpace& actions, const sim::PlantParams& nominal,
               const sim::PlantRanges& ranges, double vref_v, std::uint64_t seed,
               const sim::PlatformConfig& platform = {});

  int num_envs() const { return env_.num_envs; }
  int obs_dim() const { return obs_dim_; }
  const ActionSpace& actions() const { return actions_; }
  double agent_dt_s() const { return env_.periods_per_step * sim_.period_s(); }
  const EnvStep& last() const { return out_; }
  /// Resets every lane; fills last().obs.
  void reset_all();
  /// Applies action `actions[i]` to lane i. Fills last(); appends finished episodes to `ended`.
  void step(const std::vector<std::int32_t>& actions, std::vector<EpisodeEnd>* ended);
  /// The same with the duty of each lane given directly (`duty[i]`, clamped to [0, 1]; the
  /// platform's delay and DPWM still apply), bypassing the action space and its law.
  void step_duty(const double* duty, std::vector<EpisodeEnd>* ended);
  /// What lane i's ADC read at the current agent step (the observation's source).
  const control::Measurement& measurement(int i) const { return meas_[i]; }
  /// Lane i's state: inductor current (A), capacitor voltage (V), CPL power (W), input (V).
  double il_a(int i) const { return sim_.il_a()[i]; }
  double vc_v(int i) const { return sim_.vc_v()[i]; }
  double load_w(int i) const { return sim_.load_w()[i]; }
  double vin_v(int i) const { return sim_.vin_v()[i]; }
  /// The duty lane i's PWM now holds.
  double committed_duty(int i) const { return prev_duty_[i]; }
  /// The plant of lane `i`'s current episode and its initial CPL power.
  const sim::PlantDraw& plant(int i) const { return draws_[i]; }

 private:
  void advance(std::vector<EpisodeEnd>* ended);  // the periods of a step, rewards, resets
  void reset_lane(int i);
  void observe_lane(int i, float* out);
  double output_voltage_v(int i) const;  // lane i across C and ESR (V), what a sensor reads
  void sample_lane(int i);               // the ADC reads lane i's state into meas_[i]

  EnvConfig env_;
  RewardConfig reward_cfg_;
  const ActionSpace& actions_;
  double vref_v_;
  int obs_dim_;
  int steps_per_episode_;
  sim::BatchedBuck sim_;
  std::vector<sim::PlantSampler> samplers_;
  std::vector<std::mt19937_64> rngs_;
  std::vector<ObservationBuilder> builders_;
  std::vector<Modulator> modulators_;
  /// Each lane's MCU (noise seed = platform seed + lane) and what its ADC read at the current
  /// agent step: the observation and the law see the same sample.
  std::vector<sim::Platform> platforms_;
  std::vector<control::Measurement> meas_;
  std::vector<sim::PlantDraw> draws_;
  std::vector<std::vector<std::pair<int, double>>> load_steps_;  // (step index, W) per lane
  std::vector<int> t_;                                           // agent steps into the episode
  std::vector<std::uint64_t> episodes_;                          // episodes begun per lane
  std::vector<double> ret_;
  std::vector<double> prev_duty_;
  std::vector<std::uint8_t> was_up_;
  Eigen::ArrayXd duty_;       // applied in the first period of a step
  Eigen::ArrayXd duty_rest_;  // applied in its later periods (the committed duty)
  sim::PlantRanges ranges_;
  EnvStep out_;
};

}  // namespace buckrl::rl
