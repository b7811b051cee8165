// Runs the real `buckrl` binary as a user would and checks exit codes, messages and files.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace {

namespace fs = std::filesystem;

struct Result {
  int code;
  std::string out;  // stdout
  std::string err;  // stderr
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

Result run(const std::string& args) {
  const fs::path dir = fs::path(::testing::TempDir());
  // One pair of files per process: CTest runs these cases in parallel.
  const fs::path out = dir / ("cli_out_" + std::to_string(::getpid()) + ".txt");
  const fs::path err = dir / ("cli_err_" + std::to_string(::getpid()) + ".txt");
  // "buckrl-actor ..." and "buckrl-learner ...": the sibling binaries.
  const std::string bin = args.starts_with("buckrl-")
                              ? (fs::path(BUCKRL_BIN).parent_path() / "").string()
                              : std::string(BUCKRL_BIN) + " ";
  const std::string cmd = bin + args + " >" + out.string() + " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
}

std::string write(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + std::to_string(::getpid()) + "_" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(Cli, EvalPrintsJsonWithBoundsForThePaperScenario) {
  const Result r =
      run("eval --controller pi --scenario paper-500w --json --model averaged --integrator rk4");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["scenario"]["name"], "paper-500w");
  const auto& events = j["results"][0]["events"];
  ASSERT_EQ(events.size(), 3u);
  EXPECT_EQ(events[1]["kind"], "load");
  EXPECT_NEAR(events[1]["bound_v"].get<double>(), 0.2667, 1e-3);
  EXPECT_GT(events[1]["bound_ratio"].get<double>(), 1.0);  // no controller beats the bound
}

// On a noisy platform one noise stream is one sample: the same PI on the next stream moves its
// 300 -> 900 W dip by more than the verdict's tolerance. Over 4 paired streams smc's much
// smaller dip is still a win, and every result says how many streams its verdicts paired.
TEST(Cli, EvalOverNoiseSeedsPairsTheStreamsAndCountsWhereTheyAgree) {
  const Result one = run("eval -c pi-tuned-mcu -s mcu-900w --json --integrator rk4");
  ASSERT_EQ(one.code, 0) << one.err;
  const auto j1 = nlohmann::json::parse(one.out);
  std::ifstream in(j1["scenario"]["file"].get<std::string>());
  std::string text((std::istreambuf_iterator<char>(in)), {});
  const auto at = text.find("\nseed = 1");
  ASSERT_NE(at, std::string::npos) << "mcu-900w names its noise seed";
  text.replace(at, 9, "\nseed = 2");
  const Result two =
      run("eval -c pi-tuned-mcu --json --integrator rk4 -s " + write("mcu-900w-seed2.toml", text));
  ASSERT_EQ(two.code, 0) << two.err;
  const auto j2 = nlohmann::json::parse(two.out);
  const double dip1 = j1["results"][0]["events"][1]["peak_deviation_v"];
  const double dip2 = j2["results"][0]["events"][1]["peak_deviation_v"];
  EXPECT_GT(std::abs(dip1 - dip2), 0.002) << dip1 << " " << dip2;  // beyond the 2 mV tolerance
  const Result r =
      run("eval -c pi-tuned-mcu -c smc -s mcu-900w --noise-seeds 4 --json --integrator rk4");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["results"][0]["noise_seeds"], 4);
  EXPECT_EQ(j["results"][1]["noise_seeds"], 4);
  const auto& v = j["results"][1]["versus"]["pi-tuned-mcu"];
  ASSERT_TRUE(v["complete"].get<bool>()) << v.dump();
  EXPECT_GT(v["better"].get<int>(), 0) << v.dump();
  for (const auto& w : v["worse_metrics"]) EXPECT_NE(w, "300->900W @0.08s peak_v") << v.dump();
  const Result text_out =
      run("eval -c pi-tuned-mcu -c smc -s mcu-900w --noise-seeds 4 --integrator rk4");
  EXPECT_NE(
      text_out.out.find("verdicts over 4 noise seeds (a metric counts where 3 of them agree)"),
      std::string::npos)
      << text_out.out;
}

