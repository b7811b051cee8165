#include "config/run_config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>

#include "config/loaders.hpp"
#include "config/overrides.hpp"
#include "config/toml_reader.hpp"
#include "util/fnv1a.hpp"

namespace buckrl::config {

namespace {

std::uint64_t count(TableReader& t, const char* key, std::uint64_t fallback) {
  const std::int64_t v = t.integer(key, static_cast<std::int64_t>(fallback));
  if (v < 0) t.fail(key, "must be >= 0");
  return static_cast<std::uint64_t>(v);
}

int small_int(TableReader& t, const char* key, int fallback) {
  const std::int64_t v = t.integer(key, fallback);
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
    t.fail(key, "out of range");
  return static_cast<int>(v);
}

void read_env(TableReader& t, rl::EnvConfig& e) {
  e.num_envs = small_int(t, "num_envs", e.num_envs);
  e.periods_per_step = small_int(t, "periods_per_step", e.periods_per_step);
  e.episode_s = t.number("episode_s", e.episode_s);
  e.load_steps_per_episode = small_int(t, "load_steps_per_episode", e.load_steps_per_episode);
  e.start_rest_prob = t.number("start_rest_prob", e.start_rest_prob);
  const std::string f = t.string("model", std::string(sim::to_string(e.fidelity)));
  if (!sim::parse_fidelity(f, e.fidelity)) t.fail("model", "expected \"switched\" or \"averaged\"");
  e.substeps = small_int(t, "substeps", e.substeps);
  t.refuse(rl::validate(e));
  t.finish();
}

void read_observation(TableReader& t, rl::ObservationConfig& o, double vref_v) {
  std::vector<std::string> names;
  for (auto f : o.features) names.push_back(rl::to_string(f));
  names = t.string_list("features", names);
  o.features.clear();
  for (const auto& n : names) {
    rl::Feature f;
    if (!rl::parse_feature(n, f))
      t.fail("features", fmt::format("unknown feature \"{}\" (known: vo, vo_delay, dvo_dt, e, "
                                     "e_delay, de_dt, il, e_integral, prev_duty)",
                                     n));
    o.features.push_back(f);
  }
  o.vref_v = vref_v;
  o.vo_scale_v = t.number("vo_scale_v", o.vo_scale_v);
  o.e_scale_v = t.number("e_scale_v", o.e_scale_v);
  o.e_clip = t.number("e_clip", o.e_clip);
  o.dvdt_scale_v_per_s = t.number("dvdt_scale_v_per_s", o.dvdt_scale_v_per_s);
  o.il_scale_a = t.number("il_scale_a", o.il_scale_a);
  o.e_int_scale_v_s = t.number("e_int_scale_v_s", o.e_int_scale_v_s);
  t.refuse(rl::validate(o));
  t.finish();
}

const std::pair<rl::ActionConfig::Signal, const char*> kSignalNames[] = {
    {rl::ActionConfig::Signal::kConstant, "constant"},
    {rl::ActionConfig::Signal::kFeedback, "feedback"},
    {rl::ActionConfig::Signal::kCascade, "cascade"}};

const char* signal_name(rl::ActionConfig::Signal s) {
  for (const auto& [v, n] : kSignalNames)
    if (v == s) return n;
  return "?";
}

bool parse_signal(const std::string& name, rl::ActionConfig::Signal& out) {
  for (const auto& [v, n] : kSignalNames)
    if (name == n) {
      out = v;
      return true;
    }
  return false;
}

void read_actions(TableReader& t, rl::ActionConfig& a) {
  const std::string mode =
      t.string("mode", a.mode == rl::ActionConfig::Mode::kDuty ? "duty" : "carrier");
  if (mode == "duty") {
    if (a.mode != rl::ActionConfig::Mode::kDuty) a = rl::ActionConfig::authors_duties();
  } else if (mode == "carrier") {
    if (a.mode != rl::ActionConfig::Mode::kCarrier) a = rl::ActionConfig::paper_carrier();
  } else {
    t.fail("mode", "expected \"carrier\" or \"duty\"");
  }
  if (a.mode == rl::ActionConfig::Mode::kDuty) {
    a.duties = t.number_list("duties", a.duties);
  } else {
    a.xi = t.number_list("xi", a.xi);
    a.zeta = t.number_list("zeta", a.zeta);
    a.modulation = t.number("modulation", a.modulation);
    const std::string signal = t.string("signal", signal_name(a.signal));
    if (!parse_signal(signal, a.signal))
      t.fail("signal", "expected \"constant\", \"feedback\" or \"cascade\"");
    a.cascade.kvp = t.number("cascade_kvp", a.cascade.kvp);
    a.cascade.kvi = t.number("cascade_kvi", a.cascade.kvi);
    a.cascade.kcp = t.number("cascade_kcp", a.cascade.kcp);
    a.cascade.kci = t.number("cascade_kci", a.cascade.kci);
    a.cascade.current_max_a = t.number("cascade_current_max_a", a.cascade.current_max_a);
    a.law_band_v = t.number("law_band_v", a.law_band_v);
    a.law_at_startup = t.boolean("law_at_startup", a.law_at_startup);
    a.law_settle_s = t.number("law_settle_s", a.law_settle_s);
    a.cascade_capacitance_f = t.number("cascade_capacitance_f", a.cascade_capacitance_f);
    a.override_toward_vref = t.boolean("override_toward_vref", a.override_toward_vref);
    a.kp_per_v = t.number("kp_per_v", a.kp_per_v);
    a.kd_s_per_v = t.number("kd_s_per_v", a.kd_s_per_v);
    a.ki_per_v_s = t.number("ki_per_v_s", a.ki_per_v_s);
    a.integral_band_v = t.number("integral_band_v", a.integral_band_v);
    a.integral_limit = t.number("integral_limit", a.integral_limit);
  }
  a.current_limit_a = t.number("current_limit_a", a.current_limit_a);
  t.refuse(rl::validate(a));
  t.finish();
}

void read_reward(TableReader& t, rl::RewardConfig& r) {
  r.alpha = t.number("alpha", r.alpha);
  r.beta = t.number("beta", r.beta);
  r.eps_v = t.number("eps_v", r.eps_v);
  r.e_floor_v = t.number("e_floor_v", r.e_floor_v);
  r.v_low_v = t.number("v_low_v", r.v_low_v);
  r.v_high_v = t.number("v_high_v", r.v_high_v);
  r.termination_penalty = t.number("termination_penalty", r.termination_penalty);
  r.duty_change_penalty = t.number("duty_change_penalty", r.duty_change_penalty);
  t.refuse(rl::validate(r));
  t.finish();
}

void read_network(TableReader& t, NetworkConfig& n) {
  const std::string kind = t.string("kind", n.kind == rl::CriticKind::kMlp ? "mlp" : "paper");
  if (kind == "paper")
    n.kind = rl::CriticKind::kPaper;
  else if (kind == "mlp")
    n.kind = rl::CriticKind::kMlp;
  else
    t.fail("kind", "expected \"paper\" or \"mlp\"");
  std::vector<double> fallback;
  if (!t.has("hidden"))
    n.hidden = n.kind == rl::CriticKind::kMlp ? std::vector<int>{64, 64} : std::vector<int>{4, 8};
  for (int h : n.hidden) fallback.push_back(h);
  n.hidden.clear();
  for (double h : t.number_list("hidden", fallback)) {
    if (h != std::floor(h) || h < 1 || h > 4096)
      t.fail("hidden", "widths must be integers in [1, 4096]");
    n.hidden.push_back(static_cast<int>(h));
  }
  if (n.kind == rl::CriticKind::kPaper && n.hidden.size() != 2)
    t.fail("hidden", "the paper critic takes [M, N] (its action path has P = N units)");
  t.finish();
}

void read_dqn(TableReader& t, rl::DqnConfig& d) {
  d.lr = t.number("lr", d.lr);
  d.gamma = t.number("gamma", d.gamma);
  d.n_step = small_int(t, "n_step", d.n_step);
  d.double_dqn = t.boolean("double_dqn", d.double_dqn);
  const std::string loss = t.string("loss", d.loss == rl::DqnConfig::Loss::kMse ? "mse" : "huber");
  if (loss == "huber")
    d.loss = rl::DqnConfig::Loss::kHuber;
  else if (loss == "mse")
    d.loss = rl::DqnConfig::Loss::kMse;
  else
    t.fail("loss", "expected \"huber\" or \"mse\"");
  d.huber_delta = t.number("huber_delta", d.huber_delta);
  d.grad_clip_norm = t.number("grad_clip_norm", d.grad_clip_norm);
  d.target_update_every = small_int(t, "target_update_every", d.target_update_every);
  d.tau = t.number("tau", d.tau);
  t.refuse(rl::validate(d));
  t.finish();
}

void read_replay(TableReader& t, rl::ReplayConfig& r) {
  r.capacity = count(t, "capacity", r.capacity);
  if (r.capacity > 100'000'000) t.fail("capacity", "at most 1e8");
  r.prioritized = t.boolean("prioritized", r.prioritized);
  r.alpha = t.number("alpha", r.alpha);
  r.beta0 = t.number("beta0", r.beta0);
  r.beta_steps = count(t, "beta_steps", r.beta_steps);
  r.priority_eps = t.number("priority_eps", r.priority_eps);
  t.refuse(rl::validate(r));
  t.finish();
}

void read_train(TableReader& t, TrainConfig& c) {
  c.total_env_steps = count(t, "total_env_steps", c.total_env_steps);
  c.time_limit_s = t.number("time_limit_s", c.time_limit_s);
  if (!(c.time_limit_s >= 0.0)) t.fail("time_limit_s", "must be >= 0");
  c.min_replay = count(t, "min_replay", c.min_replay);
  c.batch_size = small_int(t, "batch_size", c.batch_size);
  if (c.batch_size < 1 || c.batch_size > 65536) t.fail("batch_size", "must be in [1, 65536]");
  c.updates_per_insert = t.number("updates_per_insert", c.updates_per_insert);
  if (!(c.updates_per_insert > 0.0) || c.updates_per_insert > 64)
    t.fail("updates_per_insert", "must be in (0, 64]");
  c.epsilon_start = t.number("epsilon_start", c.epsilon_start);
  c.epsilon_end = t.number("epsilon_end", c.epsilon_end);
  for (auto [k, v] : {std::pair{"epsilon_start", c.epsilon_start}, {"epsilon_end", c.epsilon_end}})
    if (!(v >= 0.0 && v <= 1.0)) t.fail(k, "must be in [0, 1]");
  c.epsilon_decay_steps = count(t, "epsilon_decay_steps", c.epsilon_decay_steps);
  c.log_every_steps = count(t, "log_every_steps", c.log_every_steps);
  if (c.log_every_steps == 0) t.fail("log_every_steps", "must be > 0");
  c.checkpoint_every_updates = count(t, "checkpoint_every_updates", c.checkpoint_every_updates);
  c.checkpoint_replay = t.boolean("checkpoint_replay", c.checkpoint_replay);
  c.validate_every_updates = count(t, "validate_every_updates", c.validate_every_updates);
  c.validation_scenarios = t.string_list("validation_scenarios", c.validation_scenarios);
  t.finish();
}

}  // namespace

RunConfig load_run_config(const std::string& path) { return load_run_config(path, {}); }

RunConfig load_run_config(const std::string& path_in, const std::vector<std::string>& sets) {
  const std::string path = path_in.empty() ? default_config_path() : path_in;
  if (!std::filesystem::exists(path)) throw ConfigError(path + ": no such file");
  toml::table doc = parse_file(path);
  for (const auto& kv : sets) apply_override(doc, kv);
  return parse_run_config(doc, path);
}

RunConfig parse_run_config(const toml::table& doc, const std::string& path) {
  TableReader root(doc, path, "");
  RunConfig c;
  c.file = path;
  TableReader run = root.table("run");
  c.seed = count(run, "seed", c.seed);
  c.vref_v = run.number("vref_v", c.vref_v);
  if (!(c.vref_v > 0.0) || !std::isfinite(c.vref_v)) run.fail("vref_v", "must be > 0");
  c.p_cpl_w = run.number("p_cpl_w", c.p_cpl_w);
  if (!(c.p_cpl_w >= 0.0) || !std::isfinite(c.p_cpl_w)) run.fail("p_cpl_w", "must be >= 0");
  run.finish();
  TableReader plant = root.table("plant");
  c.plant = read_plant(plant, sim::PlantParams{});
  if (c.plant.vin_v <= c.vref_v) plant.fail("vin_v", "must exceed run.vref_v for a buck");
  TableReader randomize = root.table("randomize");
  c.randomize = read_ranges(randomize, c.plant, c.p_cpl_w);
  TableReader env = root.table("env");
  read_env(env, c.env);
  TableReader obs = root.table("observation");
  read_observation(obs, c.observation, c.vref_v);
  TableReader actions = root.table("actions");
  read_actions(actions, c.actions);
  TableReader reward = root.table("reward");
  read_reward(reward, c.reward);
  TableReader network = root.table("network");
  read_network(network, c.network);
  TableReader dqn = root.table("dqn");
  read_dqn(dqn, c.dqn);
  TableReader replay = root.table("replay");
  read_replay(replay, c.replay);
  TableReader train = root.table("train");
  read_train(train, c.train);
  root.finish();
  if (auto e = architecture(c).validate(); !e.empty()) root.fail("network", e);
  return c;
}

rl::Architecture architecture(const RunConfig& c) {
  rl::Architecture a;
  a.kind = c.network.kind;
  a.obs_dim = static_cast<int>(c.observation.features.size());
  const rl::ActionSpace space(c.actions);
  a.num_actions = space.size();
  a.action_dim = space.feature_dim();
  a.hidden = c.network.hidden;
  return a;
}

std::uint64_t mdp_fingerprint(const RunConfig& c) {
  const toml::table all = toml::parse(to_toml(c));
  toml::table mdp;
  for (const char* section : {"observation", "actions", "reward"})
    mdp.insert(section, *all[section].as_table());
  mdp.insert("vref_v", c.vref_v);
  mdp.insert("periods_per_step", c.env.periods_per_step);
  mdp.insert("switching_frequency_hz", c.plant.switching_frequency_hz);
  std::ostringstream text;
  text << mdp;
  const std::string t = text.str();
  return util::fnv1a64(t.data(), t.size());
}

namespace {
toml::array to_array(const std::vector<double>& v) {
  toml::array a;
  for (double x : v) a.push_back(x);
  return a;
}
toml::array range_array(const sim::Range& r) { return toml::array{r.lo, r.hi}; }
toml::array strings(const std::vector<std::string>& v) {
  toml::array a;
  for (const auto& x : v) a.push_back(x);
  return a;
}
}  // namespace

std::string to_toml(const RunConfig& c) {
  toml::table t;
  t.insert("run", toml::table{{"seed", static_cast<std::int64_t>(c.seed)},
                              {"vref_v", c.vref_v},
                              {"p_cpl_w", c.p_cpl_w}});
  toml::table plant{
      {"vin_v", c.plant.vin_v},
      {"inductance_h", c.plant.inductance_h},
      {"capacitance_f", c.plant.capacitance_f},
      {"load_resistance_ohm",
       std::isfinite(c.plant.load_resistance_ohm) ? c.plant.load_resistance_ohm : 0.0},
      {"inductor_resistance_ohm", c.plant.inductor_resistance_ohm},
      {"cpl_vmin_v", c.plant.cpl_vmin_v},
      {"switching_frequency_hz", c.plant.switching_frequency_hz},
      {"topology", c.plant.topology == sim::Topology::kDiode ? "diode" : "synchronous"}};
  t.insert("plant", plant);
  toml::table rnd{{"vin_v", range_array(c.randomize.vin_v)},
                  {"inductance_h", range_array(c.randomize.inductance_h)},
                  {"capacitance_f", range_array(c.randomize.capacitance_f)},
                  {"p_cpl_w", range_array(c.randomize.p_cpl_w)},
                  {"max_steady_duty", c.randomize.max_steady_duty}};
  if (c.randomize.resistive_load)
    rnd.insert("load_resistance_ohm", range_array(c.randomize.load_resistance_ohm));
  t.insert("randomize", rnd);
  t.insert("env", toml::table{{"num_envs", c.env.num_envs},
                              {"periods_per_step", c.env.periods_per_step},
                              {"episode_s", c.env.episode_s},
                              {"load_steps_per_episode", c.env.load_steps_per_episode},
                              {"start_rest_prob", c.env.start_rest_prob},
                              {"model", std::string(sim::to_string(c.env.fidelity))},
                              {"substeps", c.env.substeps}});
  toml::array feats;
  for (auto f : c.observation.features) feats.push_back(rl::to_string(f));
  t.insert("observation", toml::table{{"features", feats},
                                      {"vo_scale_v", c.observation.vo_scale_v},
                                      {"e_scale_v", c.observation.e_scale_v},
                                      {"e_clip", c.observation.e_clip},
                                      {"dvdt_scale_v_per_s", c.observation.dvdt_scale_v_per_s},
                                      {"il_scale_a", c.observation.il_scale_a},
                                      {"e_int_scale_v_s", c.observation.e_int_scale_v_s}});
  if (c.actions.mode == rl::ActionConfig::Mode::kDuty)
    t.insert("actions", toml::table{{"mode", "duty"},
                                    {"duties", to_array(c.actions.duties)},
                                    {"current_limit_a", c.actions.current_limit_a}});
  else
    t.insert("actions", toml::table{{"mode", "carrier"},
                                    {"xi", to_array(c.actions.xi)},
                                    {"zeta", to_array(c.actions.zeta)},
                                    {"modulation", c.actions.modulation},
                                    {"signal", signal_name(c.actions.signal)},
                                    {"kp_per_v", c.actions.kp_per_v},
                                    {"kd_s_per_v", c.actions.kd_s_per_v},
                                    {"ki_per_v_s", c.actions.ki_per_v_s},
                                    {"integral_band_v", c.actions.integral_band_v},
                                    {"integral_limit", c.actions.integral_limit},
                                    {"current_limit_a", c.actions.current_limit_a}});
  // The cascade keys only where they mean something: earlier configs keep their fingerprint.
  if (c.actions.mode == rl::ActionConfig::Mode::kCarrier &&
      c.actions.signal == rl::ActionConfig::Signal::kCascade) {
    toml::table& a = *t["actions"].as_table();
    a.insert("cascade_kvp", c.actions.cascade.kvp);
    a.insert("cascade_kvi", c.actions.cascade.kvi);
    a.insert("cascade_kcp", c.actions.cascade.kcp);
    a.insert("cascade_kci", c.actions.cascade.kci);
    a.insert("cascade_current_max_a", c.actions.cascade.current_max_a);
    a.insert("law_band_v", c.actions.law_band_v);
    a.insert("law_at_startup", c.actions.law_at_startup);
    // Only where set: configs from before the key keep their fingerprint.
    if (c.actions.law_settle_s != 0.0) a.insert("law_settle_s", c.actions.law_settle_s);
    if (c.actions.cascade_capacitance_f != 0.0)
      a.insert("cascade_capacitance_f", c.actions.cascade_capacitance_f);
    if (c.actions.override_toward_vref) a.insert("override_toward_vref", true);
  }
  t.insert("reward", toml::table{{"alpha", c.reward.alpha},
                                 {"beta", c.reward.beta},
                                 {"eps_v", c.reward.eps_v},
                                 {"e_floor_v", c.reward.e_floor_v},
                                 {"v_low_v", c.reward.v_low_v},
                                 {"v_high_v", c.reward.v_high_v},
                                 {"termination_penalty", c.reward.termination_penalty},
                                 {"duty_change_penalty", c.reward.duty_change_penalty}});
  toml::array hidden;
  for (int h : c.network.hidden) hidden.push_back(h);
  t.insert("network",
           toml::table{{"kind", c.network.kind == rl::CriticKind::kMlp ? "mlp" : "paper"},
                       {"hidden", hidden}});
  t.insert("dqn", toml::table{{"lr", c.dqn.lr},
                              {"gamma", c.dqn.gamma},
                              {"n_step", c.dqn.n_step},
                              {"double_dqn", c.dqn.double_dqn},
                              {"loss", c.dqn.loss == rl::DqnConfig::Loss::kMse ? "mse" : "huber"},
                              {"huber_delta", c.dqn.huber_delta},
                              {"grad_clip_norm", c.dqn.grad_clip_norm},
                              {"target_update_every", c.dqn.target_update_every},
                              {"tau", c.dqn.tau}});
  t.insert("replay", toml::table{{"capacity", static_cast<std::int64_t>(c.replay.capacity)},
                                 {"prioritized", c.replay.prioritized},
                                 {"alpha", c.replay.alpha},
                                 {"beta0", c.replay.beta0},
                                 {"beta_steps", static_cast<std::int64_t>(c.replay.beta_steps)},
                                 {"priority_eps", c.replay.priority_eps}});
  t.insert(
      "train",
      toml::table{
          {"total_env_steps", static_cast<std::int64_t>(c.train.total_env_steps)},
          {"time_limit_s", c.train.time_limit_s},
          {"min_replay", static_cast<std::int64_t>(c.train.min_replay)},
          {"batch_size", c.train.batch_size},
          {"updates_per_insert", c.train.updates_per_insert},
          {"epsilon_start", c.train.epsilon_start},
          {"epsilon_end", c.train.epsilon_end},
          {"epsilon_decay_steps", static_cast<std::int64_t>(c.train.epsilon_decay_steps)},
          {"log_every_steps", static_cast<std::int64_t>(c.train.log_every_steps)},
          {"checkpoint_every_updates", static_cast<std::int64_t>(c.train.checkpoint_every_updates)},
          {"checkpoint_replay", c.train.checkpoint_replay},
          {"validate_every_updates", static_cast<std::int64_t>(c.train.validate_every_updates)},
          {"validation_scenarios", strings(c.train.validation_scenarios)}});
  std::ostringstream os;
  os << "# resolved buckrl run configuration (every key, defaults filled in)\n" << t << "\n";
  return os.str();
}

}  // namespace buckrl::config
