#include "codegen/c_export.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "codegen/c_controller.hpp"
#include "codegen/test_checkpoint.hpp"
#include "codegen/verify.hpp"
#include "config/run_config.hpp"
#include "rl/checkpoint.hpp"
#include "rl/dqn.hpp"
#include "train/trainer.hpp"
#include "util/seeds.hpp"
#include "util/test_files.hpp"
namespace buckrl::codegen {
namespace {

namespace fs = std::filesystem;
using util::slurp;
using util::temp_dir;

// Every MDP the config can describe exports to C that compiles under -std=c99 -pedantic
// -Werror and, in float32, picks the C++ policy's action on the same samples.
struct Mdp {
  const char* name;
  std::vector<std::string> sets;
  std::string file;  ///< In deploy/configs; empty = the default.
};
void PrintTo(const Mdp& m, std::ostream* os) { *os << m.name; }
class ExportedMdp : public ::testing::TestWithParam<Mdp> {};

TEST_P(ExportedMdp, FloatPicksTheCppActionOnTheSameSamples) {
  const std::string dir = temp_dir(std::string("mdp_") + GetParam().name);
  const config::RunConfig c = default_config(GetParam().sets, GetParam().file);
  const std::string ckpt = random_checkpoint(c, dir, 11);
  const ExportResult r = export_controller(ckpt, dir + "/c", {"paper-900w"});
  ASSERT_EQ(r.files.size(), 3u);
  EXPECT_EQ(r.f32.state_bytes, CController(dir + "/c", "f32").state_bytes());  // EXPORT.md's RAM
  // The PI drives, so an untrained policy's choices are compared on a regulated trajectory.
  const auto checks = verify_export(ckpt, dir + "/c", {"paper-900w"}, {"f32", "q15"}, "pi");
  ASSERT_EQ(checks.size(), 2u);
  std::printf("%s", format_checks(checks).c_str());
  EXPECT_GT(checks[0].steps, 1000u);
  EXPECT_GE(checks[0].agreement(), 0.999) << format_checks(checks);
  EXPECT_LT(checks[0].max_duty_diff, 0.01) << format_checks(checks);
  EXPECT_GT(checks[1].steps, 0u);  // the Q15 build compiled, loaded and ran
}

INSTANTIATE_TEST_SUITE_P(
    Configs, ExportedMdp,
    ::testing::Values(
        Mdp{"cascade_paper_critic", {}, ""}, Mdp{"feedback_law", {}, "feedback.toml"},
        Mdp{"mcu_setup_one_override_per_excursion", {}, "mcu.toml"},
        Mdp{"paper_constant_carrier", {}, "paper.toml"},
        Mdp{"authors_duties_mlp", {}, "authors.toml"},
        Mdp{"mlp_critic_all_features",
            {"network.kind=mlp", "network.hidden=[16,16]",
             "observation.features=[\"vo\",\"vo_delay\",\"dvo_dt\",\"e\",\"e_delay\",\"de_dt\","
             "\"il\",\"e_integral\",\"prev_duty\"]"},
            ""},
        Mdp{"two_periods_per_step", {"env.periods_per_step=2"}, ""}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(Export, TheSourcesIncludeNothingButStdint) {
  const std::string dir = temp_dir("includes");
  const std::string ckpt = random_checkpoint(default_config(), dir, 3);
  const ExportResult r = export_controller(ckpt, dir + "/c", {"paper-500w"});
  const std::regex include(R"(#include\s*[<"]([^>"]+)[>"])");
  for (const auto& f : r.files) {
    const std::string text = slurp(f);
    for (std::sregex_iterator it(text.begin(), text.end(), include), end; it != end; ++it) {
      const std::string h = (*it)[1];
      EXPECT_TRUE(h == "stdint.h" || h == "buckrl_controller.h") << f << " includes " << h;
    }
    // No heap, no stdio, no double arithmetic (a Cortex-M4F has a single-precision FPU).
    for (const char* banned : {R"(\bmalloc\b)", R"(\bprintf\b)", R"(\bdouble\s)"})
      EXPECT_FALSE(std::regex_search(text, std::regex(banned))) << f << " has " << banned;
  }
}

TEST(Export, Q15FormatsHoldTheRecordedRangesAndBoundTheAccumulators) {
  const std::string dir = temp_dir("q15");
  const std::string ckpt = random_checkpoint(default_config(), dir, 5);
  const ExportResult r = export_controller(ckpt, dir + "/c", {"paper-900w"});
  const Q15Net& q = r.q15_net;
  ASSERT_EQ(q.input_exp.size(), r.ranges.obs_max.size());
  EXPECT_GT(r.ranges.samples, 1000u);
  // The paper critic's inputs are int32, kept within 2^30 with the headroom.
  for (std::size_t j = 0; j < q.input_exp.size(); ++j)
    EXPECT_LE(1.25 * std::ldexp(r.ranges.obs_max[j], q.input_exp[j]), 1073741824.0)
        << "feature " << j;
  // The paper critic's z (activation 1) is int32, the others int16.
  ASSERT_EQ(q.act_exp.size(), 2u);
  EXPECT_LE(std::ldexp(r.ranges.act_max[0], q.act_exp[0]), 32767.0);
  EXPECT_LE(std::ldexp(r.ranges.act_max[1], q.act_exp[1]), 1073741824.0);
  ASSERT_EQ(q.layers.size(), 3u);
  for (const QLayer& l : q.layers)
    for (int i = 0; i < l.out; ++i) {
      if (!l.b64.empty()) {  // int16 weights on int32 inputs, a 64-bit sum
        double bound = std::fabs(static_cast<double>(l.b64[i]));
        for (int j = 0; j < l.in; ++j) bound += 2147483648.0 * std::abs(l.w[i * l.in + j]);
        EXPECT_LT(bound, 4.7e18);
        continue;
      }
      double bound = std::fabs(static_cast<double>(l.b[i]));
      if (l.w32.empty()) {
        for (int j = 0; j < l.in; ++j) bound += 32768.0 * std::abs(l.w[i * l.in + j]);
        EXPECT_LT(bound, 2147483647.0);
        continue;
      }
      // The int32 output weights on int32 z: the 64-bit sum is bounded below 2^63.
      EXPECT_TRUE(l.w.empty());
      for (int j = 0; j < l.in; ++j) bound += 2147483648.0 * std::fabs(double(l.w32[i * l.in + j]));
      EXPECT_LT(bound, 9.2e18);
    }
  EXPECT_FALSE(q.layers.front().b64.empty());
  EXPECT_FALSE(q.layers.back().w32.empty());
  EXPECT_GT(r.f32.const_bytes, r.q15.const_bytes - 1);  // int16 weights are not larger
  EXPECT_GT(r.f32.macs, 0u);
  EXPECT_GT(r.f32.cycles_m4, 0.0);
}

// The toc action has no C implementation: the export says so, naming the key, and writes
// nothing.
TEST(Export, RefusesAPolicyWithTheTocActionNamingIt) {
  const std::string dir = temp_dir("toc_action");
  const std::string ckpt = random_checkpoint(default_config({"actions.toc_action=true"}), dir, 1);
  try {
    export_controller(ckpt, dir + "/out", default_calibration());
    FAIL() << "exported";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("actions.toc_action"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/out/buckrl_controller_f32.c"));
}

TEST(CController, RefusesAMissingExportAndABadVariantNamingThem) {
  try {
    CController c("/nonexistent-export", "f32");
    FAIL() << "no throw";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("buckrl_controller_f32.c"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CController("/tmp", "f64"), std::exception);
  EXPECT_EQ(make_c_controller("dqn:x"), nullptr);
}

TEST(CController, ACompilerErrorIsReportedWithItsOutput) {
  const std::string dir = temp_dir("broken");
  std::ofstream(dir + "/buckrl_controller_f32.c") << "int main(void) { return x; }\n";
  try {
    CController c(dir, "f32");
    FAIL() << "no throw";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("failed"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("x"), std::string::npos) << e.what();
  }
}

// The issue's figure on a trained policy: in closed loop on the paper scenarios the float32
// build picks the C++ policy's action on at least 99.9 % of the steps whose action decides the
// duty and ties it on every metric; the Q15 build's differences, if any, are all named in the
// report. Inside the law's band every action gives the law's duty, the critic's Q-values tie
// there, and float32 breaks the tie either way (98.8 % over all steps with a law as fast as
// pi-tuned, the duty within 1e-4 throughout).
TEST(Export, ATrainedPolicyKeepsItsActionsAndMetricsInC) {
  const std::string dir = temp_dir("trained");
  const std::string ckpt = trained_checkpoint(dir);
  export_controller(ckpt, dir + "/c", default_calibration());
  const auto checks =
      verify_export(ckpt, dir + "/c", {"paper-500w", "paper-900w", "paper-startup"});
  const std::string report = format_checks(checks);
  std::printf("%s", report.c_str());
  ASSERT_EQ(checks.size(), 6u);
  for (const auto& k : checks) {
    EXPECT_GE(k.steps, 1000u) << k.scenario;
    if (k.variant == "f32") {
      EXPECT_GE(k.decided_agreement(), 0.999) << report;
      // The law holds the whole start-up and the 200 W steps (inside its 2 V band); after
      // the 600 W steps the policy decides.
      if (k.scenario == "paper-900w") {
        EXPECT_GT(k.decided_steps, 0u) << report;
      }
      EXPECT_TRUE(k.metrics_equal()) << report;
      continue;
    }
    EXPECT_TRUE(k.metrics.complete) << report;
    for (const auto& m : k.metrics.metrics)
      if (m.outcome != 0) {
        EXPECT_NE(report.find(m.metric), std::string::npos) << m.metric;
      }
  }
}

}  // namespace
}  // namespace buckrl::codegen