// Robustness over noise streams: every plant runs each controller on 3 paired streams; a
// controller against itself ties on every metric, and one stream gives the one-stream verdict.
TEST(Cli, RobustnessOverNoiseSeedsPairsEachPlantsStreams) {
  const std::string args =
      "robustness -c pi-tuned-mcu -c smc --space mcu -s mcu-500w -n 2 --baseline pi-tuned-mcu "
      "--json";
  const Result three = run(args + " --noise-seeds 3");
  ASSERT_EQ(three.code, 0) << three.err;
  const auto j = nlohmann::json::parse(three.out);
  ASSERT_EQ(j["plants"].size(), 2u);
  for (const auto& p : j["plants"]) {
    const auto& self = p["results"][0]["versus"]["pi-tuned-mcu"];
    EXPECT_EQ(self["better"], 0) << self.dump();
    EXPECT_EQ(self["worse"], 0) << self.dump();
    EXPECT_TRUE(p["results"][1]["versus"]["pi-tuned-mcu"]["complete"].get<bool>());
  }
  EXPECT_EQ(run(args).out, run(args + " --noise-seeds 1").out);
  const Result bad = run(args + " --noise-seeds 0");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--noise-seeds 0"), std::string::npos) << bad.err;
}

TEST(Cli, RobustnessScoresEveryDrawnPlantAgainstThePi) {
  const std::string args = "robustness -c pi -c duty:0.5 -s paper-startup -n 3 --json";
  const Result r = run(args);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["plants"].size(), 3u);
  EXPECT_NE(j["plants"][0]["inductance_h"], j["plants"][1]["inductance_h"]);  // randomized
  for (const auto& p : j["plants"]) {
    const auto& pi = p["results"][0]["versus"]["pi"];  // against itself: a tie on every metric
    EXPECT_EQ(pi["better"], 0);
    EXPECT_EQ(pi["worse"], 0);
    EXPECT_GT(pi["tied"].get<int>(), 0);
    // A fixed duty collapses under the CPL, against either baseline.
    EXPECT_EQ(p["results"][1]["versus"]["pi"]["complete"], false);
    EXPECT_EQ(p["results"][1]["versus"]["pi-tuned"]["complete"], false);
  }
  EXPECT_EQ(j["summary"][0]["versus"]["pi"]["beats_on_every_metric"], 0);  // ties are no beat
  EXPECT_EQ(j["summary"][1]["versus"]["pi"]["lost"]["run stopped early"], 3);
  EXPECT_EQ(run(args).out, r.out);  // the same plants and results every time
}

TEST(Cli, EvalWritesPlotsAndCsv) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("cli_plot_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const Result r =
      run("eval -c pi -c duty:0.5 -s paper-900w --model averaged --integrator rk4 --plot " +
          (dir / "p.png").string() + " --csv " + (dir / "t.csv").string());
  EXPECT_EQ(r.code, 3) << "the open-loop run collapses: exit 3 says so";
  EXPECT_NE(r.out.find("collapsed"), std::string::npos);
  const std::string png = slurp(dir / "p.png");
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  const std::string csv = slurp(dir / "t-pi.csv");
  EXPECT_EQ(csv.substr(0, 9), "t_s,vo_v,");
  EXPECT_EQ(csv.find("nan"), std::string::npos);
  EXPECT_EQ(slurp(dir / "t-duty_0.5.csv").find("nan"), std::string::npos);
  const Result svg = run("eval -s paper-startup --model averaged --integrator rk4 --plot " +
                         (dir / "p.svg").string());
  ASSERT_EQ(svg.code, 0) << svg.err;
  EXPECT_NE(slurp(dir / "p.svg").find("<svg"), std::string::npos);
}

