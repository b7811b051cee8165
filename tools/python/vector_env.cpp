#include "vector_env.hpp"

#include <fmt/format.h>

#include <cmath>

#include "config/toml_reader.hpp"
#include "sim/plant.hpp"

namespace buckrl::python {

namespace {

config::RunConfig load(const std::string& path, const std::vector<std::string>& sets,
                       int num_envs) {
  if (num_envs < 1 || num_envs > 65536)
    throw config::ConfigError(fmt::format("num_envs {}: must be in [1, 65536]", num_envs));
  config::RunConfig c =
      config::load_run_config(path.empty() ? config::default_config_path() : path, sets);
  c.env.num_envs = num_envs;
  return c;
}

ActionKind parse_action(const std::string& a) {
  if (a == "discrete") return ActionKind::kDiscrete;
  if (a == "duty") return ActionKind::kDuty;
  throw config::ConfigError(fmt::format("action \"{}\": expected \"discrete\" or \"duty\"", a));
}

}  // namespace

VectorEnv::VectorEnv(const std::string& config, int num_envs, std::uint64_t seed,
                     const std::vector<std::string>& sets, const std::string& action)
    : config_(load(config, sets, num_envs)),
      kind_(parse_action(action)),
      actions_(config_.actions) {
  const auto n = static_cast<std::size_t>(num_envs);
  action_buf_.resize(n);
  for (auto* v : {&out_.vo_v, &out_.il_a, &out_.vin_v, &out_.inductance_h, &out_.capacitance_f,
                  &out_.plant_vin_v, &out_.load_resistance_ohm, &out_.p_cpl_w, &out_.d1_a_per_s,
                  &out_.d2_v_per_s})
    v->resize(n);
  out_.reward.resize(n);
  out_.terminated.resize(n);
  out_.truncated.resize(n);
  build(seed);
}

void VectorEnv::build(std::uint64_t seed) {
  const config::RunConfig& c = config_;
  env_ = std::make_unique<rl::ConverterEnv>(c.env, c.observation, c.reward, actions_, c.plant,
                                            c.randomize, c.vref_v, seed,
                                            rl::with_seed(c.platform, c.platform.seed + seed));
  const auto cells = static_cast<std::size_t>(num_envs()) * obs_dim();
  out_.obs.resize(cells);
  out_.final_obs.resize(cells);
}

void VectorEnv::reset(std::optional<std::uint64_t> seed) {
  if (seed) build(*seed);
  env_->reset_all();
  collect(false);
}

void VectorEnv::step_discrete(const std::int32_t* actions) {
  for (int i = 0; i < num_envs(); ++i) {
    if (actions[i] < 0 || actions[i] >= num_actions())
      throw config::ConfigError(
          fmt::format("actions[{}] = {}: out of [0, {})", i, actions[i], num_actions()));
    action_buf_[i] = actions[i];
  }
  env_->step(action_buf_, nullptr);
  collect(true);
}

void VectorEnv::step_duty(const double* duty) {
  for (int i = 0; i < num_envs(); ++i)
    if (!(duty[i] >= 0.0 && duty[i] <= 1.0))
      throw config::ConfigError(fmt::format("duty[{}] = {}: must be in [0, 1]", i, duty[i]));
  env_->step_duty(duty, nullptr);
  collect(true);
}

// Copies the environment's column-major outputs and each lane's plant and d1, d2.
void VectorEnv::collect(bool stepped) {
  const rl::EnvStep& s = env_->last();
  std::copy(s.obs.data(), s.obs.data() + s.obs.size(), out_.obs.begin());
  if (stepped) {
    std::copy(s.final_obs.data(), s.final_obs.data() + s.final_obs.size(), out_.final_obs.begin());
    std::copy(s.reward.data(), s.reward.data() + s.reward.size(), out_.reward.begin());
    std::copy(s.terminated.begin(), s.terminated.end(), out_.terminated.begin());
    std::copy(s.truncated.begin(), s.truncated.end(), out_.truncated.begin());
  } else {
    out_.final_obs = out_.obs;
    std::fill(out_.reward.begin(), out_.reward.end(), 0.0f);
    std::fill(out_.terminated.begin(), out_.terminated.end(), 0);
    std::fill(out_.truncated.begin(), out_.truncated.end(), 0);
  }
  for (int i = 0; i < num_envs(); ++i) {
    const sim::PlantParams& p = env_->plant(i).plant;
    const control::Measurement& m = env_->measurement(i);
    out_.vo_v[i] = m.vo_v;
    out_.il_a[i] = m.il_a;
    out_.vin_v[i] = m.vin_v;
    out_.inductance_h[i] = p.inductance_h;
    out_.capacitance_f[i] = p.capacitance_f;
    out_.plant_vin_v[i] = env_->vin_v(i);
    out_.load_resistance_ohm[i] = p.load_resistance_ohm;
    out_.p_cpl_w[i] = env_->load_w(i);
    sim::SegmentInput actual{env_->committed_duty(i), env_->vin_v(i), env_->load_w(i)};
    sim::SegmentInput nominal = actual;
    nominal.vin_v = config_.plant.vin_v;
    nominal.p_cpl_w = config_.p_cpl_w;
    const sim::Uncertainty d =
        sim::lumped_uncertainty(p, actual, config_.plant, nominal, {env_->il_a(i), env_->vc_v(i)});
    out_.d1_a_per_s[i] = d.d1_a_per_s;
    out_.d2_v_per_s[i] = d.d2_v_per_s;
  }
}

}  // namespace buckrl::python
