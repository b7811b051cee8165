#include "config/run_config.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "config/toml_reader.hpp"

namespace buckrl::config {
namespace {

std::string write(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + std::to_string(::getpid()) + name;
  std::ofstream(path) << text;
  return path;
}

// The key reference and the writer come from the same tables: every key any shipped config
// resolves to is in the reference (the randomize ranges are described as one line).
TEST(RunConfig, KeyReferenceNamesEveryResolvedKey) {
  const std::string ref = key_reference();
  int keys = 0;
  for (const auto& e :
       std::filesystem::directory_iterator(std::string(BUCKRL_DATA_DIR) + "/configs")) {
    const toml::table t = toml::parse(to_toml(load_run_config(e.path().string())));
    // Every leaf key, with its tables' names: platform.vo.bits.
    std::function<void(const toml::table&, const std::string&)> check =
        [&](const toml::table& table, const std::string& prefix) {
          for (const auto& [key, value] : table) {
            const std::string name = prefix + std::string(key.str());
            if (const toml::table* sub = value.as_table()) {
              check(*sub, name + ".");
              continue;
            }
            EXPECT_NE(ref.find(name + " "), std::string::npos)
                << name << " missing from key_reference()";
            ++keys;
          }
        };
    for (const auto& [section, table] : t)
      if (section.str() != "randomize") check(*table.as_table(), std::string(section.str()) + ".");
  }
  EXPECT_GT(keys, 250);
}

TEST(RunConfig, RefusesAbsurdSizesThatWouldHangARun) {
  for (const char* set : {"env.periods_per_step=1000000000", "env.episode_s=1e-9",
                          "plant.switching_frequency_hz=1e12", "replay.capacity=1000000000"}) {
    try {
      load_run_config("", {set});
      ADD_FAILURE() << set << " was accepted";
    } catch (const ConfigError& e) {
      const std::string key = std::string(set).substr(0, std::string(set).find('='));
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("must be"), std::string::npos) << e.what();
    }
  }
}

TEST(RunConfig, DefaultConfigLoads) {
  const RunConfig c = load_run_config(std::string(BUCKRL_DATA_DIR) + "/configs/default.toml");
  EXPECT_EQ(c.plant.inductance_h, 2e-3);
  EXPECT_EQ(c.randomize.inductance_h.lo, 1.6e-3);
  EXPECT_EQ(c.randomize.p_cpl_w.hi, 900.0);
  EXPECT_FALSE(c.randomize.resistive_load);
}

TEST(RunConfig, EveryShippedConfigLoadsAndRoundTrips) {
  int n = 0;
  for (const auto& e :
       std::filesystem::directory_iterator(std::string(BUCKRL_DATA_DIR) + "/configs")) {
    const RunConfig c = load_run_config(e.path().string());
    // The resolved TOML is itself a config that resolves to the same text.
    const RunConfig again = parse_run_config(toml::parse(to_toml(c)), "resolved");
    EXPECT_EQ(to_toml(again), to_toml(c)) << e.path();
    ++n;
  }
  EXPECT_GE(n, 3);
  EXPECT_EQ(load_run_config(std::string(BUCKRL_DATA_DIR) + "/configs/authors.toml").network.kind,
            rl::CriticKind::kMlp);
  // The paper as printed: each carrier pair a fixed duty; the default: the feedback carrier.
  const RunConfig paper = load_run_config(std::string(BUCKRL_DATA_DIR) + "/configs/paper.toml");
  EXPECT_EQ(paper.actions.signal, rl::ActionConfig::Signal::kConstant);
  EXPECT_EQ(paper.actions.xi.size() * paper.actions.zeta.size(), 18u);
  EXPECT_EQ(paper.reward.duty_change_penalty, 0.0);
  const RunConfig fb = load_run_config(std::string(BUCKRL_DATA_DIR) + "/configs/feedback.toml");
  EXPECT_EQ(fb.actions.signal, rl::ActionConfig::Signal::kFeedback);
  EXPECT_EQ(fb.actions.integral_band_v, 10.0);
}

// A config's cascade law must be the shipped controller it names, gain for gain.
void expect_law_is(const RunConfig& c, const std::string& controller) {
  ASSERT_EQ(c.actions.signal, rl::ActionConfig::Signal::kCascade) << c.file;
  const toml::table tuned =
      toml::parse_file(std::string(BUCKRL_DATA_DIR) + "/controllers/" + controller + ".toml");
  const toml::table& pi = *tuned["pi"].as_table();
  EXPECT_EQ(c.actions.cascade.kvp, pi["kvp"].value<double>().value()) << c.file;
  EXPECT_EQ(c.actions.cascade.kvi, pi["kvi"].value<double>().value()) << c.file;
  EXPECT_EQ(c.actions.cascade.kcp, pi["kcp"].value<double>().value()) << c.file;
  EXPECT_EQ(c.actions.cascade.kci, pi["kci"].value<double>().value()) << c.file;
  EXPECT_EQ(c.actions.cascade.current_max_a, pi["current_max_a"].value<double>().value());
  EXPECT_EQ(c.actions.cascade.soft_start_s, pi["soft_start_s"].value_or(0.0)) << c.file;
}

// The default's law is the shipped strongest baseline: the same gains and current clamp as
// deploy/controllers/pi-tuned.toml, so holding the law is pi-tuned exactly; wide.toml's is
// pi-tuned-wide, tuned on the wide space; mcu.toml's is pi-tuned-mcu, tuned on the MCU setup,
// and its nominal plant and platform are the MCU scenarios'.
TEST(RunConfig, DefaultCascadeLawIsThePiTunedController) {
  const RunConfig def = load_run_config(std::string(BUCKRL_DATA_DIR) + "/configs/default.toml");
  expect_law_is(def, "pi-tuned");
  expect_law_is(load_run_config(std::string(BUCKRL_DATA_DIR) + "/configs/wide.toml"),
                "pi-tuned-wide");
  const RunConfig mcu = load_run_config(std::string(BUCKRL_DATA_DIR) + "/configs/mcu.toml");
  expect_law_is(mcu, "pi-tuned-mcu");
  // toc-action.toml: the same law, and the toc it hands excursions to is toc.toml's model.
  const RunConfig toc = load_run_config(std::string(BUCKRL_DATA_DIR) + "/configs/toc-action.toml");
  expect_law_is(toc, "pi-tuned");
  ASSERT_TRUE(toc.actions.toc_action);
  const toml::table toc_file =
      toml::parse_file(std::string(BUCKRL_DATA_DIR) + "/controllers/toc.toml");
  EXPECT_EQ(toc.actions.toc.inductance_h, toc_file["toc"]["inductance_h"].value_or(0.0));
  EXPECT_EQ(toc.actions.toc.capacitance_f, toc_file["toc"]["capacitance_f"].value_or(0.0));
  EXPECT_EQ(toc.actions.toc.current_max_a, toc_file["toc"]["current_max_a"].value_or(0.0));
  EXPECT_EQ(toc.actions.toc.handover_v, toc_file["toc"]["handover_v"].value_or(0.0));
  EXPECT_EQ(toc.actions.toc.handover_a, toc_file["toc"]["handover_a"].value_or(0.0));
  EXPECT_EQ(toc.actions.toc.takeover_v, toc_file["toc"]["takeover_v"].value_or(0.0));
  EXPECT_EQ(toc.actions.toc.takeover_a, toc_file["toc"]["takeover_a"].value_or(0.0));
  // toc-identify-action.toml: the same law, its toc action toc-identify.toml's settings, and
  // the start-up to the policy.
  const RunConfig ti =
      load_run_config(std::string(BUCKRL_DATA_DIR) + "/configs/toc-identify-action.toml");
  expect_law_is(ti, "pi-tuned");
  EXPECT_FALSE(ti.actions.law_at_startup);
  const toml::table ti_file =
      toml::parse_file(std::string(BUCKRL_DATA_DIR) + "/controllers/toc-identify.toml");
  const control::TocConfig& a = ti.actions.toc;
  EXPECT_EQ(a.identify, ti_file["toc"]["identify"].value_or(false));
  EXPECT_EQ(a.startup_ramp, ti_file["toc"]["startup_ramp"].value_or(false));
  EXPECT_EQ(a.startup_margin_v, ti_file["toc"]["startup_margin_v"].value_or(0.0));
  EXPECT_EQ(a.landing_margin_v, ti_file["toc"]["landing_margin_v"].value_or(0.0));
  EXPECT_EQ(a.current_min_a, ti_file["toc"]["current_min_a"].value_or(0.0));
  EXPECT_EQ(a.current_max_a, ti_file["toc"]["current_max_a"].value_or(0.0));
  EXPECT_EQ(a.handover_a, ti_file["toc"]["handover_a"].value_or(0.0));
  const toml::table scenario =
      toml::parse_file(std::string(BUCKRL_DATA_DIR) + "/scenarios/mcu-900w.toml");
  for (const auto& [name, range, member] : sim::kParasitics)
    EXPECT_EQ(mcu.plant.*member, scenario["plant"][name].value_or(0.0)) << name;
  EXPECT_EQ(mcu.platform.delay_periods, scenario["platform"]["delay_periods"].value_or(-1.0));
  EXPECT_EQ(mcu.platform.vo.noise_rms, scenario["platform"]["vo"]["noise_rms"].value_or(-1.0));
  EXPECT_GT(def.actions.law_band_v, 0.0);
  EXPECT_TRUE(def.actions.law_at_startup);
  EXPECT_GT(def.actions.law_settle_s, 0.0);
  // The cascade keys round-trip through the resolved config and enter the MDP fingerprint.
  const RunConfig again = parse_run_config(toml::parse(to_toml(def)), "resolved");
  EXPECT_EQ(again.actions.cascade.kci, def.actions.cascade.kci);
  EXPECT_EQ(again.actions.law_band_v, def.actions.law_band_v);
  EXPECT_EQ(again.actions.law_settle_s, def.actions.law_settle_s);
  RunConfig other = def;
  other.actions.cascade.kvp *= 2.0;
  EXPECT_NE(mdp_fingerprint(other), mdp_fingerprint(def));
}

TEST(RunConfig, MdpFingerprintSeesTheMdpAndNotThePlantRanges) {
  const RunConfig def = load_run_config(std::string(BUCKRL_DATA_DIR) + "/configs/default.toml");
  const RunConfig paper = load_run_config(std::string(BUCKRL_DATA_DIR) + "/configs/paper.toml");
  EXPECT_EQ(mdp_fingerprint(def), mdp_fingerprint(load_run_config(std::string(BUCKRL_DATA_DIR) +
                                                                  "/configs/default.toml")));
  EXPECT_NE(mdp_fingerprint(def), mdp_fingerprint(paper));
  RunConfig c = def;
  c.actions.kp_per_v *= 2.0;  // same shapes, another law
  EXPECT_NE(mdp_fingerprint(c), mdp_fingerprint(def));
  c = def;
  c.reward.alpha = 0.02;
  EXPECT_NE(mdp_fingerprint(c), mdp_fingerprint(def));
  c = def;
  c.randomize.vin_v = {190.0, 210.0};  // an actor may explore another part of the plant space
  c.env.num_envs = 4;
  c.seed = 9;
  EXPECT_EQ(mdp_fingerprint(c), mdp_fingerprint(def));
}

// An empty file is refused (it trained the built-in defaults, not default.toml's MDP); a file
// that sets one key gives the nominal plant without randomization.
TEST(RunConfig, EmptyFileIsRefusedAndAMinimalOneGivesNominalWithoutRandomization) {
  try {
    load_run_config(write("empty.toml", ""));
    ADD_FAILURE() << "an empty config loaded";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("empty config"), std::string::npos) << e.what();
  }
  const RunConfig c = load_run_config(write("minimal.toml", "[run]\nseed = 3\n"));
  EXPECT_TRUE(c.randomize.inductance_h.fixed());
  EXPECT_EQ(c.randomize.p_cpl_w.lo, 300.0);
}