TEST(Cli, TrainLocalThenEvalPolicyBesideThePi) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("cli_train_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const Result t =
      run("train --local -q --no-eval --run-dir " + dir.string() +
          " --set env.num_envs=4 --set train.total_env_steps=4000 --set train.min_replay=500"
          " --set train.batch_size=32 --set replay.capacity=4000 --set train.log_every_steps=2000");
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("trained 4000 env steps"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("best.ckpt"), std::string::npos) << t.out;
  for (const char* f : {"config.toml", "curves.csv", "curves.png", "policy.ckpt"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  const Result e = run("eval --policy " + (dir / "policy.ckpt").string() +
                       " -s paper-500w --model averaged --integrator rk4 --json");
  ASSERT_TRUE(e.code == 0 || e.code == 3) << e.err;  // an untrained policy may collapse
  const auto j = nlohmann::json::parse(e.out);
  ASSERT_EQ(j["results"].size(), 6u);  // beside the PI, pi-tuned, toc, toc-margin, toc-identify
  EXPECT_EQ(j["results"][0]["controller"], "dqn");
  EXPECT_EQ(j["results"][1]["controller"], "pi");
  EXPECT_EQ(j["results"][2]["controller"], "pi-tuned");
  EXPECT_EQ(j["results"][3]["controller"], "toc");
  EXPECT_EQ(j["results"][4]["controller"], "toc-margin");
  EXPECT_EQ(j["results"][5]["controller"], "toc-identify");
  for (const char* b : {"pi-tuned", "toc", "toc-margin", "toc-identify"})
    EXPECT_TRUE(j["results"][0]["versus"].contains(b)) << b;
  EXPECT_TRUE(j["results"][3]["versus"].contains("toc-margin"));  // baselines against each other
  // Exported as C, both variants are scored by eval like any controller.
  const Result x = run("export --no-verify --policy " + (dir / "policy.ckpt").string() + " --out " +
                       (dir / "c").string());
  ASSERT_EQ(x.code, 0) << x.err;
  EXPECT_TRUE(fs::exists(dir / "c" / "EXPORT.md"));
  const Result ce = run("eval -c c:" + (dir / "c").string() + " -c c:" + (dir / "c").string() +
                        ":q15 -s paper-500w --model averaged --integrator rk4 --json");
  ASSERT_TRUE(ce.code == 0 || ce.code == 3) << ce.err;
  const auto cj = nlohmann::json::parse(ce.out);
  ASSERT_EQ(cj["results"].size(), 2u);
  EXPECT_EQ(cj["results"][0]["controller"], "c:f32");
  EXPECT_EQ(cj["results"][1]["controller"], "c:q15");
  // And run on the emulated Cortex-M4F, with what the MCU measured; an image too big for the
  // target's flash is refused naming the sizes.
  if (std::system("command -v qemu-system-arm arm-none-eabi-gcc >/dev/null") == 0) {
    const Result pe = run("eval -c pil:" + (dir / "c").string() + " -s paper-startup --json");
    ASSERT_TRUE(pe.code == 0 || pe.code == 3) << pe.err;
    const auto pj = nlohmann::json::parse(pe.out);
    EXPECT_EQ(pj["results"][0]["controller"], "pil:f32");
    const auto& mcu = pj["results"][0]["mcu"];
    EXPECT_EQ(mcu["board"], "mps2-an386");
    EXPECT_GT(mcu["instructions_per_step"]["median"].get<int>(), 100);
    EXPECT_GT(mcu["flash_bytes"].get<int>(), 2000);
    const Result big = run("export --no-verify --target cortex-m4f --flash-kib 2 --policy " +
                           (dir / "policy.ckpt").string() + " --out " + (dir / "m4").string());
    EXPECT_EQ(big.code, 1);
    EXPECT_NE(big.err.find("does not fit a cortex-m4f: flash"), std::string::npos) << big.err;
    EXPECT_NE(big.err.find("of 2048 B"), std::string::npos) << big.err;
  }
  // The resolved config is a valid config: training from it is accepted.
  const Result again =
      run("train --local -q --no-eval --config " + (dir / "config.toml").string() + " --run-dir " +
          (dir / "again").string() + " --set train.total_env_steps=8");
  EXPECT_EQ(again.code, 0) << again.err;
}

TEST(Cli, TuneWritesAControllerFileThatEvalLoadsAndThatBeatsTableTwo) {
  const std::string file = ::testing::TempDir() + "/" + std::to_string(::getpid()) + "_tuned.toml";
  // Table II without a soft-start overshoots 1.1 V: feasible only without the 0.2 V bound.
  const std::string args = "tune -q -o " + file +
                           " --search grid --grid 1 --budget 12 --plants 0 --soft-start 0 "
                           "--max-overshoot 0";
  const Result t = run(args);
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("tuned: kvp"), std::string::npos) << t.out;
  const std::string text = slurp(file);
  EXPECT_NE(text.find("[pi]"), std::string::npos);
  EXPECT_EQ(run(args).code, 0);
  EXPECT_EQ(slurp(file), text);  // deterministic
  const Result e =
      run("eval -c pi -c pi:" + file + " -s paper-900w --model averaged --integrator rk4 --json");
  ASSERT_EQ(e.code, 0) << e.err;
  const auto j = nlohmann::json::parse(e.out);
  EXPECT_EQ(j["results"][1]["controller"], "pi-tuned");  // the file's name
  EXPECT_GT(j["results"][1]["versus"]["pi"]["better"].get<int>(), 0);
}

// `buckrl tune` as shipped (the global search, its default budget, cases, soft-start and
// overshoot bound) from Table II finds a PI as fast as one tuned by hand: on paper-900w
// (switched model, CVODE) both steps inside +-0.2 % within 1.5 ms with IAE at most 4 mV s, the
// start-up within the current rating and 0.2 V of overshoot; no limit cycle, offset or current
// violation there nor on 32 plants of the default space. It is the shipped pi-tuned.
TEST(Cli, TuneFromTableTwoFindsAPiAsFastAsOneTunedByHand) {
  const std::string file = ::testing::TempDir() + "/" + std::to_string(::getpid()) + "_global.toml";
  const Result t = run("tune -q --name pi-global -o " + file);
  ASSERT_EQ(t.code, 0) << t.err;
  // Gains, limits and soft-start as shipped (both files come from the same writer).
  auto pi_table = [](const std::string& text) { return text.substr(text.find("[pi]")); };
  EXPECT_EQ(pi_table(slurp(file)),
            pi_table(slurp(std::string(BUCKRL_DATA_DIR) + "/controllers/pi-tuned.toml")));
  const Result e = run("eval -c pi:" + file + " -s paper-900w --json");
  ASSERT_EQ(e.code, 0) << e.err;
  const auto events = nlohmann::json::parse(e.out)["results"][0]["events"];
  ASSERT_EQ(events.size(), 3u);
  for (const auto& ev : events) {
    EXPECT_FALSE(ev["limit_cycle"].get<bool>()) << ev;
    EXPECT_FALSE(ev["offset"].get<bool>()) << ev;
    EXPECT_FALSE(ev["current_violation"].get<bool>()) << ev;
  }
  EXPECT_LE(events[0]["peak_deviation_v"].get<double>(), 0.2) << events[0];
  for (int k : {1, 2}) {
    ASSERT_TRUE(events[k]["settling_0p2pct_s"].is_number()) << events[k];
    EXPECT_LE(events[k]["settling_0p2pct_s"].get<double>(), 1.5e-3) << events[k];
    EXPECT_LE(events[k]["iae_v_s"].get<double>(), 4e-3) << events[k];
  }
  const Result r = run("robustness -c pi:" + file + " -n 32 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto plants = nlohmann::json::parse(r.out)["plants"];
  ASSERT_EQ(plants.size(), 32u);
  for (const auto& p : plants)
    for (const auto& res : p["results"])
      if (res["controller"] == "pi-global")
        for (const auto& ev : res["events"]) {
          EXPECT_FALSE(ev["limit_cycle"].get<bool>()) << ev;
          EXPECT_FALSE(ev["offset"].get<bool>()) << ev;
        }
}

struct Bad {
  const char* name;
  std::string args;
  std::string expect;  // in stderr
};

void PrintTo(const Bad& b, std::ostream* os) { *os << b.name; }

class CliBadInput : public ::testing::TestWithParam<Bad> {};

TEST_P(CliBadInput, ExitsTwoNamingTheProblem) {
  const Result r = run(GetParam().args);
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find(GetParam().expect), std::string::npos) << r.err;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliBadInput,
    ::testing::Values(
        Bad{"unknown_controller", "eval --controller lqr", "unknown controller"},
        Bad{"duty_range", "eval --controller duty:1.5", "duty must be"},
        Bad{"model", "eval --model spice", "--model spice"},
        Bad{"noise_seeds_zero", "eval --noise-seeds 0", "--noise-seeds"},
        Bad{"integrator", "eval --integrator euler", "--integrator euler"},
        Bad{"set_value", "eval --set inductance_h=abc", "not a number"},
        Bad{"set_physical", "eval --set capacitance_f=-1", "plant.capacitance_f"},
        Bad{"unknown_scenario", "eval --scenario nope", "unknown scenario"},
        Bad{"scenario_key",
            "eval --scenario " +
                write("k.toml", "t_end_s = 0.1\nfoo = 1\n[[load]]\nt_s = 0.0\np_w = 1.0\n"),
            "foo: unknown key"},
        Bad{"unknown_flag", "eval --frobnicate", "frobnicate"},
        Bad{"train_unknown_key", "train --local --set dqn.learning_rate=1e-3",
            "dqn.learning_rate: unknown key"},
        Bad{"train_bad_value", "train --local --set dqn.gamma=1.5", "dqn.gamma"},
        Bad{"train_bad_type", "train --local --set train.batch_size=big", "train.batch_size"},
        Bad{"train_no_config", "train --local --config /nonexistent.toml", "no such file"},
        Bad{"train_bad_set", "train --local --set nodot", "SECTION.KEY=VALUE"},
        Bad{"train_set_not_an_integer", "train --local --set train.batch_size=1-2",
            "train.batch_size: expected an integer"},
        Bad{"train_set_dash", "train --local --set train.batch_size=-", "train.batch_size"},
        Bad{"policy_corrupt",
            "eval --policy " + write("junk.ckpt", "this file is not a buckrl checkpoint at all"),
            "bad magic"},
        Bad{"robustness_no_controller", "robustness -n 2", "--controller"},
        Bad{"robustness_count", "robustness -c pi -n 0", "--count"},
        Bad{"robustness_space", "robustness -c pi --space nope", "no such plant space"},
        Bad{"robustness_set", "robustness -c pi --set randomize.bogus=1", "bogus"},
        Bad{"robustness_baseline", "robustness -c pi --baseline lqr", "--baseline lqr"},
        Bad{"controller_file_missing", "eval -c pi:/nonexistent.toml", "no such controller file"},
        Bad{"controller_file_malformed", "eval -c pi:" + write("c.toml", "[pi]\nkvp = -1.0\n"),
            "kvp"},
        Bad{"tune_budget_zero", "tune -o /nonexistent/x.toml --budget 0", "budget"},
        Bad{"tune_budget_global", "tune -o /nonexistent/x.toml --budget 50", "global search"},
        Bad{"config_empty", "train --local --config " + write("empty.toml", ""), "empty config"},
        Bad{"scenario_huge_power",
            "eval -s " + write("huge.toml", "t_end_s = 0.1\n[[load]]\nt_s = 0.0\np_w = 1e9\n"),
            "above 10 x Vin x current_max_a"},
        Bad{"train_no_such_interface", "train --interface nosuchif0",
            "no network interface or local address \"nosuchif0\""},
        Bad{"train_secured_domain", "train --domain 231 --security /nonexistent",
            "outside the secured domains 0-230"},
        Bad{"tune_search", "tune -o /nonexistent/x.toml --search random", "--search random"},
        Bad{"config_show_bad_set", "config show --set dqn.lr=2", "dqn.lr: must be in (0, 1]"},
        Bad{"train_huge_step", "train --local --set env.periods_per_step=1000000000",
            "env.periods_per_step: must be in [1, 1000], got 1000000000"},
        Bad{"train_tiny_episode", "train --local --set env.episode_s=1e-9",
            "env.episode_s: must be at least one agent step"},
        Bad{"train_huge_frequency", "train --local --set plant.switching_frequency_hz=1e12",
            "plant.switching_frequency_hz: must be in [100, 2000000]"},
        Bad{"peers_empty_entries", "train --peers garbage,,,", "--peers"},
        Bad{"peers_bad_address", "train --peers 999.999.999.999", "is not an IPv4 address"},
        Bad{"peers_empty", "train --peers ''", "an empty peer"},
        Bad{"train_actor_priority", "train --actor-priority high", "--actor-priority"},
        Bad{"peers_unresolvable", "buckrl-actor --peers no-such-host.invalid", "does not resolve"},
        Bad{"monitor_negative_duration", "monitor stats --run-id x --duration -5", "--duration"},
        Bad{"policy_not_a_file", "eval --policy /dev/zero", "not a regular file"},
        Bad{"export_missing_policy", "export --policy /nonexistent.ckpt --out /tmp/x",
            "/nonexistent.ckpt"},
        Bad{"report_runs_not_name_dir", "report --out /tmp/x --runs nonsense", "expected NAME=DIR"},
        Bad{"report_unknown_run", "report --out /tmp/x --runs m99=/tmp", "unknown run"},
        Bad{"report_grid_zero", "report --out /tmp/x --grid 0", "--grid"},
        Bad{"eval_c_missing_dir", "eval -c c:/nonexistent-export", "buckrl_controller_f32.c"},
        Bad{"eval_c_bad_variant", "eval -c c:/tmp:f64", "variant must be f32 or q15, not \"f64\""},
        Bad{"scenario_too_long",
            "eval --scenario " +
                write("long.toml", "t_end_s = 1e9\n[[load]]\nt_s = 0.0\np_w = 1.0\n"),
            "t_end_s: must be in (0, 60]"},
        Bad{"eval_huge_frequency", "eval -c pi -s paper-900w --set switching_frequency_hz=1e12",
            "switching_frequency_hz: must be in [100, 2000000]"},
        Bad{"actor_epsilon_nan", "buckrl-actor --epsilon nan", "--epsilon: nan is not a number"},
        Bad{"actor_envs_zero", "buckrl-actor --envs 0", "--envs"},
        Bad{"actor_envs_negative", "buckrl-actor --envs -3", "--envs"},
        Bad{"learner_time_limit_nan", "buckrl-learner --time-limit nan", "--time-limit"},
        Bad{"learner_eval_every_negative", "buckrl-learner --eval-every -1", "--eval-every"},
        Bad{"learner_publish_every_zero", "buckrl-learner --publish-every 0",
            "not in range 1 to 1000000"},
        Bad{"train_bad_feature", "train --local --set observation.features=[\\\"voltage\\\"]",
            "unknown feature"},
        // Every command has its rows: the commands above and the rest of the table.
        Bad{"scenarios_extra_argument", "scenarios extra", "extra"},
        Bad{"plants_count_zero", "plants -n 0", "--count: must be >= 1"},
        Bad{"plants_env_id_negative", "plants --env-id -1", "--env-id: must be >= 0"},
        Bad{"config_unknown_what", "config frob", "frob not in {keys,show}"},
        Bad{"security_no_dir", "security init", "dir is required"},
        Bad{"security_days_zero", "security init " + ::testing::TempDir() + "/ks --days 0",
            "--days"},
        Bad{"tune_bad_start", "tune --start lqr -o /nonexistent/x.toml", "--start lqr"},
        Bad{"tune_grid_too_fine", "tune --grid 10 -o /nonexistent/x.toml",
            "grid must be in [1, 9]"},
        Bad{"tune_unknown_platform", "tune --platform nope -o /nonexistent/x.toml",
            "unknown scenario \"nope\""},
        Bad{"tune_plants_negative", "tune --plants -1 -o /nonexistent/x.toml", "--plants"},
        Bad{"tune_overshoot_negative", "tune --max-overshoot -1 -o /nonexistent/x.toml",
            "--max-overshoot"},
        Bad{"tune_soft_start_range", "tune --soft-start 2 -o /nonexistent/x.toml", "--soft-start"},
        Bad{"robustness_space_and_config", "robustness -c pi --space wide --config x",
            "give one of them"},
        Bad{"eval_hold_bad_action", "eval -c hold:x:/nonexistent", "ACTION an index"},
        Bad{"eval_rk4_substeps_zero", "eval --rk4-substeps 0", "--rk4-substeps"},
        Bad{"eval_set_unknown_plant_key", "eval --set nosuchkey=1", "plant.nosuchkey: unknown key"},
        Bad{"report_steps_too_few", "report --out /nonexistent/r --steps 10", "--steps"},
        Bad{"monitor_unknown_command", "monitor bogus --run-id x", "monitor bogus"},
        Bad{"monitor_unknown_topic", "monitor echo nosuch --run-id x --duration 0.1",
            "unknown topic \"nosuch\""}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace
