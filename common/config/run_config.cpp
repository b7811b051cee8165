#include "config/run_config.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>

#include "config/loaders.hpp"
#include "config/overrides.hpp"
#include "config/schema.hpp"
#include "config/toml_reader.hpp"
#include "util/enum_names.hpp"
#include "util/fnv1a.hpp"

namespace buckrl::config {

namespace {

bool carrier(const rl::ActionConfig& a) { return a.mode == rl::ActionConfig::Mode::kCarrier; }
bool duty(const rl::ActionConfig& a) { return a.mode == rl::ActionConfig::Mode::kDuty; }
bool cascade(const rl::ActionConfig& a) {
  return carrier(a) && a.signal == rl::ActionConfig::Signal::kCascade;
}

using Run = RunConfig;
// vref_v and p_cpl_w also shape the plant and the observation: read before those sections.
const Key<Run> kRunKeys[] = {
    {.name = "seed", .member = &Run::seed, .doc = "every random stream derives from it"},
    {.name = "vref_v",
     .member = &Run::vref_v,
     .unit = "V",
     .lo = 0,
     .hi = 1e5,
     .lo_open = true,
     .doc = "output voltage reference"},
    {.name = "p_cpl_w",
     .member = &Run::p_cpl_w,
     .unit = "W",
     .lo = 0,
     .hi = 1e7,
     .doc = "nominal CPL power"},
};

using Env = rl::EnvConfig;
// The upper bounds keep one environment step's work bounded.
const Key<Env> kEnvKeys[] = {
    {.name = "num_envs",
     .member = &Env::num_envs,
     .lo = 1,
     .hi = 65536,
     .doc = "environments (lanes) per process"},
    {.name = "periods_per_step",
     .member = &Env::periods_per_step,
     .lo = 1,
     .hi = 1000,
     .doc = "switching periods per agent step"},
    {.name = "episode_s",
     .member = &Env::episode_s,
     .unit = "s",
     .lo = 0,
     .hi = 60,
     .lo_open = true,
     .doc = "episode time limit (a truncation)"},
    {.name = "load_steps_per_episode",
     .member = &Env::load_steps_per_episode,
     .lo = 0,
     .hi = 1000,
     .doc = "CPL steps at random times per episode"},
    {.name = "start_rest_prob",
     .member = &Env::start_rest_prob,
     .lo = 0,
     .hi = 1,
     .doc = "chance an episode starts from 0 V"},
    {.name = "model",
     .member = enum_member<Env, &Env::fidelity, sim::kFidelityNames>(),
     .doc = "plant model"},
    {.name = "substeps",
     .member = &Env::substeps,
     .lo = 0,
     .hi = 1000,
     .doc = "integration steps per switch interval; 0 (the default): the integrator's own, rk4 2, "
            "taylor5 1 (more accurate than rk4's 2)"},
    {.name = "integrator",
     .member = enum_member<Env, &Env::integrator, sim::kBatchedIntegratorNames>(),
     .doc = "the training kernel's integrator: rk4 or taylor5 (sim::BatchedBuck)"},
};

using Obs = rl::ObservationConfig;
// features is read by hand (a list of names); vref_v comes from [run].
const Key<Obs> kObservationKeys[] = {
    {.name = "vo_scale_v", .member = &Obs::vo_scale_v, .unit = "V", .lo = 0, .lo_open = true},
    {.name = "e_scale_v", .member = &Obs::e_scale_v, .unit = "V", .lo = 0, .lo_open = true},
    {.name = "e_clip",
     .member = &Obs::e_clip,
     .lo = 0,
     .lo_open = true,
     .doc = "clip of the scaled error and its integral"},
    {.name = "dvdt_scale_v_per_s",
     .member = &Obs::dvdt_scale_v_per_s,
     .unit = "V/s",
     .lo = 0,
     .lo_open = true},
    {.name = "il_scale_a", .member = &Obs::il_scale_a, .unit = "A", .lo = 0, .lo_open = true},
    {.name = "e_int_scale_v_s",
     .member = &Obs::e_int_scale_v_s,
     .unit = "V s",
     .lo = 0,
     .lo_open = true},
};

using A = rl::ActionConfig;
using W = Key<A>::Write;
// mode is read by hand first (it picks the defaults of the other keys); the cascade law's gains
// are pi_keys() under "cascade_". Keys written only where set keep older fingerprints.
const Key<A> kActionKeys[] = {
    {.name = "duties",
     .member = &A::duties,
     .lo = 0,
     .hi = 1,
     .applies = duty,
     .doc = "duty levels (duty mode)"},
    {.name = "xi", .member = &A::xi, .applies = carrier, .doc = "carrier levels"},
    {.name = "zeta",
     .member = &A::zeta,
     .lo = 0,
     .lo_open = true,
     .applies = carrier,
     .doc = "carrier amplitudes"},
    {.name = "modulation",
     .member = &A::modulation,
     .applies = carrier,
     .doc = "modulating level m (constant part)"},
    {.name = "signal",
     .member = enum_member<A, &A::signal, rl::kSignalNames>(),
     .applies = carrier,
     .doc = "what m is"},
    {.name = "kp_per_v", .member = &A::kp_per_v, .unit = "1/V", .lo = 0, .applies = carrier},
    {.name = "kd_s_per_v", .member = &A::kd_s_per_v, .unit = "s/V", .lo = 0, .applies = carrier},
    {.name = "ki_per_v_s",
     .member = &A::ki_per_v_s,
     .unit = "1/(V s)",
     .lo = 0,
     .applies = carrier},
    {.name = "integral_band_v",
     .member = &A::integral_band_v,
     .unit = "V",
     .lo = 0,
     .lo_open = true,
     .applies = carrier},
    {.name = "integral_limit", .member = &A::integral_limit, .lo = 0, .applies = carrier},
    {.name = "law_band_v",
     .member = &A::law_band_v,
     .unit = "V",
     .lo = 0,
     .applies = carrier,
     .written = cascade,
     .doc = "inside it every action is the law (0 = off)"},
    {.name = "law_at_startup",
     .member = &A::law_at_startup,
     .applies = carrier,
     .written = cascade,
     .doc = "the law holds the start-up"},
    {.name = "law_settle_s",
     .member = &A::law_settle_s,
     .unit = "s",
     .lo = 0,
     .write = W::kIfSet,
     .applies = carrier,
     .written = cascade,
     .doc = "time inside the band before the policy may act"},
    {.name = "cascade_capacitance_f",
     .member = &A::cascade_capacitance_f,
     .unit = "F",
     .lo = 0,
     .write = W::kIfSet,
     .applies = carrier,
     .written = cascade,
     .doc = "C for the load-current estimate at hand-back"},
    {.name = "override_toward_vref",
     .member = &A::override_toward_vref,
     .write = W::kIfSet,
     .applies = carrier,
     .written = cascade,
     .doc = "full on only below Vref, off only above"},
    {.name = "override_once_per_excursion",
     .member = &A::override_once_per_excursion,
     .write = W::kIfSet,
     .applies = carrier,
     .written = cascade,
     .doc = "no override after the law ran, until back in the band"},
    {.name = "toc_action",
     .member = &A::toc_action,
     .write = W::kIfSet,
     .applies = carrier,
     .written = cascade,
     .doc = "one more action: toc takes the excursion (model: toc_*)"},
    {.name = "toc_take_back",
     .member = &A::toc_take_back,
     .write = W::kIfSet,
     .applies = carrier,
     .written = cascade,
     .doc = "another action ends toc's excursion at once"},
    {.name = "current_limit_a",
     .member = &A::current_limit_a,
     .unit = "A",
     .lo = 0,
     .doc = "pulse skipping at this iL (0 = none)"},
};
constexpr std::size_t kCascadePiKeys = 6;  // kvp, kvi, kcp, kci, current_max_a, soft_start_s

using R = rl::RewardConfig;
const Key<R> kRewardKeys[] = {
    {.name = "alpha", .member = &R::alpha, .lo = 0, .doc = "eq. 12"},
    {.name = "beta", .member = &R::beta, .lo = 0, .doc = "eq. 12"},
    {.name = "eps_v",
     .member = &R::eps_v,
     .unit = "V",
     .lo = 0,
     .lo_open = true,
     .doc = "eq. 12 tolerance"},
    {.name = "e_floor_v",
     .member = &R::e_floor_v,
     .unit = "V",
     .lo = 0,
     .lo_open = true,
     .doc = "floor of |e| in beta/|e|"},
    {.name = "v_low_v", .member = &R::v_low_v, .unit = "V", .doc = "terminate below"},
    {.name = "v_high_v", .member = &R::v_high_v, .unit = "V", .doc = "terminate above"},
    {.name = "termination_penalty", .member = &R::termination_penalty, .lo = 0},
    {.name = "duty_change_penalty",
     .member = &R::duty_change_penalty,
     .lo = 0,
     .doc = "times |d_t - d_t-1| per step"},
};

using N = NetworkConfig;
// hidden's default depends on kind: read by hand after it.
const Key<N> kNetworkKeys[] = {
    {.name = "kind",
     .member = enum_member<N, &N::kind, rl::kCriticKindNames>(),
     .doc = "Q(s,a) of the paper, or a multi-output MLP"},
};

using D = rl::DqnConfig;
const Key<D> kDqnKeys[] = {
    {.name = "lr", .member = &D::lr, .lo = 0, .hi = 1, .lo_open = true, .doc = "Adam step"},
    {.name = "gamma", .member = &D::gamma, .lo = 0, .hi = 1, .hi_open = true},
    {.name = "n_step", .member = &D::n_step, .lo = 1, .hi = 64},
    {.name = "double_dqn", .member = &D::double_dqn},
    {.name = "loss", .member = enum_member<D, &D::loss, rl::kLossNames>()},
    {.name = "huber_delta", .member = &D::huber_delta, .lo = 0, .lo_open = true},
    {.name = "grad_clip_norm", .member = &D::grad_clip_norm, .lo = 0, .doc = "0 = off"},
    {.name = "target_update_every",
     .member = &D::target_update_every,
     .lo = 0,
     .doc = "hard copy every K updates; 0 = Polyak"},
    {.name = "tau", .member = &D::tau, .lo = 0, .hi = 1, .doc = "Polyak step"},
};

using Rp = rl::ReplayConfig;
const Key<Rp> kReplayKeys[] = {
    {.name = "capacity", .member = &Rp::capacity, .lo = 1, .hi = 1e8, .doc = "transitions"},
    {.name = "prioritized", .member = &Rp::prioritized},
    {.name = "alpha", .member = &Rp::alpha, .lo = 0, .hi = 1, .doc = "priority exponent"},
    {.name = "beta0",
     .member = &Rp::beta0,
     .lo = 0,
     .hi = 1,
     .doc = "importance exponent at the start"},
    {.name = "beta_steps", .member = &Rp::beta_steps, .doc = "updates from beta0 to 1"},
    {.name = "priority_eps", .member = &Rp::priority_eps, .lo = 0, .lo_open = true},
};

using T = TrainConfig;
const Key<T> kTrainKeys[] = {
    {.name = "total_env_steps", .member = &T::total_env_steps, .doc = "agent steps, all lanes"},
    {.name = "time_limit_s",
     .member = &T::time_limit_s,
     .unit = "s",
     .lo = 0,
     .doc = "wall-clock stop; 0 = none"},
    {.name = "min_replay", .member = &T::min_replay, .doc = "transitions before the first update"},
    {.name = "batch_size", .member = &T::batch_size, .lo = 1, .hi = 65536},
    {.name = "updates_per_insert",
     .member = &T::updates_per_insert,
     .lo = 0,
     .hi = 64,
     .lo_open = true,
     .doc = "the rate limiter"},
    {.name = "epsilon_start", .member = &T::epsilon_start, .lo = 0, .hi = 1},
    {.name = "epsilon_end", .member = &T::epsilon_end, .lo = 0, .hi = 1},
    {.name = "epsilon_decay_steps", .member = &T::epsilon_decay_steps},
    {.name = "log_every_steps", .member = &T::log_every_steps, .lo = 1},
    {.name = "checkpoint_every_updates",
     .member = &T::checkpoint_every_updates,
     .doc = "0 = only at the end"},
    {.name = "checkpoint_replay", .member = &T::checkpoint_replay},
    {.name = "weights_every_s",
     .member = &T::weights_every_s,
     .lo = 0.0,
     .hi = 3600.0,
     .doc = "weights.ckpt, no replay; 0 = off"},
    {.name = "validate_every_updates", .member = &T::validate_every_updates, .doc = "0 = off"},
    {.name = "validation_scenarios", .member = &T::validation_scenarios},
    {.name = "strongest_baseline",
     .member = &T::strongest_baseline,
     .doc = "the controller validation scores losses against"},
    {.name = "validation_noise_seeds",
     .member = &T::validation_noise_seeds,
     .lo = 1,
     .hi = 16,
     // Written when not 1: earlier resolved configs keep their text.
     .written = [](const T& t) { return t.validation_noise_seeds != 1; },
     .doc = "noise streams per validation scenario"},
};

template <class S, std::size_t K>
void read_section(TableReader& t, S& s, const Key<S> (&keys)[K]) {
  read_keys(t, s, std::span<const Key<S>>(keys));
}

void read_observation(TableReader& t, rl::ObservationConfig& o, double vref_v) {
  std::vector<std::string> names;
  for (auto f : o.features) names.emplace_back(rl::to_string(f));
  o.features.clear();
  for (const auto& n : t.string_list("features", names)) {
    rl::Feature f;
    if (!util::parse_name(rl::kFeatureNames, n, f))
      t.fail("features", fmt::format("unknown feature \"{}\" (known: {})", n,
                                     util::quoted_names(rl::kFeatureNames)));
    o.features.push_back(f);
  }
  o.vref_v = vref_v;
  read_section(t, o, kObservationKeys);
}

void read_actions(TableReader& t, rl::ActionConfig& a) {
  rl::ActionConfig::Mode mode = a.mode;
  const std::string name = t.string("mode", std::string(util::name_of(rl::kActionModeNames, mode)));
  if (!util::parse_name(rl::kActionModeNames, name, mode))
    t.fail("mode",
           fmt::format("expected {}, got \"{}\"", util::quoted_names(rl::kActionModeNames), name));
  if (mode != a.mode)
    a = mode == rl::ActionConfig::Mode::kDuty ? rl::ActionConfig::authors_duties()
                                              : rl::ActionConfig::paper_carrier();
  read_section(t, a, kActionKeys);
  if (!carrier(a)) return;
  read_keys(t, a.cascade, pi_keys().first(kCascadePiKeys), "cascade_");
  read_keys(t, a.toc, toc_keys(), "toc_");
}

void read_network(TableReader& t, NetworkConfig& n) {
  read_section(t, n, kNetworkKeys);
  if (!t.has("hidden"))
    n.hidden = n.kind == rl::CriticKind::kMlp ? std::vector<int>{64, 64} : std::vector<int>{4, 8};
  std::vector<double> fallback(n.hidden.begin(), n.hidden.end());
  n.hidden.clear();
  for (double h : t.number_list("hidden", fallback)) {
    if (h != std::floor(h) || h < 1 || h > 4096)
      t.fail("hidden", "widths must be integers in [1, 4096]");
    n.hidden.push_back(static_cast<int>(h));
  }
  if (n.kind == rl::CriticKind::kPaper && n.hidden.size() != 2)
    t.fail("hidden", "the paper critic takes [M, N] (its action path has P = N units)");
}

}  // namespace

RunConfig load_run_config(const std::string& path) { return load_run_config(path, {}); }

RunConfig load_run_config(const std::string& path_in, const std::vector<std::string>& sets) {
  const std::string path = path_in.empty() ? default_config_path() : path_in;
  if (!std::filesystem::exists(path)) throw ConfigError(path + ": no such file");
  toml::table doc = parse_file(path);
  // An empty file would train the built-in defaults, not deploy/configs/default.toml's MDP.
  if (doc.empty())
    throw ConfigError(
        fmt::format("{}: empty config (no keys); start from {} (every key: buckrl config keys)",
                    path, default_config_path()));
  for (const auto& kv : sets) apply_override(doc, kv);
  return parse_run_config(doc, path);
}

RunConfig parse_run_config(const toml::table& doc, const std::string& path) {
  TableReader root(doc, path, "");
  RunConfig c;
  c.file = path;
  // Each section: its keys, then the component's own invariants, then no unknown key.
  auto section = [&](const char* name, auto&& read, auto&& invariants) {
    TableReader t = root.table(name);
    read(t);
    t.refuse(invariants());
    t.finish();
  };
  auto none = [] { return Status(); };
  section(
      "run", [&](TableReader& t) { read_section(t, c, kRunKeys); }, none);
  {
    TableReader plant = root.table("plant");
    c.plant = read_plant(plant, sim::PlantParams{});
    if (c.plant.vin_v <= c.vref_v) plant.fail("vin_v", "must exceed run.vref_v for a buck");
  }
  {
    TableReader platform = root.table("platform");
    c.platform = read_platform(platform);
  }
  TableReader randomize = root.table("randomize");
  c.randomize = read_ranges(randomize, c.plant, c.p_cpl_w);
  section(
      "env",
      [&](TableReader& t) {
        read_section(t, c.env, kEnvKeys);
        const double step_s = c.env.periods_per_step / c.plant.switching_frequency_hz;
        if (c.env.episode_s < step_s)
          t.fail("episode_s", fmt::format("must be at least one agent step (periods_per_step / "
                                          "plant.switching_frequency_hz = {:g} s), got {:g}",
                                          step_s, c.env.episode_s));
        // Resolved here, so a run folder's config.toml names the steps its kernel took.
        c.env.substeps = rl::resolved_substeps(c.env);
      },
      [&] { return rl::validate(c.env); });
  section(
      "observation", [&](TableReader& t) { read_observation(t, c.observation, c.vref_v); },
      [&] { return rl::validate(c.observation); });
  section(
      "actions", [&](TableReader& t) { read_actions(t, c.actions); },
      [&] { return rl::validate(c.actions); });
  section(
      "reward", [&](TableReader& t) { read_section(t, c.reward, kRewardKeys); },
      [&] { return rl::validate(c.reward); });
  section(
      "network", [&](TableReader& t) { read_network(t, c.network); }, none);
  section(
      "dqn", [&](TableReader& t) { read_section(t, c.dqn, kDqnKeys); },
      [&] { return rl::validate(c.dqn); });
  section(
      "replay", [&](TableReader& t) { read_section(t, c.replay, kReplayKeys); },
      [&] { return rl::validate(c.replay); });
  section(
      "train",
      [&](TableReader& t) {
        read_section(t, c.train, kTrainKeys);
        const std::string& b = c.train.strongest_baseline;
        if (b != "pi" && b != "smc" && named_controller_path(b).empty())
          t.fail("strongest_baseline",
                 fmt::format("expected pi, smc or a controller of {}, got \"{}\"", controller_dir(),
                             b));
        // Checked here, not when the learner starts: a run would launch its actors first.
        for (const std::string& v : c.train.validation_scenarios)
          if (scenario_path(v).empty())
            t.fail("validation_scenarios",
                   fmt::format("unknown scenario \"{}\" (known: {})", v,
                               fmt::join(toml_names(scenario_dir()), ", ")));
      },
      none);
  root.finish();
  if (Status e = architecture(c).validate(); !e.ok()) root.fail("network", e.message());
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

template <class S, std::size_t K>
toml::table section_table(const S& s, const Key<S> (&keys)[K]) {
  toml::table t;
  write_keys(t, s, std::span<const Key<S>>(keys));
  return t;
}

}  // namespace

bool models_parasitics(const RunConfig& c) {
  return sim::has_parasitics(c.plant) || c.randomize.any_parasitic();
}

bool models_platform(const RunConfig& c) {
  return !c.platform.ideal() || c.randomize.platform.any();
}

std::string to_toml(const RunConfig& c) {
  toml::table t;
  t.insert("run", section_table(c, kRunKeys));
  toml::table plant;
  write_plant(plant, c.plant);
  t.insert("plant", std::move(plant));
  toml::table platform;
  write_platform(platform, c.platform);
  t.insert("platform", std::move(platform));
  toml::table randomize;
  write_ranges(randomize, c.randomize);
  t.insert("randomize", std::move(randomize));
  t.insert("env", section_table(c.env, kEnvKeys));
  toml::table obs = section_table(c.observation, kObservationKeys);
  toml::array features;
  for (auto f : c.observation.features) features.push_back(std::string(rl::to_string(f)));
  obs.insert("features", std::move(features));
  t.insert("observation", std::move(obs));
  toml::table actions = section_table(c.actions, kActionKeys);
  actions.insert("mode", std::string(util::name_of(rl::kActionModeNames, c.actions.mode)));
  if (cascade(c.actions))
    write_keys(actions, c.actions.cascade, pi_keys().first(kCascadePiKeys), "cascade_");
  if (cascade(c.actions) && c.actions.toc_action)
    write_keys(actions, c.actions.toc, toc_keys(), "toc_");
  t.insert("actions", std::move(actions));
  t.insert("reward", section_table(c.reward, kRewardKeys));
  toml::table network = section_table(c.network, kNetworkKeys);
  toml::array hidden;
  for (int h : c.network.hidden) hidden.push_back(h);
  network.insert("hidden", std::move(hidden));
  t.insert("network", std::move(network));
  t.insert("dqn", section_table(c.dqn, kDqnKeys));
  t.insert("replay", section_table(c.replay, kReplayKeys));
  t.insert("train", section_table(c.train, kTrainKeys));
  std::ostringstream os;
  os << "# resolved buckrl run configuration (every key, defaults filled in)\n" << t << "\n";
  return os.str();
}

std::string key_reference() {
  std::string text;
  auto add = [&](const char* section, const auto& keys, std::string_view prefix = {}) {
    const auto fixed = std::span(keys);
    using K = std::remove_const_t<typename decltype(fixed)::element_type>;
    text += describe_keys(section, std::span<const K>(fixed), prefix);
  };
  add("run", kRunKeys);
  add("plant", plant_keys());
  text += fmt::format("{:<36} {:<8} {:<22} {}\n", "plant.load_resistance_ohm", "ohm", ">= 0",
                      "resistive load beside the CPL (0 = none)");
  text += platform_key_reference();
  text +=
      "randomize.* (vin_v, inductance_h, capacitance_f, load_resistance_ohm, p_cpl_w and the "
      "parasitics inductor_resistance_ohm, switch_resistance_ohm, dead_time_s, "
      "body_diode_drop_v, capacitor_esr_ohm: a number or [low, high]; max_steady_duty)\n"
      "randomize.platform.delay_periods, "
      "randomize.platform.vo|il|vin.noise_rms|gain_error|offset|filter_hz"
      " (a number or [low, high], per episode in training, per plant in robustness)\n";
  add("env", kEnvKeys);
  text += fmt::format("{:<36} {:<8} {:<22} {}\n", "observation.features", "",
                      util::quoted_names(rl::kFeatureNames), "the state, eq. 11 by default");
  add("observation", kObservationKeys);
  text += fmt::format("{:<36} {:<8} {:<22} {}\n", "actions.mode", "",
                      util::quoted_names(rl::kActionModeNames), "carrier tuning or fixed duties");
  add("actions", kActionKeys);
  add("actions", std::span(pi_keys().first(kCascadePiKeys)), "cascade_");
  add("actions", toc_keys(), "toc_");
  add("reward", kRewardKeys);
  add("network", kNetworkKeys);
  text += fmt::format("{:<36} {:<8} {:<22} {}\n", "network.hidden", "", "in [1, 4096] each",
                      "paper: [M, N]; mlp: widths");
  add("dqn", kDqnKeys);
  add("replay", kReplayKeys);
  add("train", kTrainKeys);
  return text;
}

}  // namespace buckrl::config