// The error a config file of `text` is refused with, empty if it loads.
std::string load_error(const std::string& text) {
  try {
    load_run_config(write("bad.toml", text));
  } catch (const ConfigError& e) {
    return std::string(e.what());
  }
  return std::string();
}

TEST(RunConfig, RefusesUnknownSectionsAndBadValues) {
  EXPECT_NE(load_error("[learner]\nlr = 1\n").find("learner: unknown key"), std::string::npos);
  EXPECT_NE(load_error("[run]\nseed = -3\n").find("run.seed"), std::string::npos);
  EXPECT_NE(
      load_error("[randomize]\ncapacitance_f = [0.0, 1e-4]\n").find("randomize.capacitance_f"),
      std::string::npos);
  EXPECT_NE(load_error("[plant]\nvin_v = 80.0\n").find("plant.vin_v"), std::string::npos);
  // A reason that names no key of the table is reported against the table, whole.
  EXPECT_NE(load_error("[actions]\nmode = 'carrier'\nzeta = []\n")
                .find("actions: carrier mode needs xi and zeta"),
            std::string::npos);
  EXPECT_NE(load_error("[dqn]\ngamma = 1.5\n").find("dqn.gamma: must be in [0, 1)"),
            std::string::npos);
  const std::string unknown = load_error("[train]\nvalidation_scenarios = ['val-nope']\n");
  EXPECT_NE(unknown.find("train.validation_scenarios"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("\"val-nope\""), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("val-step-f"), std::string::npos) << unknown;  // the known ones
  EXPECT_EQ(load_error("[train]\nvalidation_scenarios = ['paper-900w']\n"), "");
  EXPECT_NE(load_error("[actions]\nsignal = 'analog'\n").find("actions.signal: expected"),
            std::string::npos);
  EXPECT_NE(load_error("[actions]\nsignal = 'feedback'\nki_per_v_s = -1.0\n")
                .find("actions.ki_per_v_s: must be >= 0"),
            std::string::npos);
}

// The batched kernel's integrator is an [env] key: rk4 by default, taylor5 by name, anything
// else refused naming the key and the names it takes.
// default.toml trains on taylor5 at its own one step per interval; a config without the key gets
// the built-in rk4 at 2, as every shipped config but default.toml does.
TEST(RunConfig, TheBatchedIntegratorIsAnEnvKey) {
  const RunConfig def = load_run_config(default_config_path());
  EXPECT_EQ(def.env.integrator, sim::BatchedIntegrator::kTaylor5);
  EXPECT_EQ(def.env.substeps, 1);
  const RunConfig mcu = load_run_config(std::string(BUCKRL_DATA_DIR) + "/configs/mcu.toml");
  EXPECT_EQ(mcu.env.integrator, sim::BatchedIntegrator::kRk4);
  EXPECT_EQ(mcu.env.substeps, 2);
  // The steps follow the integrator unless set: rk4 on default.toml steps twice per interval.
  const RunConfig t = load_run_config(default_config_path(), {"env.integrator=rk4"});
  EXPECT_EQ(t.env.integrator, sim::BatchedIntegrator::kRk4);
  EXPECT_EQ(t.env.substeps, 2);
  const RunConfig three =
      load_run_config(default_config_path(), {"env.integrator=rk4", "env.substeps=3"});
  EXPECT_EQ(three.env.substeps, 3);
  // A run folder's config.toml names the resolved steps, so reloading it changes nothing.
  EXPECT_NE(to_toml(def).find("substeps = 1"), std::string::npos);
  EXPECT_NE(load_error("[env]\nsubsteps = -1\n").find("env.substeps"), std::string::npos);
  const std::string bad = load_error("[env]\nintegrator = 'euler'\n");
  EXPECT_NE(bad.find("env.integrator"), std::string::npos) << bad;
  EXPECT_NE(bad.find("taylor5"), std::string::npos) << bad;
}

// The toc action and its model are [actions] keys (toc_action, toc_*), written only when the
// action is on, so files without it keep their resolved form and fingerprint.
TEST(RunConfig, TheTocActionAndItsModelAreActionsKeys) {
  const std::string def = std::string(BUCKRL_DATA_DIR) + "/configs/default.toml";
  const RunConfig off = load_run_config(def);
  EXPECT_FALSE(off.actions.toc_action);
  EXPECT_EQ(to_toml(off).find("toc_"), std::string::npos);
  const RunConfig on = load_run_config(
      def,
      {"actions.toc_action=true", "actions.toc_handover_a=1.0", "actions.toc_inductance_h=2.2e-3"});
  EXPECT_TRUE(on.actions.toc_action);
  EXPECT_EQ(on.actions.toc.handover_a, 1.0);
  EXPECT_EQ(on.actions.toc.inductance_h, 2.2e-3);
  const RunConfig back = load_run_config(write("toc.toml", to_toml(on)));
  EXPECT_TRUE(back.actions.toc_action);
  EXPECT_EQ(back.actions.toc.inductance_h, 2.2e-3);
  EXPECT_EQ(to_toml(back), to_toml(on));
  EXPECT_NE(mdp_fingerprint(on), mdp_fingerprint(off));
  EXPECT_NE(load_error("[actions]\ntoc_handover_v = -1.0\n").find("actions.toc_handover_v"),
            std::string::npos);
  const RunConfig back_on =
      load_run_config(def, {"actions.toc_action=true", "actions.toc_take_back=true"});
  EXPECT_TRUE(load_run_config(write("back.toml", to_toml(back_on))).actions.toc_take_back);
  EXPECT_NE(load_error("[actions]\ntoc_action = true\n").find("actions.toc_action: needs signal"),
            std::string::npos);
}

// The digital platform and the parasitics in a run config: nominal values, [randomize] ranges
// for each, a resolved config that loads back to itself, bad values refused by their key.
TEST(RunConfig, PlatformAndParasiticsAreKeysAndRangesLikeThePlants) {
  const RunConfig c = load_run_config(
      write("mcu.toml",
            "[plant]\ncapacitor_esr_ohm = 0.1\ndead_time_s = 2e-7\nbody_diode_drop_v = 1.0\n"
            "[platform]\ndelay_periods = 1.0\ndpwm_counts = 5000\n[platform.vo]\nbits = 12\n"
            "min = 0.0\nmax = 150.0\nnoise_rms = 0.037\nfilter_hz = 1e5\n"
            "[randomize]\ncapacitor_esr_ohm = [0.02, 0.2]\ndead_time_s = [0.0, 4e-7]\n"
            "[randomize.platform]\ndelay_periods = [0.0, 1.0]\n"
            "[randomize.platform.il]\nnoise_rms = [0.0, 0.1]\ngain_error = [-0.01, 0.01]\n"
            "filter_hz = [2e4, 2e5]\n"));
  EXPECT_EQ(c.plant.capacitor_esr_ohm, 0.1);
  EXPECT_EQ(c.platform.delay_periods, 1.0);
  EXPECT_EQ(c.platform.vo.bits, 12);
  EXPECT_EQ(c.platform.vo.filter_hz, 1e5);
  ASSERT_TRUE(c.randomize.platform.il.filter_hz.has_value());
  EXPECT_EQ(c.randomize.platform.il.filter_hz->hi, 2e5);
  ASSERT_TRUE(c.randomize.capacitor_esr_ohm.has_value());
  EXPECT_EQ(c.randomize.capacitor_esr_ohm->hi, 0.2);
  EXPECT_FALSE(c.randomize.switch_resistance_ohm.has_value());  // absent: the nominal's
  ASSERT_TRUE(c.randomize.platform.il.gain_error.has_value());
  EXPECT_EQ(c.randomize.platform.il.gain_error->lo, -0.01);
  EXPECT_FALSE(c.randomize.platform.vo.noise_rms.has_value());
  const RunConfig again = parse_run_config(toml::parse(to_toml(c)), "resolved");
  EXPECT_EQ(to_toml(again), to_toml(c));
  EXPECT_NE(load_error("[platform]\ndelay_periods = 2.0\n").find("platform.delay_periods"),
            std::string::npos);
  EXPECT_NE(load_error("[plant]\ndead_time_s = -1e-7\n").find("plant.dead_time_s"),
            std::string::npos);
  EXPECT_NE(load_error("[randomize.platform]\ndelay_periods = [0.0, 1.5]\n").find("delay_periods"),
            std::string::npos);
  EXPECT_NE(load_error("[randomize]\ncapacitor_esr_ohm = [-0.1, 0.1]\n").find("capacitor_esr_ohm"),
            std::string::npos);
  EXPECT_NE(load_error("[randomize.platform.vo]\nbits = [8, 12]\n").find("bits"),
            std::string::npos);
  EXPECT_NE(load_error("[platform.il]\nfilter_hz = -5.0\n").find("platform.il.filter_hz"),
            std::string::npos);
  EXPECT_NE(load_error("[randomize.platform.vin]\nfilter_hz = [-1.0, 1e3]\n").find("filter_hz"),
            std::string::npos);
}

}  // namespace
}  // namespace buckrl::config
