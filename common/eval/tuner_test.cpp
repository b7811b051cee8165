#include "eval/tuner.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

#include "eval/scenario.hpp"

namespace buckrl::eval {
namespace {

sim::SimulatorOptions fast() {
  sim::SimulatorOptions o;
  o.integrator = sim::IntegratorKind::kRk4;
  return o;
}

TuneOptions small_budget() {
  TuneOptions o;
  o.search = TuneSearch::kGrid;
  o.grid = 1;  // the start point only
  o.budget = 12;
  o.sim = fast();
  return o;
}

std::vector<Scenario> one_case() { return {load_scenario("paper-900w")}; }

TEST(Tuner, ImprovesOnTableTwoOnASmallBudgetDeterministically) {
  const std::vector<Scenario> cases{load_scenario("paper-900w")};
  TuneOptions o;
  o.search = TuneSearch::kGrid;
  o.grid = 1;  // the start point, then Nelder-Mead
  o.budget = 30;
  o.sim = fast();
  int calls = 0;
  o.progress = [&](const TuneProgress& p) {
    ++calls;
    EXPECT_LE(p.evaluation, o.budget);
  };
  const TuneResult a = tune_pi(cases[0].pi, cases, o);
  ASSERT_TRUE(a.found_feasible);
  EXPECT_TRUE(a.start_cost.feasible()) << a.start_cost.why;
  EXPECT_LT(a.cost.cost, 0.8 * a.start_cost.cost);
  EXPECT_LE(a.evaluations, o.budget);
  EXPECT_EQ(calls, a.evaluations);
  EXPECT_DOUBLE_EQ(pi_cost(a.best, cases, o.sim).cost, a.cost.cost);  // it scores as it says
  const TuneResult b = tune_pi(cases[0].pi, cases, o);
  EXPECT_EQ(a.best.kvp, b.best.kvp);
  EXPECT_EQ(a.best.kvi, b.best.kvi);
  EXPECT_EQ(a.best.kcp, b.best.kcp);
  EXPECT_EQ(a.best.kci, b.best.kci);
  EXPECT_EQ(a.cost.cost, b.cost.cost);
}

TEST(Tuner, InfeasibleGainsArePenalizedAndNamed) {
  const std::vector<Scenario> cases{load_scenario("paper-900w")};
  control::PiConfig p = cases[0].pi;
  p.kcp = 1.5;  // a current loop far past stability: it chatters
  p.kci = 3000.0;
  const PiCost c = pi_cost(p, cases, fast());
  EXPECT_FALSE(c.feasible());
  EXPECT_GE(c.penalty, kInfeasiblePenalty);
  EXPECT_FALSE(c.why.empty());
}

TEST(Tuner, BadBudgetsAndStartsAreRefusedNamingTheField) {
  TuneOptions o = small_budget();
  o.budget = 0;
  EXPECT_NE(validate(o).message().find("budget"), std::string::npos);
  o.grid = 3;
  o.budget = 80;  // below the grid's 81 points
  EXPECT_NE(validate(o).message().find("grid's 81 points"), std::string::npos);
  o.budget = 81;
  EXPECT_TRUE(validate(o).ok());
  o.grid = 10;
  EXPECT_NE(validate(o).message().find("grid"), std::string::npos);
  const std::vector<Scenario> cases = one_case();
  o = small_budget();
  o.budget = 0;
  EXPECT_THROW(tune_pi(cases[0].pi, cases, o), std::invalid_argument);
  control::PiConfig bad = cases[0].pi;
  bad.kvp = 0.0;  // a log-gain search needs positive gains
  EXPECT_THROW(tune_pi(bad, cases, small_budget()), std::invalid_argument);
  EXPECT_THROW(tune_pi(cases[0].pi, {}, small_budget()), std::invalid_argument);
}

TEST(Tuner, CasesAreThePaperScenariosTheSpacesCornersAndDrawnPlants) {
  const std::vector<Scenario> paper{load_scenario("paper-startup"), load_scenario("paper-500w"),
                                    load_scenario("paper-900w")};
  sim::PlantRanges box;
  box.inductance_h = {1.5e-3, 2.5e-3};
  box.vin_v = {180.0, 220.0};
  box.capacitance_f = {120e-6, 180e-6};
  const TuningCases c = tuning_cases(paper, paper[2].plant, box, 100.0, 3, 7);
  ASSERT_EQ(c.corners, 8u);
  ASSERT_EQ(c.cases.size(), 3u + 8u + 3u);
  EXPECT_EQ(c.cases[0].name, "paper-startup");
  EXPECT_EQ(c.cases[3].plant.inductance_h, 1.5e-3);  // low L, high Vin, low C first
  EXPECT_EQ(c.cases[3].plant.vin_v, 220.0);
  EXPECT_EQ(c.cases[3].plant.capacitance_f, 120e-6);
  EXPECT_EQ(c.cases[3].name, "paper-900w corner L 1.5 mH Vin 220 V C 120 uF");
  EXPECT_EQ(c.cases[13].name, "paper-900w plant 2");
  EXPECT_GE(c.cases[13].plant.inductance_h, 1.5e-3);
  EXPECT_LE(c.cases[13].plant.inductance_h, 2.5e-3);
  // The same seed draws the same plants; a fixed range gives one corner value.
  const TuningCases again = tuning_cases(paper, paper[2].plant, box, 100.0, 3, 7);
  EXPECT_EQ(again.cases[12].plant.vin_v, c.cases[12].plant.vin_v);
  box.capacitance_f = {150e-6, 150e-6};
  EXPECT_EQ(tuning_cases(paper, paper[2].plant, box, 100.0, 0, 7).corners, 4u);
  EXPECT_THROW(tuning_cases({}, paper[2].plant, box, 100.0, 0, 7), std::invalid_argument);
  EXPECT_THROW(tuning_cases(paper, paper[2].plant, box, 100.0, -1, 7), std::invalid_argument);
}

}  // namespace
}  // namespace buckrl::eval
