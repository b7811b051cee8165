#include "train/run_folder.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "config/paths.hpp"
#include "eval/baselines.hpp"
#include "rl/checkpoint.hpp"
#include "rl/critic.hpp"
#include "rl/mdp.hpp"
#include "train/policy_io.hpp"
#include "train/selector.hpp"
#include "train/trainer.hpp"

namespace buckrl::train {
namespace {

namespace fs = std::filesystem;

std::string temp_dir(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / (std::to_string(::getpid()) + "_rf_" + name);
  fs::remove_all(p);
  return p.string();
}

std::vector<std::string> lines(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(f, l);) out.push_back(l);
  return out;
}

config::RunConfig small() {
  config::RunConfig c = config::load_run_config(config::default_config_path());
  c.replay.capacity = 2000;
  c.train.min_replay = 64;
  c.train.batch_size = 16;
  c.train.updates_per_insert = 1.0;
  c.train.checkpoint_every_updates = 25;
  c.train.validate_every_updates = 0;  // selection off: finish() must still leave best.ckpt
  return c;
}

/// A learner core filled with `n` made-up transitions of `c`'s observation size, so that train
/// runs n updates.
struct Core {
  explicit Core(const config::RunConfig& c)
      : actions(c.actions),
        core(learner_core_config(c),
             rl::make_critic(config::architecture(c), actions.features(), c.seed)),
        obs(c.observation.features.size(), 0.1f) {}
  void fill_and_train(int n, RunFolder& folder) {
    for (int i = 0; i < n; ++i)
      ASSERT_TRUE(core.insert({obs, i % actions.size(), 0.01f * i, 0.9f, obs}).ok());
    ASSERT_TRUE(core.train(std::numeric_limits<int>::max(),
                           [&](std::uint64_t) { folder.after_update(core, 1000); })
                    .ok());
  }
  rl::ActionSpace actions;
  rl::LearnerCore core;
  std::vector<float> obs;
};

TEST(RunFolder, WritesTheResolvedConfigThatLoadsBackToTheSameMdp) {
  const config::RunConfig c = small();
  const std::string dir = temp_dir("config");
  const RunFolder folder(c, dir, 0);
  const config::RunConfig back = config::load_run_config(dir + "/config.toml");
  EXPECT_EQ(config::mdp_fingerprint(back), config::mdp_fingerprint(c));
  EXPECT_EQ(config::to_toml(back), folder.resolved_toml());
  EXPECT_EQ(lines(fs::path(dir) / "curves.csv"), std::vector<std::string>{kCurvesHeader});
}

TEST(RunFolder, SavesPolicyCkptEveryPeriodAndBestCkptAtTheEnd) {
  const config::RunConfig c = small();
  const std::string dir = temp_dir("ckpt");
  RunFolder folder(c, dir, 0);
  Core core(c);
  core.fill_and_train(40, folder);  // 64 warm-up inserts buy nothing: no update yet
  EXPECT_FALSE(fs::exists(folder.checkpoint_path()));
  core.fill_and_train(40, folder);  // 80 inserts, warm after 64 -> 80 updates paid
  ASSERT_GE(core.core.dqn().updates(), 25u);
  folder.wait_for_checkpoint();
  ASSERT_TRUE(fs::exists(folder.checkpoint_path()));
  EXPECT_GE(folder.checkpoint_stalls().count, 1);
  // Killed now, before any validation, the run still has a best.ckpt to evaluate.
  EXPECT_TRUE(fs::exists(dir + "/best.ckpt"));
  rl::Dqn loaded(c.dqn, rl::make_critic(config::architecture(c), core.actions.features(), 9));
  rl::PrioritizedReplay replay(c.replay, static_cast<int>(core.obs.size()), 1);
  const rl::CheckpointMeta m = rl::load_checkpoint(folder.checkpoint_path(), loaded, &replay);
  EXPECT_TRUE(m.has_replay);  // train.checkpoint_replay is on by default
  EXPECT_EQ(replay.size(), core.core.replay().size());
  EXPECT_EQ(m.updates % 25, 0u);  // written at a period boundary
  EXPECT_EQ(m.env_steps, 1000u);
  EXPECT_EQ(m.config_toml, folder.resolved_toml());
  folder.append_curves({10, 20, 1, 30, 0.5, 1.0, 2.0, {}, -1.5, 0.1});
  folder.finish(core.core, 2000);
  EXPECT_EQ(folder.best_checkpoint(), dir + "/best.ckpt");
  EXPECT_TRUE(fs::exists(dir + "/best.ckpt"));  // nothing validated: a copy of the last
  EXPECT_EQ(rl::load_checkpoint(dir + "/best.ckpt", loaded, nullptr).env_steps, 2000u);
  const auto curves = lines(fs::path(dir) / "curves.csv");
  ASSERT_EQ(curves.size(), 2u);
  EXPECT_EQ(curves[1].substr(0, 12), "10,20,0.500,");
}

// weights.ckpt comes every train.weights_every_s, without the replay; a resume from the last
// full checkpoint then takes its newer weights (what a kill -9 after it keeps).
TEST(RunFolder, WeightsCkptComesOftenAndAResumeTakesItWhenNewer) {
  config::RunConfig c = small();
  c.train.checkpoint_every_updates = 50;
  c.train.weights_every_s = 1e-9;  // at every update
  const std::string dir = temp_dir("weights");
  RunFolder folder(c, dir, 0);
  Core core(c);
  core.fill_and_train(80, folder);  // warm after 64: 80 updates paid; policy.ckpt at 50
  folder.wait_for_checkpoint();
  const std::uint64_t updates = core.core.dqn().updates();
  ASSERT_EQ(updates, 80u);
  const rl::CheckpointMeta w = rl::read_checkpoint_meta(folder.weights_path());
  EXPECT_EQ(w.updates, updates);
  EXPECT_FALSE(w.has_replay);
  EXPECT_EQ(rl::read_checkpoint_meta(folder.checkpoint_path()).updates, 50u);
  Core resumed(c);
  std::string note;
  const rl::CheckpointMeta m = resume_from(folder.checkpoint_path(), resumed.core, note);
  EXPECT_EQ(m.updates, updates);
  EXPECT_EQ(resumed.core.dqn().updates(), updates);
  EXPECT_EQ(resumed.core.replay().size(), core.core.replay().size());  // from policy.ckpt
  EXPECT_NE(note.find("then the newer"), std::string::npos) << note;
  EXPECT_EQ(resumed.core.dqn().online().params(), core.core.dqn().online().params());
  // Off, no weights.ckpt is written.
  c.train.weights_every_s = 0.0;
  const std::string off = temp_dir("weights_off");
  RunFolder quiet(c, off, 0);
  Core other(c);
  other.fill_and_train(80, quiet);
  EXPECT_FALSE(fs::exists(quiet.weights_path()));
}

TEST(RunFolder, EvaluatesThePaperScenariosBesideThePiIntoEvalsCsv) {
  const config::RunConfig c = small();
  const std::string dir = temp_dir("evals");
  RunFolder folder(c, dir, 0);
  Core core(c);
  EXPECT_FALSE(fs::exists(fs::path(dir) / "evals.csv"));  // only once something is evaluated
  for (std::uint64_t version : {1u, 2u}) {
    const auto& evals = folder.evaluate_paper(core.core.dqn().online(), 1.5, 7, version);
    ASSERT_EQ(evals.size(), paper_scenarios().size());
    for (std::size_t k = 0; k < evals.size(); ++k) {
      EXPECT_EQ(evals[k].scenario->name, paper_scenarios()[k]);
      ASSERT_EQ(evals[k].results.size(), 2u);
      EXPECT_EQ(evals[k].results[1].run.controller, "pi");
      const auto& cmp = evals[k].against_pi;
      EXPECT_EQ(cmp.wins + cmp.ties + cmp.losses, static_cast<int>(cmp.metrics.size()));
    }
  }
  const auto rows = lines(fs::path(dir) / "evals.csv");
  ASSERT_EQ(rows.size(), 1 + 2 * paper_scenarios().size());
  EXPECT_EQ(rows[1].substr(0, 9), "1.5,7,1,p");
  EXPECT_EQ(rows.back().substr(0, 19), "1.5,7,2,paper-900w,");
}

// Resuming into the same folder appends to curves.csv and validation.csv and keeps the best
// score, so the first validation after the resume does not overwrite a better best.ckpt.
TEST(RunFolder, AResumedRunAppendsItsLogsAndKeepsItsBest) {
  config::RunConfig c = small();
  c.train.validate_every_updates = 20;
  c.train.validation_scenarios = {"val-step-d"};
  const std::string dir = temp_dir("resume");
  Core core(c);
  double best = 0.0;
  {
    RunFolder first(c, dir, 0);
    core.fill_and_train(100, first);
    first.append_curves({100, core.core.dqn().updates(), 0, 100, 1.0, 1.0, 1.0, {}, 0.0, 0.1});
    first.finish(core.core, 100);
    best = first.best_score();
  }
  ASSERT_TRUE(std::isfinite(best));
  RunFolder again(c, dir, core.core.dqn().updates());
  EXPECT_EQ(again.best_score(), best);
  again.append_curves({200, core.core.dqn().updates(), 0, 100, 2.0, 1.0, 1.0, {}, 0.0, 0.1});
  // Its clock goes on from the last row's (1.0 s) rather than starting again.
  const auto curves = lines(fs::path(dir) / "curves.csv");
  ASSERT_GE(curves.size(), 3u);
  const std::string last = curves.back().empty() ? curves[curves.size() - 2] : curves.back();
  EXPECT_EQ(last.rfind("200,", 0), 0u) << last;
  EXPECT_NE(last.find(",3.0"), std::string::npos) << last;  // wall_s = 1.0 + 2.0
  for (const char* f : {"curves.csv", "validation.csv"}) {
    const auto rows = lines(fs::path(dir) / f);
    EXPECT_EQ(std::count_if(rows.begin(), rows.end(),
                            [](const std::string& l) { return !l.empty() && !std::isdigit(l[0]); }),
              1)
        << f << ": one header";
    EXPECT_GE(rows.size(), 3u) << f;
  }
}

/// The last row of validation.csv in `dir`, split at commas.
std::vector<std::string> last_validation(const std::string& dir) {
  const auto rows = lines(fs::path(dir) / "validation.csv");
  std::vector<std::string> fields;
  if (rows.empty()) return fields;
  std::stringstream row(rows.back());
  for (std::string f; std::getline(row, f, ',');) fields.push_back(f);
  return fields;
}

// On a noisy platform (mcu.toml's) validation over n noise streams scores the mean IAE of the
// policy on them and counts the losses as eval::compare_over_seeds does: the figures
// validation.csv logs are recomputed here from the streams one by one.
TEST(RunFolder, ValidationOverNoiseSeedsScoresTheMeanIaeAndTheLossesOverTheStreams) {
  config::RunConfig c = config::load_run_config(config::data_dir() + "/configs/mcu.toml");
  c.replay.capacity = 2000;
  c.train.min_replay = 64;
  c.train.batch_size = 16;
  c.train.updates_per_insert = 1.0;
  c.train.validate_every_updates = 50;
  c.train.validation_scenarios = {"val-step-f"};
  c.train.validation_noise_seeds = 3;
  const std::string dir = temp_dir("noise_seeds");
  Core core(c);
  RunFolder folder(c, dir, 0);
  core.fill_and_train(150, folder);
  const auto row = last_validation(dir);
  ASSERT_EQ(row.size(), 7u);
  // The last validation scored the weights the policy below has.
  ASSERT_EQ(row[0], std::to_string(core.core.dqn().updates()));

  const auto policy = greedy_policy(c, core.core.dqn().online());
  const eval::Scenario nominal = with_run_effects(eval::load_scenario("val-step-f"), c);
  std::vector<eval::Metrics> runs, pi;
  std::vector<double> iae;
  for (int k = 0; k < 3; ++k) {
    const eval::Scenario s = eval::with_noise_seed(nominal, k);
    const eval::Evaluated e = eval::evaluate(s, *policy, validation_options());
    iae.push_back(validation_iae(s, e));
    runs.push_back(e.metrics);
    pi.push_back(eval::evaluate_baseline("pi-tuned-mcu", s, validation_options()).metrics);
  }
  EXPECT_NE(iae[0], iae[1]) << "the streams are not different noise";
  EXPECT_NEAR(std::stod(row[5]), (iae[0] + iae[1] + iae[2]) / 3, 1e-5 * iae[0]);
  const eval::Comparison over = eval::compare_over_seeds(runs, pi);
  ASSERT_TRUE(over.complete);
  EXPECT_EQ(std::stoi(row[4]), over.losses);
}

TEST(RunFolder, RemovesTheTmpFilesACrashLeftAndNothingElse) {
  const std::string dir = temp_dir("tmp");
  fs::create_directories(dir);
  std::ofstream(dir + "/policy.ckpt.tmp") << "half a checkpoint";
  std::ofstream(dir + "/best.ckpt.tmp") << "half";
  std::ofstream(dir + "/notes.txt") << "mine";
  const RunFolder folder(small(), dir, 0);
  EXPECT_FALSE(fs::exists(dir + "/policy.ckpt.tmp"));
  EXPECT_FALSE(fs::exists(dir + "/best.ckpt.tmp"));
  EXPECT_TRUE(fs::exists(dir + "/notes.txt"));
}

// A full disk (curves.csv linked to /dev/full) is named as such, with the file.
TEST(RunFolder, AFullDiskIsNamedWithTheFile) {
  const std::string dir = temp_dir("full_disk");
  fs::create_directories(dir);
  fs::create_symlink("/dev/full", fs::path(dir) / "curves.csv");
  try {
    RunFolder f(small(), dir, 0);
    ADD_FAILURE() << "wrote to /dev/full";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("curves.csv: No space left on device"), std::string::npos)
        << e.what();
  }
}

TEST(RunFolder, RefusesAFolderItCannotWrite) {
  const std::string file = temp_dir("not_a_dir");
  std::ofstream(file) << "x";
  EXPECT_ANY_THROW(RunFolder(small(), file, 0));
}

}  // namespace
}  // namespace buckrl::train
