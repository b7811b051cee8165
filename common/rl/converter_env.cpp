#include "rl/converter_env.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "util/seeds.hpp"

namespace buckrl::rl {

Status validate(const EnvConfig& c) {
  if (c.num_envs < 1 || c.num_envs > 1 << 16)
    return Status::error(fmt::format("num_envs {} out of [1, 65536]", c.num_envs));
  if (c.periods_per_step < 1) return Status::error("periods_per_step must be >= 1");
  if (!(c.episode_s > 0.0) || !std::isfinite(c.episode_s))
    return Status::error("episode_s must be > 0");
  if (c.load_steps_per_episode < 0) return Status::error("load_steps_per_episode must be >= 0");
  if (!(c.start_rest_prob >= 0.0 && c.start_rest_prob <= 1.0))
    return Status::error("start_rest_prob must be in [0, 1]");
  if (c.substeps < 0) return Status::error("substeps must be >= 0 (0: the integrator's own)");
  return {};
}

ConverterEnv::ConverterEnv(const EnvConfig& env, const ObservationConfig& obs,
                           const RewardConfig& reward, const ActionSpace& actions,
                           const sim::PlantParams& nominal, const sim::PlantRanges& ranges,
                           double vref_v, std::uint64_t seed, const sim::PlatformConfig& platform)
    : env_(env),
      reward_cfg_(reward),
      actions_(actions),
      vref_v_(vref_v),
      obs_dim_(static_cast<int>(obs.features.size())),
      sim_(env.num_envs, env.fidelity, resolved_substeps(env), env.integrator),
      ranges_(ranges) {
  if (Status e = validate(env); !e.ok()) throw std::invalid_argument("env: " + e.message());
  sim_.set_period_s(nominal.period_s());
  steps_per_episode_ = std::max(1, static_cast<int>(std::lround(env.episode_s / agent_dt_s())));
  for (int i = 0; i < env.num_envs; ++i) {
    const auto lane = static_cast<std::uint64_t>(i);
    sim::PlatformConfig lane_platform = platform;
    lane_platform.seed = platform.seed + lane;
    samplers_.emplace_back(nominal, ranges, vref_v, util::env_seed(seed, lane), lane_platform);
    rngs_.emplace_back(util::env_event_seed(seed, lane));
    builders_.emplace_back(obs);
    modulators_.emplace_back(actions.config(), vref_v, agent_dt_s());
    platforms_.emplace_back(lane_platform);
  }
  meas_.resize(env.num_envs);
  draws_.resize(env.num_envs);
  load_steps_.resize(env.num_envs);
  for (auto& l : load_steps_) l.reserve(env.load_steps_per_episode);
  t_.assign(env.num_envs, 0);
  episodes_.assign(env.num_envs, 0);
  ret_.assign(env.num_envs, 0.0);
  prev_duty_.assign(env.num_envs, 0.0);
  was_up_.assign(env.num_envs, 0);
  duty_.setZero(env.num_envs);
  duty_rest_.setZero(env.num_envs);
  out_.obs.resize(obs_dim_, env.num_envs);
  out_.final_obs.resize(obs_dim_, env.num_envs);
  out_.reward.resize(env.num_envs);
  out_.terminated.assign(env.num_envs, 0);
  out_.truncated.assign(env.num_envs, 0);
}

double ConverterEnv::output_voltage_v(int i) const {
  return sim::output_voltage(draws_[i].plant, {sim_.il_a()[i], sim_.vc_v()[i]}, sim_.load_w()[i]);
}

void ConverterEnv::sample_lane(int i) {
  const sim::PlatformConfig& pf = draws_[i].platform;
  // What reaches the ADCs: a channel's anti-alias filter output where it has one.
  const sim::AdcReading x{pf.vo.filter_hz > 0.0 ? sim_.sensed_vo_v()[i] : output_voltage_v(i),
                          pf.il.filter_hz > 0.0 ? sim_.sensed_il_a()[i] : sim_.il_a()[i],
                          pf.vin.filter_hz > 0.0 ? sim_.sensed_vin_v()[i] : sim_.vin_v()[i]};
  const sim::AdcReading a = platforms_[i].read_all(x);
  meas_[i] = {t_[i] * agent_dt_s(), a.vo_v, a.il_a, a.vin_v};
}

void ConverterEnv::observe_lane(int i, float* out) {
  builders_[i].observe(meas_[i], agent_dt_s(), prev_duty_[i], out);
}

void ConverterEnv::reset_lane(int i) {
  draws_[i] = samplers_[i].sample();
  // A new noise stream each episode: lane seed + num_envs x the lane's episode count.
  draws_[i].platform.seed += static_cast<std::uint64_t>(env_.num_envs) * episodes_[i]++;
  platforms_[i] = sim::Platform(draws_[i].platform);
  sim_.set_plant(i, draws_[i].plant);
  sim_.set_load_w(i, draws_[i].p_cpl_w);
  const sim::PlatformConfig& pf = draws_[i].platform;
  sim_.set_sensor_filter(i, pf.vo.filter_tau_s(), pf.il.filter_tau_s(), pf.vin.filter_tau_s());
  std::mt19937_64& rng = rngs_[i];
  const bool rest = std::uniform_real_distribution<double>(0.0, 1.0)(rng) < env_.start_rest_prob;
  const double i_load = draws_[i].p_cpl_w / vref_v_ + vref_v_ / draws_[i].plant.load_resistance_ohm;
  if (rest)
    sim_.set_state(i, 0.0, 0.0);
  else
    sim_.set_state(i, i_load, vref_v_);
  load_steps_[i].clear();
  std::uniform_int_distribution<int> when(1, steps_per_episode_ - 1);
  for (int k = 0; k < env_.load_steps_per_episode && steps_per_episode_ > 1; ++k) {
    const sim::Range& pr = ranges_.p_cpl_w;
    const double p = pr.fixed() ? pr.lo : std::uniform_real_distribution<double>(pr.lo, pr.hi)(rng);
    load_steps_[i].push_back({when(rng), p});
  }
  std::sort(load_steps_[i].begin(), load_steps_[i].end());
  t_[i] = 0;
  ret_[i] = 0.0;
  prev_duty_[i] = rest ? 0.0 : vref_v_ / draws_[i].plant.vin_v;
  was_up_[i] = rest ? 0 : 1;
  platforms_[i].reset(prev_duty_[i]);
  sample_lane(i);
  builders_[i].reset(meas_[i]);
  modulators_[i].reset(meas_[i].vo_v);
}

void ConverterEnv::reset_all() {
  for (int i = 0; i < env_.num_envs; ++i) {
    reset_lane(i);
    observe_lane(i, out_.obs.col(i).data());
  }
}

void ConverterEnv::step(const std::vector<std::int32_t>& actions, std::vector<EpisodeEnd>* ended) {
  for (int i = 0; i < env_.num_envs; ++i) {
    Modulator& m = modulators_[i];
    const control::Measurement& meas = meas_[i];
    const int a = actions[i];
    const double commanded =
        m.finish(actions_.duty(a, m.level(meas, agent_dt_s())), meas, actions_.delegates(a));
    duty_[i] = platforms_[i].apply(commanded);
    duty_rest_[i] = platforms_[i].committed();
  }
  advance(ended);
}

void ConverterEnv::step_duty(const double* duty, std::vector<EpisodeEnd>* ended) {
  for (int i = 0; i < env_.num_envs; ++i) {
    duty_[i] = platforms_[i].apply(std::clamp(duty[i], 0.0, 1.0));
    duty_rest_[i] = platforms_[i].committed();
  }
  advance(ended);
}

void ConverterEnv::advance(std::vector<EpisodeEnd>* ended) {
  for (int k = 0; k < env_.periods_per_step; ++k) sim_.step(k == 0 ? duty_ : duty_rest_);
  for (int i = 0; i < env_.num_envs; ++i) {
    // The duty the lane's PWM now holds (commanded, quantized): under a delay the one the next
    // period applies, so prev_duty in the observation keeps the state Markov.
    const double committed = platforms_[i].committed();
    const double duty_change = std::abs(committed - prev_duty_[i]);
    prev_duty_[i] = committed;
    ++t_[i];
    for (const auto& [when, p] : load_steps_[i])
      if (when == t_[i]) sim_.set_load_w(i, p);
    const double vo = output_voltage_v(i);
    float* fin = out_.final_obs.col(i).data();
    sample_lane(i);
    observe_lane(i, fin);
    if (vo > reward_cfg_.v_low_v) was_up_[i] = 1;
    const bool bad =
        !std::isfinite(vo) || vo > reward_cfg_.v_high_v || (was_up_[i] && vo < reward_cfg_.v_low_v);
    double r =
        bad ? -reward_cfg_.termination_penalty
            : reward(reward_cfg_, vo - vref_v_) - reward_cfg_.duty_change_penalty * duty_change;
    if (!std::isfinite(r)) r = -reward_cfg_.termination_penalty;
    if (bad) {
      // Keep the stored observation finite even if the state blew up.
      for (int d = 0; d < obs_dim_; ++d)
        if (!std::isfinite(fin[d])) fin[d] = 0.0f;
    }
    out_.reward[i] = static_cast<float>(r);
    ret_[i] += r;
    out_.terminated[i] = bad ? 1 : 0;
    out_.truncated[i] = !bad && t_[i] >= steps_per_episode_ ? 1 : 0;
    if (out_.terminated[i] || out_.truncated[i]) {
      if (ended) ended->push_back({i, ret_[i], t_[i], bad});
      reset_lane(i);
      observe_lane(i, out_.obs.col(i).data());
    } else {
      out_.obs.col(i) = out_.final_obs.col(i);
    }
  }
}

}  // namespace buckrl::rl
