#include "train/trainer.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "control/pi.hpp"
#include "eval/baselines.hpp"
#include "eval/compare.hpp"
#include "eval/metrics.hpp"
#include "eval/report.hpp"
#include "eval/runner.hpp"
#include "rl/checkpoint.hpp"
#include "rl/critic.hpp"
#include "rl/mdp.hpp"
#include "train/policy_io.hpp"
#include "train/run_folder.hpp"
#include "util/test_files.hpp"
namespace buckrl::train {
namespace {

namespace fs = std::filesystem;
using util::slurp;
using util::temp_dir;

config::RunConfig tiny(std::uint64_t seed) {
  config::RunConfig c = config::load_run_config(config::default_config_path());
  c.seed = seed;
  c.env.num_envs = 4;
  c.replay.capacity = 5000;
  c.train.total_env_steps = 6000;
  c.train.min_replay = 500;
  c.train.batch_size = 32;
  c.train.updates_per_insert = 0.25;
  c.train.epsilon_decay_steps = 3000;
  c.train.log_every_steps = 2000;
  c.train.checkpoint_every_updates = 0;
  c.train.validate_every_updates = 100;
  return c;
}

TrainOptions quiet(const std::string& dir) {
  TrainOptions o;
  o.run_dir = dir;
  o.quiet = true;
  o.evaluate = false;
  return o;
}

TEST(TrainLocal, SameSeedGivesTheSameRunBitForBit) {
  const std::string a = temp_dir("det_a"), b = temp_dir("det_b"), c = temp_dir("det_c");
  const TrainSummary sa = train_local(tiny(5), quiet(a));
  train_local(tiny(5), quiet(b));
  train_local(tiny(6), quiet(c));
  EXPECT_GT(sa.updates, 0u);
  EXPECT_EQ(sa.env_steps, 6000u);
  EXPECT_EQ(slurp(fs::path(a) / "policy.ckpt"), slurp(fs::path(b) / "policy.ckpt"));
  EXPECT_NE(slurp(fs::path(a) / "policy.ckpt"), slurp(fs::path(c) / "policy.ckpt"));
}

TEST(TrainLocal, WritesTheRunFolderAndResumes) {
  const std::string dir = temp_dir("run");
  config::RunConfig c = tiny(1);
  c.train.checkpoint_replay = true;
  const TrainSummary s = train_local(c, quiet(dir));
  for (const char* f :
       {"config.toml", "curves.csv", "curves.png", "policy.ckpt", "best.ckpt", "validation.csv"})
    EXPECT_TRUE(fs::exists(fs::path(dir) / f)) << f;
  EXPECT_EQ(s.best_checkpoint, (fs::path(dir) / "best.ckpt").string());
  EXPECT_TRUE(std::isfinite(s.best_validation_score));
  // The resolved config round-trips: the checkpoint's embedded config parses to the same run.
  const config::RunConfig back = checkpoint_config(s.checkpoint);
  EXPECT_EQ(back.env.num_envs, 4);
  EXPECT_EQ(back.train.batch_size, 32);
  EXPECT_EQ(config::to_toml(back), config::to_toml(c));
  const std::string csv = slurp(fs::path(dir) / "curves.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 3);  // header + a row every 2000 steps
  // Resume: counters continue from the checkpoint, the replay comes back with it.
  const rl::CheckpointMeta before = rl::read_checkpoint_meta(s.checkpoint);
  EXPECT_TRUE(before.has_replay);
  c.train.total_env_steps = 10000;
  TrainOptions o = quiet(temp_dir("resumed"));
  o.resume = s.checkpoint;
  const TrainSummary r = train_local(c, o);
  EXPECT_EQ(r.env_steps, 10000u);
  EXPECT_GT(r.updates, s.updates);
}

TEST(TrainLocal, StopFlagEndsCleanlyWithACheckpoint) {
  std::atomic<bool> stop{true};
  TrainOptions o = quiet(temp_dir("stop"));
  o.stop = &stop;
  const TrainSummary s = train_local(tiny(1), o);
  EXPECT_EQ(s.env_steps, 0u);
  EXPECT_NO_THROW(rl::read_checkpoint_meta(s.checkpoint));
}

// The law action alone (no decisions) must regulate without offset over the wide plant space's
// input range: feedback.toml's 5 V integral band left 5.1 V at Vin 151 V, where the
// proportional offset alone is 8 V and the integral never started.
TEST(LawAlone, RegulatesWithoutOffsetFromVin150To250) {
  for (const char* name : {"default", "feedback"}) {
    const config::RunConfig c =
        config::load_run_config(config::data_dir() + "/configs/" + name + ".toml");
    const rl::ActionSpace actions(c.actions);
    const int law = actions.nearest(c.actions.modulation);
    auto critic = rl::make_critic(config::architecture(c), actions.features(), c.seed);
    auto policy = greedy_policy(c, *critic, "law");
    policy->hold_action(law);
    for (double vin_v : {151.0, 249.0}) {
      const eval::Scenario s = eval::load_scenario("paper-900w", {{"vin_v", vin_v}});
      const eval::RunResult r = eval::run_scenario(s, *policy, {});
      ASSERT_EQ(r.status, eval::RunStatus::kOk) << r.message;
      for (const eval::EventMetrics& e : eval::compute_metrics(s, r).events)
        EXPECT_LT(std::abs(e.ss_mean_error_v), 0.05)
            << name << " at Vin " << vin_v << " V, " << eval::event_label(e);
    }
  }
}

// The default MDP with the toc action and a 0.5 V band, that action held (no decisions): on
// the paper's load steps it is toc (switched model, CVODE), from the first sample outside the
// band to toc's own hand-over, and its start-up is the law's soft-start, so it beats pi-tuned.
TEST(TocAction, HeldItIsTocOnThePaperLoadStepsAndBeatsPiTuned) {
  config::RunConfig c = config::load_run_config(config::data_dir() + "/configs/default.toml");
  c.actions.toc_action = true;
  c.actions.toc.handover_a = 1.0;  // as deploy/controllers/toc.toml
  c.actions.law_band_v = 0.5;
  const rl::ActionSpace actions(c.actions);
  auto critic = rl::make_critic(config::architecture(c), actions.features(), c.seed);
  auto policy = greedy_policy(c, *critic, "toc-action");
  policy->hold_action(actions.size() - 1);
  ASSERT_TRUE(actions.delegates(actions.size() - 1));
  const sim::SimulatorOptions cvode;
  for (const char* name : {"paper-500w", "paper-900w"}) {
    const eval::Scenario s = eval::load_scenario(name);
    const eval::Metrics held = eval::evaluate(s, *policy, cvode).metrics;
    const eval::Comparison vs_toc =
        eval::compare_metrics(held, eval::evaluate_baseline("toc", s, cvode).metrics);
    for (const eval::MetricComparison& m : vs_toc.metrics) {
      if (m.event.find("startup") != std::string::npos) continue;
      EXPECT_EQ(m.outcome, 0) << name << " " << m.event << " " << m.metric << ": " << m.candidate
                              << " against toc's " << m.baseline;
    }
    const eval::Comparison vs_pi =
        eval::compare_metrics(held, eval::evaluate_baseline("pi-tuned", s, cvode).metrics);
    EXPECT_TRUE(vs_pi.beats_on_every_metric()) << name << ": " << vs_pi.summary("pi-tuned");
  }
}

// toc-identify-action.toml's toc action held (no decisions) is toc-identify from reset: on a
// plant off the model (L 2.033 mH, C 131.7 uF, Vin 204.5 V) it ties it on every metric of
// paper-900w. Its start-up's ramped hand-over approaches Vref from below, so no sample reaches
// it; before the Modulator counted that hand-over as reaching Vref the law's hold after the
// start-up never ended, and the 300 -> 900 W step fell to the full-on and full-off overrides
// (+-0.2 % in 0.80 against 0.38 ms).
TEST(TocAction, HeldOnTocIdentifysSettingsItIsTocIdentify) {
  const config::RunConfig c =
      config::load_run_config(config::data_dir() + "/configs/toc-identify-action.toml");
  const rl::ActionSpace actions(c.actions);
  auto critic = rl::make_critic(config::architecture(c), actions.features(), c.seed);
  auto policy = greedy_policy(c, *critic, "toc-identify-action");
  policy->hold_action(actions.size() - 1);
  ASSERT_TRUE(actions.delegates(actions.size() - 1));
  const eval::Scenario s =
      eval::load_scenario("paper-900w", {{"inductance_h", 2.0330165887952343e-3},
                                         {"capacitance_f", 131.66737678777188e-6},
                                         {"vin_v", 204.46846765178432}});
  const eval::Metrics held = eval::evaluate(s, *policy, {}).metrics;
  const eval::Comparison c_ti =
      eval::compare_metrics(held, eval::evaluate_baseline("toc-identify", s, {}).metrics);
  EXPECT_EQ(c_ti.wins + c_ti.losses, 0) << c_ti.summary("toc-identify");
}

// An untrained checkpoint of config `c` at `path`, as a run would write it.
void save_untrained(const config::RunConfig& c, const std::string& path) {
  const rl::ActionSpace actions(c.actions);
  rl::Dqn dqn(c.dqn, rl::make_critic(config::architecture(c), actions.features(), c.seed));
  rl::CheckpointMeta meta;
  meta.arch = config::architecture(c);
  meta.config_toml = config::to_toml(c);
  rl::save_checkpoint(path, dqn, meta, nullptr);
}

// The laws a policy supervises are its MDP with the law's and the toc action held, named as
// `-c hold:A:CHECKPOINT` names them; held, the law is pi-tuned itself. The final report sets
// the policy against each (what learning adds); the paper's MDP has neither.
TEST(HeldLaws, AreTheLawAndTheTocActionHeldAndTheFinalReportScoresThePolicyAgainstThem) {
  config::RunConfig c = config::load_run_config(config::data_dir() + "/configs/toc-action.toml");
  const std::string dir = temp_dir("held_laws");
  fs::create_directories(dir);
  save_untrained(c, dir + "/toc.ckpt");
  const auto laws = held_laws(dir + "/toc.ckpt");
  ASSERT_EQ(laws.size(), 2u);
  EXPECT_EQ(laws[0]->name(), "hold:1");
  EXPECT_EQ(laws[1]->name(), "hold:3");
  const eval::Scenario s = eval::load_scenario("paper-500w");
  const eval::Comparison law_vs_pi = eval::compare_metrics(
      eval::evaluate(s, *laws[0], {}).metrics, eval::evaluate_baseline("pi-tuned", s, {}).metrics);
  EXPECT_EQ(law_vs_pi.wins + law_vs_pi.losses, 0) << law_vs_pi.summary("pi-tuned");
  const FinalReport r = evaluate_against_pi(dir + "/toc.ckpt", {"paper-500w"}, dir + "/eval");
  EXPECT_NE(r.verdicts.find("paper-500w: dqn against hold:1: "), std::string::npos) << r.verdicts;
  EXPECT_NE(r.verdicts.find("paper-500w: dqn against hold:3: "), std::string::npos) << r.verdicts;
  for (const char* b : {"the PI", "the pi-tuned", "the toc ", "the toc-margin", "the toc-identify"})
    EXPECT_NE(r.verdicts.find(b), std::string::npos) << b << " in " << r.verdicts;
  save_untrained(config::load_run_config(config::data_dir() + "/configs/paper.toml"),
                 dir + "/paper.ckpt");
  EXPECT_TRUE(held_laws(dir + "/paper.ckpt").empty());
}

TEST(LoadPolicy, RefusesAFileThatIsNotACheckpoint) {
  const std::string p = temp_dir("junk.ckpt");
  std::ofstream(p) << "junk";
  EXPECT_THROW(load_policy(p), std::runtime_error);
}

}  // namespace
}  // namespace buckrl::train
