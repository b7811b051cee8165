#pragma once
/// The C++ side of `buckrl.VectorEnv`: the run config's MDP on rl::ConverterEnv (the batched
/// switched kernel), with every output in preallocated row-major buffers that the pybind11
/// layer copies into numpy arrays. Knows no Python.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "config/run_config.hpp"
#include "rl/converter_env.hpp"

namespace buckrl::python {

enum class ActionKind { kDiscrete, kDuty };

/// Per-lane outputs of the last reset or step, row-major (lane-major), valid until the next.
struct Outputs {
  std::vector<float> obs, final_obs;  ///< num_envs x obs_dim.
  std::vector<float> reward;
  std::vector<std::uint8_t> terminated, truncated;
  std::vector<double> vo_v, il_a, vin_v;            ///< What each lane's ADC read.
  std::vector<double> inductance_h, capacitance_f,  ///< Each lane's episode plant...
      plant_vin_v, load_resistance_ohm, p_cpl_w;    ///< ...and its CPL power now (W).
  std::vector<double> d1_a_per_s, d2_v_per_s;       ///< eq. (3)-(4) at the lane's state.
};

/// Contract: not thread-safe; reset and step are O(num_envs x periods_per_step) and do not
/// allocate (rebuilding the environment for a new seed does). Lane i of seed s draws its plants
/// from seed s + i, as every buckrl environment. Throws config::ConfigError for bad input,
/// naming the key or argument.
class VectorEnv {
 public:
  /// `config` a run config file (empty: the default), `sets` its SECTION.KEY=VALUE overrides.
  VectorEnv(const std::string& config, int num_envs, std::uint64_t seed,
            const std::vector<std::string>& sets, const std::string& action);
  int num_envs() const { return config_.env.num_envs; }
  int obs_dim() const { return env_->obs_dim(); }
  int num_actions() const { return static_cast<int>(actions_.size()); }
  double agent_dt_s() const { return env_->agent_dt_s(); }
  ActionKind action_kind() const { return kind_; }
  const config::RunConfig& config() const { return config_; }
  /// Resets every lane (a new seed rebuilds the environment's streams). Fills outputs().
  void reset(std::optional<std::uint64_t> seed);
  /// One agent step: `actions` (discrete) or `duty` (duty kind) of num_envs entries, checked
  /// first. Lanes whose episode ended are reset (final_obs holds their last observation).
  void step_discrete(const std::int32_t* actions);
  void step_duty(const double* duty);
  const Outputs& outputs() const { return out_; }

 private:
  void build(std::uint64_t seed);
  void collect(bool stepped);

  config::RunConfig config_;
  ActionKind kind_;
  rl::ActionSpace actions_;
  std::unique_ptr<rl::ConverterEnv> env_;
  std::vector<std::int32_t> action_buf_;
  Outputs out_;
};

}  // namespace buckrl::python
